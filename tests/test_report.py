"""Tests of the paper's case and the rerun of section 4: files, tables, numbers, report."""

import csv
import json

import numpy as np
import pytest

from suspensim import (
    DEFAULT_NOISE,
    PAPER_RANGES,
    PAPER_VEHICLE,
    RandomRoad,
    SuspensionError,
    simulate,
    stationary_stats,
)
from suspensim.controllers import PAPER_FSLQR_WEIGHTS, lqr_design
from suspensim.paper import (
    METHODS,
    PAPER_CASE,
    TABLE3,
    TABLE4,
    TABLE_CLASSES,
    PaperCase,
    table_column,
)
from suspensim.signals import PERFORMANCE
from suspensim.report import (
    TABLE3_FIELDS,
    TABLE4_FIELDS,
    ReproductionSettings,
    pooled_rms,
    reproduce,
)

#: A short rerun: few cars, short records (the default run takes about a minute).
OPTIONS = {"samples": 3, "seed": 5, "random_duration_s": 2.0, "warmup_s": 1.0,
           "bump_duration_s": 1.5, "plot_duration_s": 1.0}
FIGURES = ("fig3_bump_swsc.png", "fig4_bump_dtlc.png", "fig5_bump_acc.png",
           "fig6_road_profiles.png", "fig7_random_swsc.png", "fig8_random_dtlc.png",
           "fig9_random_acc.png")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    messages = []
    paths = reproduce(out, log=messages.append, **OPTIONS)
    return out, paths, messages


def _read_csv(path):
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        return reader.fieldnames, list(reader)


def test_every_file_is_written_and_listed(run):
    out, paths, messages = run
    names = {p.name for p in paths}
    assert names == {"table3.csv", "table4.csv", "bump.csv", "results.json", "report.md",
                     *FIGURES}
    assert all(p.parent == out and p.stat().st_size > 0 for p in paths)
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert set(json.loads((out / "results.json").read_text())["files"]) == names
    assert any("bump" in m for m in messages) and messages[-1].startswith("done in")


def test_table3_has_the_papers_rows_columns_and_values(run):
    fields, rows = _read_csv(run[0] / "table3.csv")
    assert tuple(fields) == TABLE3_FIELDS
    assert [r["method"] for r in rows] == ["LQR", "FSLQR", "Passive control", "PID"]
    for row in rows:
        for metric in PERFORMANCE:
            for road_class in TABLE_CLASSES:
                col = table_column(metric, road_class)
                assert float(row[f"{col}_paper"]) == TABLE3[row["method"]][col]
                p05, ours, p95 = (float(row[f"{col}_{k}"]) for k in ("p05", "ours", "p95"))
                assert 0 < p05 <= p95 and float(row[f"{col}_std"]) >= 0
                assert ours > 0


def test_table3_cell_equals_an_independent_simulation(run):
    # FSLQR, DTLc, class C: the RMS over every sample of every car of the time series
    _, rows = _read_csv(run[0] / "table3.csv")
    row = next(r for r in rows if r["method"] == "FSLQR")
    ctrl = PAPER_CASE.controller("FSLQR")
    series = simulate(ctrl, RandomRoad("C", 35.0), car=PAPER_VEHICLE, dt=1e-3,
                      duration=OPTIONS["random_duration_s"], warmup=OPTIONS["warmup_s"],
                      samples=OPTIONS["samples"], seed=OPTIONS["seed"], noise=DEFAULT_NOISE,
                      ranges=PAPER_RANGES, record="series")
    dtlc = series.signals["dtlc"]
    assert float(row["dtlc_C_ours"]) == pytest.approx(np.sqrt(np.mean(dtlc ** 2)), rel=1e-9)
    per_car = np.sqrt(np.mean(dtlc ** 2, axis=1))
    assert float(row["dtlc_C_std"]) == pytest.approx(np.std(per_car, ddof=1), rel=1e-9)
    exact = stationary_stats(ctrl, RandomRoad("C", 35.0), noise=DEFAULT_NOISE)
    assert float(row["dtlc_C_exact"]) == pytest.approx(exact.rms["dtlc"][0], rel=1e-12)


