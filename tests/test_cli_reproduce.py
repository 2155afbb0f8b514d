"""`suspensim reproduce` from the command line: writes every file it names."""

from __future__ import annotations

import csv
import json

import pytest

from suspensim.paper import METHODS

from conftest import run_cli


@pytest.mark.slow
def test_reproduce_writes_tables_figures_and_report(tmp_path, capsys):
    out_dir = tmp_path / "results"
    code, out, err = run_cli(["reproduce", "--out", str(out_dir), "--samples", "2", "--json"],
                         capsys)
    assert code == 0, err
    payload = json.loads(out)
    files = {p.split("/")[-1] for p in payload["files"]}
    for name in ("table3.csv", "table4.csv", "report.md", "results.json",
                 "fig3_bump_swsc.png", "fig6_road_profiles.png", "fig9_random_acc.png"):
        assert name in files
        assert (out_dir / name).stat().st_size > 0
    with open(out_dir / "table3.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["method"] for r in rows] == list(METHODS)
    # our numbers are computed, not copied: they differ from the published ones
    lqr = rows[0]
    assert float(lqr["acc_C_ours"]) != pytest.approx(float(lqr["acc_C_paper"]), rel=1e-3)


def test_reproduce_refuses_bad_samples(tmp_path, capsys):
    code, _, err = run_cli(["reproduce", "--out", str(tmp_path / "r"), "--samples", "0"], capsys)
    assert code == 2
    assert err.startswith("suspensim: error:") and "--samples" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r").exists()
