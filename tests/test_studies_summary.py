"""A study's summary table, its overview rows and the summary of a partial run."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from study_files import tiny_run

from suspensim import SuspensionError
from suspensim.studies import overview, run_study, run_summary, summarise


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return tiny_run(tmp_path_factory)


def test_summary_matches_numpy(tiny):
    study, out, table = tiny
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
    assert list(again.columns[13:19]) == ["vehicles", "ok", "unstable", "diverged",
                                          "within_limits_pct", "quantity"]


def test_overview_rows_and_the_summary_of_a_run(tiny, tmp_path):
    study, out, table = tiny
    status, summary = run_summary(out)
    assert status["complete"] and len(summary) == len(summarise(table, study))
    header, rows = overview(summary, ["acc"])
    assert header[-1] == "RMS acc" and len(rows) == len(study.scenarios)
    fslqr = rows[1]
    assert fslqr[:5] == ["1", "FSLQR", "random", "B", "35"]
    assert fslqr[7] == "20/20" and fslqr[-1].endswith(" %)")
    assert "%" not in rows[0][-1]  # the passive car is the reference itself
    run_study(study, tmp_path / "empty")
    for p in (tmp_path / "empty" / "chunks").glob("*.parquet"):
        p.unlink()
    with pytest.raises(SuspensionError, match=r"no chunk finished yet \(0 of 30\)"):
        run_summary(tmp_path / "empty")