def test_table3_passive_class_b_is_half_of_class_c_exactly():
    # a linear car on a linear road filter: RMS scales with sqrt(Gq) = sqrt(64 / 256)
    c = stationary_stats(PAPER_CASE.controller("Passive control"), RandomRoad("C", 35.0))
    b = stationary_stats(PAPER_CASE.controller("Passive control"), RandomRoad("B", 35.0))
    for metric in PERFORMANCE:
        assert b.rms[metric][0] / c.rms[metric][0] == pytest.approx(0.5, rel=1e-9)


def test_table4_is_our_table3_relative_to_passive(run):
    _, t3 = _read_csv(run[0] / "table3.csv")
    fields, t4 = _read_csv(run[0] / "table4.csv")
    assert tuple(fields) == TABLE4_FIELDS
    assert [r["method"] for r in t4] == list(METHODS)
    passive = next(r for r in t3 if r["method"] == "Passive control")
    for r3, r4 in zip(t3, t4):
        for metric in PERFORMANCE:
            for road_class in TABLE_CLASSES:
                col = table_column(metric, road_class)
                for kind in ("ours", "exact"):
                    p, v = float(passive[f"{col}_{kind}"]), float(r3[f"{col}_{kind}"])
                    assert float(r4[f"{col}_{kind}"]) == pytest.approx(100 * (p - v) / p,
                                                                       abs=1e-9)
                assert float(r4[f"{col}_paper"]) == TABLE4[r4["method"]][col]
                assert float(r4[f"{col}_p05"]) <= float(r4[f"{col}_p95"])
    row = next(r for r in t4 if r["method"] == "Passive control")
    assert all(float(row[f]) == 0.0 for f in TABLE4_FIELDS[1:] if not f.endswith("paper"))


def test_results_json_holds_the_tables_and_settings(run):
    out = run[0]
    results = json.loads((out / "results.json").read_text())
    _, t3 = _read_csv(out / "table3.csv")
    for row_json, row_csv in zip(results["table3"], t3):
        assert row_json["method"] == row_csv["method"]
        for key in TABLE3_FIELDS[1:]:
            assert row_json[key] == float(row_csv[key])
    settings = results["settings"]
    assert settings["samples"] == OPTIONS["samples"] and settings["seed"] == OPTIONS["seed"]
    assert settings["bump"]["length_m"] == 6.0 and settings["dt_s"] == 1e-3
    assert settings["random_road"]["warmup_s"] == OPTIONS["warmup_s"]
    assert settings["sensor_noise"] == {"travel_std_m": 1e-4, "acc_std_m_s2": 0.03}
    gain = lqr_design(PAPER_VEHICLE, PAPER_FSLQR_WEIGHTS).gain
    assert settings["controllers"]["FSLQR"]["k3_plus_k4"] == pytest.approx(gain[2] + gain[3])
    assert abs(results["fslqr_optimised"]["k3_plus_k4"]) < 1e-6  # eq. 17 met
    assert results["fslqr_optimised"]["objective"] < settings["controllers"]["FSLQR"]["objective"]


def test_bump_table_peaks_are_the_simulated_ones(run):
    _, rows = _read_csv(run[0] / "bump.csv")
    row = next(r for r in rows if r["method"] == "Passive control")
    result = simulate(PAPER_CASE.controller("Passive control"), PAPER_CASE.bump(),
                      duration=OPTIONS["bump_duration_s"], samples=OPTIONS["samples"],
                      seed=OPTIONS["seed"], record="series")
    peaks = np.max(np.abs(result.signals["acc"]), axis=1)
    assert float(row["acc_peak"]) == pytest.approx(np.mean(peaks), rel=1e-9)
    assert float(row["force_peak"]) == 0.0


