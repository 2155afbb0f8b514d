"""The run directory: refusing to mix runs, partial runs, resume after a kill."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from study_files import KILL_STUDY, TINY, main_ok, tiny_run, write

from suspensim import SuspensionError
from suspensim.studies import load_study, read_results, read_run, run_study, study_status


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return tiny_run(tmp_path_factory)


def test_refuses_to_mix_runs(tiny, tmp_path):
    study, out, _ = tiny
    with pytest.raises(SuspensionError, match="already holds a run of this study; resume it"):
        run_study(study, out)
    changed = load_study(write(tmp_path, TINY.replace("seed = 11", "seed = 12")))
    with pytest.raises(SuspensionError, match="holds a run of a different study"):
        run_study(changed, out, resume=True)
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    with pytest.raises(SuspensionError, match="exists and is not an empty directory"):
        run_study(study, tmp_path / "busy")
    with pytest.raises(SuspensionError, match="holds no study run"):
        read_results(tmp_path / "busy")


def test_manifest_holds_the_normalised_study_and_reads_back(tiny):
    study, out, _ = tiny
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["study"] == study.normalised
    assert manifest["study_hash"] == study.hash
    assert manifest["study"]["simulation"]["vehicles"] == 20  # the first spelling, kept
    again, _ = read_run(out)
    assert again.spec == study.spec and again.scenarios == study.scenarios


def test_partial_run_show_and_resume(tiny, tmp_path, capsys):
    study, out, table = tiny
    part = tmp_path / "part"
    run_study(study, part)
    chunk_dir = part / "chunks"
    victims = sorted(chunk_dir.glob("*.parquet"))[3:7]
    for p in victims:
        p.unlink()
    (chunk_dir / ".s00000-v000000000.parquet.abc.tmp").write_text("half a file")
    with pytest.raises(SuspensionError, match=r"4 of \d+ chunks missing"):
        read_results(part)
    status = study_status(part)
    assert status["chunks_done"] == status["chunks"] - 4 and not status["complete"]
    assert main_ok(["study", "show", str(part)]) == 0
    shown = capsys.readouterr().out
    assert "(partial)" in shown and f"{status['vehicles_done']} of {status['vehicles']} cars" \
        in shown
    kept = {p.name: p.stat().st_mtime_ns for p in chunk_dir.glob("*.parquet")}
    run = run_study(study, part, resume=True)
    assert (run.computed, run.skipped) == (4, run.chunks - 4)
    assert not list(chunk_dir.glob(".*.tmp"))
    assert {p.name: p.stat().st_mtime_ns for p in chunk_dir.glob("*.parquet")
            if p.name in kept} == kept
    pd.testing.assert_frame_equal(read_results(part), table, check_exact=True)


@pytest.mark.slow
def test_killed_run_resumes_to_the_same_table(tmp_path):
    path = write(tmp_path, KILL_STUDY)
    study = load_study(path)
    total = len(study.chunks())
    out = tmp_path / "killed"
    script = Path(sys.executable).with_name("suspensim")
    proc = subprocess.Popen([str(script), "study", "run", str(path), "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if out.exists() and len(list((out / "chunks").glob("*.parquet"))) >= 3:
                break
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    done_before = len(list((out / "chunks").glob("*.parquet")))
    assert 3 <= done_before < total, "the run must be killed mid-way"
    assert not (out / "results.parquet").exists()
    assert main_ok(["study", "run", str(path), "--out", str(out), "--resume"]) == 0
    resumed = read_results(out)
    run_study(study, tmp_path / "clean")
    pd.testing.assert_frame_equal(resumed, read_results(tmp_path / "clean"), check_exact=True)
    assert len(resumed) == study.total_vehicles
    assert not resumed.duplicated(["scenario", "vehicle"]).any()
