"""Study files, chunked runs, resume after a kill, and the study CLI (in-process path)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from suspensim import SuspensionError
from suspensim.cli import main
from suspensim.controllers import make_controller
from suspensim.roads import Bump, RandomRoad
from suspensim.sensors import SensorNoise
from suspensim.simulation import simulate
from suspensim.studies import (
    Study,
    load_study,
    read_results,
    run_study,
    study_status,
    summarise,
)
from suspensim.study_schema import normalise_study, study_hash
from suspensim.vehicle import ParameterRanges, QuarterCar

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

TINY = """
schema_version = 1
name = "tiny"

[[uncertainty]]
label = "5pct"
ms_percent = 5.0
mu = [110.0, 118.0]

[[controllers]]
name = "passive"

[[controllers]]
name = "fslqr"
label = "FSLQR"

[[roads]]
kind = "random"
road_class = ["B", "C"]
speed_kmh = [35, 70]

[[roads]]
kind = "bump"
speed_kmh = 35
start_s = 0.1
duration_s = 0.6

[[sensors]]
label = "noisy"

[simulation]
vehicles = 20
duration_s = 0.4
warmup_s = 0.1
seed = 11
chunk_size = 8
"""


def write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """The tiny study, run once in-process: (study, directory, results table)."""
    tmp = tmp_path_factory.mktemp("tiny")
    study = load_study(write(tmp, TINY))
    run = run_study(study, tmp / "run")
    assert run.computed == run.chunks == len(study.chunks())
    return study, tmp / "run", read_results(tmp / "run")


# --- the study file ---------------------------------------------------------------------

def test_examples_load_and_expand():
    paper = load_study(EXAMPLES / "paper_section4.toml")
    # 4 controllers x (bump + classes B, C) x 2 sensor grades x Table 1
    assert len(paper.scenarios) == 4 * 3 * 2
    assert {s.controller for s in paper.scenarios} == {"passive", "lqr", "fslqr", "pid"}
    assert paper.car == QuarterCar()
    fleet = load_study(EXAMPLES / "fleet_campaign.toml")
    assert len(fleet.scenarios) == 4 * 5 * 6 * 2
    assert fleet.total_vehicles == 2_400_000
    assert len(load_study(EXAMPLES / "robustness.toml").scenarios) == 4 * 2 * 2 * 4


def test_normalised_study_fills_defaults_and_hash_ignores_layout(tmp_path):
    a = load_study(write(tmp_path, TINY, "a.toml"))
    # the same study written differently: comments, order, explicit defaults
    b_text = "# a comment\n" + TINY.replace("seed = 11", "seed = 11\ndt_s = 0.001")
    b = load_study(write(tmp_path, b_text, "b.toml"))
    assert a.hash == b.hash
    c = load_study(write(tmp_path, TINY.replace("vehicles = 20", "vehicles = 21"), "c.toml"))
    assert c.hash != a.hash
    spec = a.spec
    assert spec["roads"][1]["speed_kmh"] == [35.0]
    assert spec["uncertainty"][0]["ms"] == pytest.approx([962 * 0.95, 962 * 1.05])
    assert spec["controllers"][1] == {"label": "FSLQR", "name": "fslqr", "settings": {}}
    assert study_hash(spec) == a.hash


BAD = [
    # (replace this, with that, error message pattern)
    ("vehicles = 20", 'vehicles = "many"',
     r"simulation\.vehicles: must be an integer, got 'many'"),
    ("vehicles = 20", "vehicles = -5", r"simulation\.vehicles: must be >= 1, got -5"),
    ("vehicles = 20", "vehicles = 20\ncars = 4", r"simulation\.cars: unknown key; allowed: "),
    ('name = "tiny"', 'name = "tiny"\ncolour = "red"', r"^study\.toml: colour: unknown key"),
    ('label = "FSLQR"', 'label = "FSLQR"\nq = 3', r"controllers\[1\]\.q: unknown key"),
    ("speed_kmh = 35\n", "speed_kmh = -20\n", r"roads\[1\]\.speed_kmh: must be > 0, got -20"),
    ("speed_kmh = [35, 70]", "speed_kmh = [35, -70]",
     r"roads\[0\]\.speed_kmh\[1\]: must be > 0, got -70"),
    ('road_class = ["B", "C"]', 'road_class = ["B", "Z"]',
     r"roads\[0\]\.road_class\[1\]: must be one of A, B, C, D, E, F, G, H, got 'Z'"),
    ('kind = "bump"', 'kind = "pothole"', r"roads\[1\]\.kind: must be one of random, bump"),
    ('name = "fslqr"', 'name = "hinf"', r"controllers\[1\]\.name: must be one of .*fslqr"),
    ('name = "passive"', 'name = "pid"\nweights = [1, 2, 3, 4]',
     r"controllers\[0\]: weights apply to .*, not to 'pid'"),
    ('name = "fslqr"', 'name = "fslqr"\nweights = [1, "x", 3, 4]',
     r"controllers\[1\]\.weights\[1\]: must be a number, got 'x'"),
    ("schema_version = 1", "schema_version = 2", r"schema_version: must be 1 .*got 2"),
    ("duration_s = 0.4", "duration_s = 0.0005",
     r"simulation\.duration_s: must be a whole number of time steps"),
    ("ms_percent = 5.0", "ms_percent = 5.0\nms = [900.0, 1000.0]",
     r"uncertainty\[0\]\.ms_percent: give ms or ms_percent, not both"),
    ("mu = [110.0, 118.0]", "mu = [118.0, 110.0]", r"uncertainty\[0\]\.mu: must have low <= high"),
    ('label = "noisy"', 'label = "noisy"\nacc_std = -0.1',
     r"sensors\[0\]\.acc_std: must be >= 0, got -0.1"),
    ("chunk_size = 8", "chunk_size = 0", r"simulation\.chunk_size: must be >= 1, got 0"),
]


@pytest.mark.parametrize("old, new, message", BAD, ids=[b[2][:40] for b in BAD])
def test_bad_study_file_is_one_clear_error_and_writes_nothing(tmp_path, capsys, old, new,
                                                              message):
    assert old in TINY
    path = write(tmp_path, TINY.replace(old, new, 1))
    with pytest.raises(SuspensionError, match=message):
        load_study(path)
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        main(["study", "run", str(path), "--out", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("suspensim: error: study.toml: ") and "\n" not in err
    assert not out.exists()


def test_empty_controller_list_and_missing_sections(tmp_path):
    with pytest.raises(SuspensionError, match=r"controllers: must be an array of tables"):
        normalise_study({"schema_version": 1, "controllers": "lqr", "roads": [],
                         "simulation": {"vehicles": 1}})
    head, rest = TINY.split("[[controllers]]", 1)
    no_controllers = head.replace('name = "tiny"\n', 'name = "tiny"\ncontrollers = []\n') + \
        "[[roads]]" + rest.split("[[roads]]", 1)[1]
    with pytest.raises(SuspensionError, match=r"^study\.toml: controllers: must not be empty"):
        load_study(write(tmp_path, no_controllers))
    with pytest.raises(SuspensionError, match=r"simulation: is required"):
        normalise_study({"schema_version": 1, "controllers": [{"name": "lqr"}],
                         "roads": [{"kind": "bump", "speed_kmh": 30}]})
    with pytest.raises(SuspensionError, match=r"schema_version: is required"):
        normalise_study({"controllers": [{"name": "lqr"}]})
    with pytest.raises(SuspensionError, match=r"is not valid TOML"):
        load_study(write(tmp_path, "schema_version = = 1", "broken.toml"))
    with pytest.raises(SuspensionError, match=r"does not exist"):
        load_study(tmp_path / "missing.toml")
    with pytest.raises(SuspensionError, match=r"Study needs a normalised study"):
        Study({"schema_version": 99})


def test_duplicate_labels_are_refused(tmp_path):
    text = TINY.replace('label = "FSLQR"', 'label = "passive"')
    with pytest.raises(SuspensionError, match=r"controllers\[1\]\.label: must be unique"):
        load_study(write(tmp_path, text))


# --- the numbers ------------------------------------------------------------------------

def test_table_has_every_car_once_and_matches_a_direct_simulation(tiny_run):
    study, _, table = tiny_run
    n = study.vehicles
    assert len(table) == n * len(study.scenarios)
    counts = table.groupby("scenario")["vehicle"].apply(lambda v: sorted(v.tolist()))
    assert all(v == list(range(n)) for v in counts)
    # scenario 1: FSLQR, class B, 35 km/h; recomputed through the public simulator in one batch
    sc = study.scenarios[1]
    assert (sc.controller, dict(sc.road)["road_class"], dict(sc.road)["speed_kmh"]) == \
        ("FSLQR", "B", 35.0)
    ref = simulate(make_controller("fslqr", QuarterCar()), RandomRoad("B", 35.0),
                   duration=0.4, warmup=0.1, samples=n, seed=sc.seed, noise=SensorNoise(),
                   ranges=ParameterRanges(ms=(962 * 0.95, 962 * 1.05), mu=(110.0, 118.0)),
                   record="stats")
    rows = table[table["scenario"] == 1].sort_values("vehicle")
    np.testing.assert_array_equal(rows["ms"], ref.ms)
    np.testing.assert_array_equal(rows["rms_acc"], ref.rms["acc"])
    np.testing.assert_array_equal(rows["peak_dtlc"], ref.peak["dtlc"])
    assert np.all((rows["ms"] >= 962 * 0.95) & (rows["ms"] <= 962 * 1.05))
    # the bump scenario (passive) against a direct simulation too
    bump = [s for s in study.scenarios if dict(s.road)["kind"] == "bump"][0]
    ref = simulate(make_controller("passive", QuarterCar()), Bump(start_s=0.1), duration=0.6,
                   warmup=0.1, samples=n, seed=bump.seed, noise=SensorNoise(),
                   ranges=ParameterRanges(ms=(962 * 0.95, 962 * 1.05), mu=(110.0, 118.0)),
                   record="stats")
    rows = table[table["scenario"] == bump.index].sort_values("vehicle")
    np.testing.assert_array_equal(rows["rms_swsc"], ref.rms["swsc"])


def test_controllers_on_a_road_share_cars_and_speeds_differ(tiny_run):
    study, _, table = tiny_run
    by = {s.index: s for s in study.scenarios}
    a, b = table[table["scenario"] == 0], table[table["scenario"] == 1]
    assert by[0].seed == by[1].seed and by[0].controller != by[1].controller
    np.testing.assert_array_equal(a["ms"].to_numpy(), b["ms"].to_numpy())
    c = table[table["scenario"] == 2]  # class B at 70 km/h: a different environment
    assert by[2].seed != by[0].seed
    assert not np.array_equal(a["ms"].to_numpy(), c["ms"].to_numpy())


def test_sensor_grades_and_uncertainty_levels_share_the_cars_of_a_road(tmp_path):
    text = TINY.replace('[[sensors]]\nlabel = "noisy"', '[[sensors]]\nlabel = "noisy"\n\n'
                        '[[sensors]]\nlabel = "ideal"\nenabled = false\n\n'
                        '[[uncertainty]]\nlabel = "none"')
    text = text.replace("vehicles = 20", "vehicles = 4").replace(
        'road_class = ["B", "C"]', 'road_class = "B"').replace("speed_kmh = [35, 70]",
                                                               "speed_kmh = 35")
    study = load_study(write(tmp_path, text))
    assert len(study.scenarios) == 2 * 2 * 2 * 2
    run_study(study, tmp_path / "run")
    t = read_results(tmp_path / "run")
    road = t[t["road_kind"] == "random"]
    assert road["seed"].nunique() == 1
    key = ["vehicle"]
    pick = {(c, s, u): g.set_index(key) for (c, s, u), g in
            road.groupby(["controller", "sensors", "uncertainty"])}
    # the passive car reads no sensor: the grades give it exactly the same ride
    pd.testing.assert_series_equal(pick["passive", "noisy", "5pct"]["rms_acc"],
                                   pick["passive", "ideal", "5pct"]["rms_acc"])
    assert not pick["FSLQR", "noisy", "5pct"]["rms_acc"].equals(
        pick["FSLQR", "ideal", "5pct"]["rms_acc"])
    # the level without uncertainty keeps the nominal masses; the road profile is shared
    assert (pick["passive", "noisy", "none"]["ms"] == 962.0).all()
    assert not (pick["passive", "noisy", "5pct"]["ms"] == 962.0).any()


def test_results_do_not_depend_on_chunking_or_on_the_rest_of_the_study(tiny_run, tmp_path):
    study, _, table = tiny_run
    one_chunk = load_study(write(tmp_path, TINY.replace("chunk_size = 8", "chunk_size = 20")))
    run_study(one_chunk, tmp_path / "one")
    pd.testing.assert_frame_equal(read_results(tmp_path / "one"), table, check_exact=True)
    # drop the class-B road and the bump: the class-C scenarios keep their numbers
    fewer = TINY.replace('road_class = ["B", "C"]', 'road_class = "C"')
    fewer = fewer.split("[[roads]]\nkind = \"bump\"")[0] + "[[sensors]]" + \
        fewer.split("[[sensors]]")[1]
    small = load_study(write(tmp_path, fewer, "fewer.toml"))
    assert len(small.scenarios) == 4
    run_study(small, tmp_path / "fewer")
    other = read_results(tmp_path / "fewer")
    mine = table[table["road_class"] == "C"].reset_index(drop=True)
    cols = ["vehicle", "seed", "ms", "mu", "rms_acc", "rms_dtlc", "peak_swsc"]
    pd.testing.assert_frame_equal(other[cols], mine[cols], check_exact=True)


def test_summary_matches_numpy(tiny_run):
    study, out, table = tiny_run
    summary = pd.read_csv(out / "summary.csv", keep_default_na=False, na_values=[""])
    rows = table[(table["scenario"] == 5) & (table["status"] == "ok")]["rms_dtlc"].to_numpy()
    got = summary[(summary["scenario"] == 5) & (summary["quantity"] == "rms_dtlc")].iloc[0]
    assert got["mean"] == pytest.approx(rows.mean(), rel=1e-12)
    assert got["std"] == pytest.approx(rows.std(ddof=1), rel=1e-12)
    for p in (5, 50, 95):
        assert got[f"p{p}"] == pytest.approx(np.percentile(rows, p), rel=1e-12)
    # improvement over the passive car of the same environment (scenario 4), Table 4's sign
    passive = table[(table["scenario"] == 4)]["rms_dtlc"].mean()
    assert got["improvement_pct"] == pytest.approx(100 * (passive - rows.mean()) / passive)
    again = summarise(table, study)
    assert len(again) == len(study.scenarios) * 10  # RMS and peak of 4 metrics, aw, vdv


def test_unstable_cars_are_data_not_errors(tmp_path):
    # a negative sky-hook gain pumps energy into the body: every car is unstable
    text = TINY.replace('name = "fslqr"', 'name = "pid"\ngains = [0.0, -80000.0, 0.0]')
    text = text.replace("vehicles = 20", "vehicles = 3")
    study = load_study(write(tmp_path, text))
    run_study(study, tmp_path / "run")
    table = read_results(tmp_path / "run")
    bad = table[table["controller"] == "FSLQR"]
    assert len(bad) == 3 * 5 and (bad["spectral_radius"] > 1).all()
    assert bad["status"].eq("unstable").all()
    assert table[table["controller"] == "passive"]["status"].eq("ok").all()
    summary = summarise(table, study)
    rows = summary[summary["controller"] == "FSLQR"]
    assert (rows["unstable"] == 3).all() and (rows["ok"] == 0).all() and rows["mean"].isna().all()


# --- the run directory --------------------------------------------------------------------

def test_refuses_to_mix_runs(tiny_run, tmp_path):
    study, out, _ = tiny_run
    with pytest.raises(SuspensionError, match="already holds a run of this study; pass --resume"):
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


def test_partial_run_show_and_resume(tiny_run, tmp_path, capsys):
    study, out, table = tiny_run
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


def main_ok(argv) -> int:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code


def test_cli_run_writes_everything_and_show_prints_it(tmp_path, capsys):
    small = TINY.replace('road_class = ["B", "C"]', 'road_class = "B"') + \
        '\n[outputs]\nmetrics = ["acc", "dtlc"]\n'
    path = write(tmp_path, small)
    out = tmp_path / "run"
    assert main_ok(["study", "run", str(path), "--out", str(out), "--json"]) == 0
    import json

    payload = json.loads(capsys.readouterr().out)
    assert payload["computed"] == payload["chunks"] and payload["vehicles"] == 6 * 20
    names = {Path(f).name for f in payload["files"]}
    assert {"results.parquet", "summary.csv", "study.md", "rms_acc_vs_speed.png",
            "rms_acc_boxplot.png"} <= names
    for f in payload["files"]:
        assert Path(f).stat().st_size > 0
    md = (out / "study.md").read_text()
    assert "# Study: tiny" in md and "![rms_acc_boxplot]" in md
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 120 and table["status"].eq("ok").all()
    assert main_ok(["study", "show", str(out)]) == 0
    shown = capsys.readouterr().out
    assert "tiny (complete): 120 of 120 cars" in shown and "FSLQR" in shown
    assert main_ok(["study", "run", str(path), "--out", str(out), "--resume"]) == 0
    assert "computed 0 of" in capsys.readouterr().out
    assert main_ok(["study", "run", str(path), "--out", str(out), "--workers", "2",
                    "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "--workers or --scheduler, not both" in capsys.readouterr().err


def test_in_process_run_does_not_import_dask(tmp_path):
    path = write(tmp_path, TINY.replace("vehicles = 20", "vehicles = 2"))
    code = ("import sys; from suspensim.studies import load_study, run_study; "
            f"run_study(load_study({str(path)!r}), {str(tmp_path / 'r')!r}); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('dask', 'distributed')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600, check=True)
    assert done.stdout.strip() == "[]"


KILL_STUDY = """
schema_version = 1
name = "to-be-killed"
[[controllers]]
name = "passive"
[[controllers]]
name = "fslqr"
[[roads]]
kind = "random"
road_class = "C"
speed_kmh = 50
[simulation]
vehicles = 160
duration_s = 1.5
chunk_size = 8
seed = 5
[outputs]
figures = false
"""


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
