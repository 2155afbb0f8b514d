"""Tests of report.md: every finding, setting, table and figure of the rerun."""

import json

from suspensim.reproduction import findings, report_markdown, tables
from suspensim.reproduction.markdown import FINDING_TITLES

FIGURES = ("fig3_bump_swsc.png", "fig4_bump_dtlc.png", "fig5_bump_acc.png",
           "fig6_road_profiles.png", "fig7_random_swsc.png", "fig8_random_dtlc.png",
           "fig9_random_acc.png")


def test_report_states_each_finding_and_every_setting(short_reproduction):
    out = short_reproduction[0]
    text = (out / "report.md").read_text()
    found = json.loads((out / "results.json").read_text())["findings"]
    assert [f["id"] for f in found] == ["limits", "swsc_raised", "acc_cut", "dtlc", "b_vs_c",
                                        "bump", "absolute_level", "published_tables",
                                        "fslqr_weights"]
    for i, f in enumerate(found, 1):
        assert f["verdict"] in ("reproduced", "partly reproduced", "not reproduced")
        assert f"### {i}. {FINDING_TITLES[f['id']]}: {f['verdict']}" in text
        assert f"Key in results.json: `{f['id']}`" in text
        assert f["ours"] in text
    for setting in ("L 6 m", "read as 6 m", "2 pi n0 sqrt(Gq(n0) V)", "warm-up",
                    "travel 0.1 mm, acceleration 0.03 m/s²", "PID integrator leak",
                    "LQR: the ideal state x", "K3 + K4 = -5.93 N s/m",
                    "FSLQR with our optimised weights"):
        assert setting in text, setting
    for name in FIGURES:
        assert f"({name})" in text


def test_report_is_a_function_of_the_run(short_run, tmp_path):
    tabs = tables(short_run)
    figures = [tmp_path / name for name in FIGURES]
    text = report_markdown(short_run, tabs, findings(short_run, tabs), figures)
    assert text.startswith("# Reproduction of Fu et al. (2023), section 4\n")
    assert "L printed as 6 mm, read as 6 m (0.6 ms is shorter than one step)" in text
    assert "f0 0.0628 Hz, n0 0.1 1/m" in text
    assert "(3 sampled cars, seed 5)" in text
    # a row each in Table 3, Table 4 and the bump table
    assert text.count("\n| LQR |") == 3 and "Cars that diverged: 0." in text
    assert text.endswith("![fig9_random_acc](fig9_random_acc.png)\n")
