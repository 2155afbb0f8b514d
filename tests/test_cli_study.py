"""``suspensim study run`` and ``suspensim study show``."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from study_files import TINY, main_ok, write


@pytest.mark.slow
def test_cli_run_writes_everything_and_show_prints_it(tmp_path, capsys):
    small = TINY.replace('road_class = ["B", "C"]', 'road_class = "B"') + \
        '\n[outputs]\nmetrics = ["acc", "dtlc"]\n'
    path = write(tmp_path, small)
    out = tmp_path / "run"
    assert main_ok(["study", "run", str(path), "--out", str(out), "--json"]) == 0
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


def test_show_json_and_a_run_with_nothing_done(tmp_path, capsys):
    path = write(tmp_path, TINY.replace("samples = 20", "samples = 2")
                 + "\n[outputs]\nfigures = false\n")
    out = tmp_path / "run"
    assert main_ok(["study", "run", str(path), "--out", str(out)]) == 0
    capsys.readouterr()
    assert main_ok(["study", "show", str(out), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["complete"] and shown["vehicles_done"] == 20 and "study" not in shown
    assert {r["quantity"] for r in shown["summary"]} >= {"rms_acc", "aw"}
    for p in (out / "chunks").glob("*.parquet"):
        p.unlink()
    assert main_ok(["study", "show", str(out)]) == 2
    assert "no chunk finished yet" in capsys.readouterr().err