def test_report_states_each_finding_and_every_setting(run):
    out = run[0]
    text = (out / "report.md").read_text()
    found = json.loads((out / "results.json").read_text())["findings"]
    assert [f["id"] for f in found] == ["limits", "swsc_raised", "acc_cut", "dtlc", "b_vs_c",
                                        "bump", "absolute_level", "published_tables",
                                        "fslqr_weights"]
    for i, f in enumerate(found, 1):
        assert f["verdict"] in ("reproduced", "partly reproduced", "not reproduced")
        assert f"### {i}. {f['id']}: {f['verdict']}" in text
        assert f["ours"] in text
    for setting in ("L 6 m", "read as 6 m", "2 pi n0 sqrt(Gq(n0) V)", "warm-up",
                    "travel 0.1 mm, acceleration 0.03 m/s²", "PID integrator leak",
                    "LQR: the ideal state x", "K3 + K4 = -5.93 N s/m",
                    "FSLQR with our optimised weights"):
        assert setting in text, setting
    for name in FIGURES:
        assert f"({name})" in text


def test_published_table4_follows_table3_except_pid_class_c():
    # an independent check of the transcription: Table 4 = 100 (passive - x) / passive
    for method in METHODS:
        for col, value in TABLE3[method].items():
            base = TABLE3["Passive control"][col]
            recomputed = 100 * (base - value) / base
            if method == "PID" and col.endswith("_C"):
                assert abs(recomputed - TABLE4[method][col]) > 10
            else:
                assert recomputed == pytest.approx(TABLE4[method][col], abs=0.4)


def test_pooled_rms_is_the_rms_of_all_samples():
    x = np.array([[1.0, -1.0, 1.0, -1.0], [3.0, 3.0, -3.0, -3.0]])
    per_car = np.sqrt(np.mean(x ** 2, axis=1))
    assert pooled_rms(per_car) == pytest.approx(np.sqrt(5.0))
    assert np.isnan(pooled_rms([]))


def test_paper_case_builds_the_table2_designs():
    gains = {m: PAPER_CASE.controller(m) for m in METHODS}
    np.testing.assert_allclose(gains["LQR"].gain, lqr_design(PAPER_VEHICLE, (2, 1, 5, 0)).gain)
    assert gains["PID"].gains == (0.0, 80_000.0, 0.0)
    assert PAPER_CASE.bump().height_m == 0.05 and PAPER_CASE.bump().length_m == 6.0
    assert PAPER_CASE.random_road("B").roughness == 64e-6


@pytest.mark.parametrize("options, message", [
    ({"samples": 0}, "samples must be an integer >= 1; got 0"),
    ({"seed": -1}, "seed must be an integer >= 0; got -1"),
    ({"random_duration_s": -2.0}, "random_duration_s must be > 0; got -2.0"),
    ({"warmup_s": -1}, "warmup_s must be >= 0; got -1"),
    ({"plot_duration_s": 40.0}, "plot_duration_s must be <= random_duration_s = 30; got 40"),
    ({"noise": 0.1}, "noise must be a SensorNoise; got 0.1"),
])
def test_bad_settings_are_refused(options, message):
    with pytest.raises(SuspensionError, match=message):
        ReproductionSettings(**options)


def test_bad_reproduce_calls_are_refused(tmp_path):
    with pytest.raises(SuspensionError, match=r"unknown reproduction option\(s\) \['speed'\]"):
        reproduce(tmp_path, samples=1, speed=3)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(SuspensionError, match="out_dir must be a directory; .* is a file"):
        reproduce(blocker, samples=1)


@pytest.mark.parametrize("options, message", [
    ({"dt": 0}, "dt must be > 0; got 0"),
    ({"road_classes": ("C", "Z")}, "road_classes must be one of A, B, .*got 'Z'"),
    ({"lqr_weights": (1, 2)}, "lqr_weights must be 4 numbers; got 2"),
    ({"car": "car"}, "car must be a QuarterCar; got 'car'"),
])
def test_bad_paper_case_is_refused(options, message):
    with pytest.raises(SuspensionError, match=message):
        PaperCase(**options)


def test_unknown_method_is_refused():
    with pytest.raises(SuspensionError, match="method must be one of LQR, FSLQR, Passive "
                                              "control, PID; got 'H2'"):
        PAPER_CASE.controller("H2")
