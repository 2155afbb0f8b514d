"""Tests of Tables 3-4 and the bump table of a rerun: rows, columns, values, pooled RMS."""

import csv

import numpy as np
import pytest

from conftest import SHORT_REPRODUCTION
from suspensim import (
    DEFAULT_NOISE,
    PAPER_RANGES,
    PAPER_VEHICLE,
    RandomRoad,
    simulate,
    stationary_stats,
)
from suspensim.paper import METHODS, PAPER_CASE, TABLE3, TABLE4, TABLE_CLASSES, table_column
from suspensim.reproduction.tables import (
    TABLE3_FIELDS,
    TABLE4_FIELDS,
    mass_effect,
    mc_exact_gap,
    pooled_rms,
    spread,
    tables,
)
from suspensim.signals import PERFORMANCE

OPTIONS = SHORT_REPRODUCTION


def _read_csv(path):
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        return reader.fieldnames, list(reader)


def test_table3_has_the_papers_rows_columns_and_values(short_reproduction):
    fields, rows = _read_csv(short_reproduction[0] / "table3.csv")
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


def test_table3_cell_equals_an_independent_simulation(short_reproduction):
    # FSLQR, DTLc, class C: the RMS over every sample of every car of the time series
    _, rows = _read_csv(short_reproduction[0] / "table3.csv")
    row = next(r for r in rows if r["method"] == "FSLQR")
    ctrl = PAPER_CASE.controller("FSLQR")
    series = simulate(ctrl, RandomRoad("C", 35.0), car=PAPER_VEHICLE, dt=1e-3,
                      duration=OPTIONS["random_duration_s"], warmup=OPTIONS["warmup_s"],
                      samples=OPTIONS["samples"], seed=OPTIONS["seed"], noise=DEFAULT_NOISE,
                      ranges=PAPER_RANGES, record="series")
    # each car's continuous-time RMS (the default instant), pooled over the cars
    per_car = series.rms["dtlc"]
    assert float(row["dtlc_C_ours"]) == pytest.approx(np.sqrt(np.mean(per_car ** 2)), rel=1e-9)
    assert float(row["dtlc_C_std"]) == pytest.approx(np.std(per_car, ddof=1), rel=1e-9)
    # at the samples it is the RMS over every sample of every car of the time series
    dtlc = series.signals["dtlc"]
    np.testing.assert_allclose(series.rms_samples["dtlc"], np.sqrt(np.mean(dtlc ** 2, axis=1)),
                               rtol=1e-12)
    exact = stationary_stats(ctrl, RandomRoad("C", 35.0), noise=DEFAULT_NOISE)
    assert float(row["dtlc_C_exact"]) == pytest.approx(exact.rms["dtlc"][0], rel=1e-12)


def test_table3_passive_class_b_is_half_of_class_c_exactly():
    # a linear car on a linear road filter: RMS scales with sqrt(Gq) = sqrt(64 / 256)
    c = stationary_stats(PAPER_CASE.controller("Passive control"), RandomRoad("C", 35.0))
    b = stationary_stats(PAPER_CASE.controller("Passive control"), RandomRoad("B", 35.0))
    for metric in PERFORMANCE:
        assert b.rms[metric][0] / c.rms[metric][0] == pytest.approx(0.5, rel=1e-9)


def test_table4_is_our_table3_relative_to_passive(short_reproduction):
    _, t3 = _read_csv(short_reproduction[0] / "table3.csv")
    fields, t4 = _read_csv(short_reproduction[0] / "table4.csv")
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


def test_bump_table_peaks_are_the_simulated_ones(short_reproduction):
    _, rows = _read_csv(short_reproduction[0] / "bump.csv")
    row = next(r for r in rows if r["method"] == "Passive control")
    result = simulate(PAPER_CASE.controller("Passive control"), PAPER_CASE.bump(),
                      duration=OPTIONS["bump_duration_s"], samples=OPTIONS["samples"],
                      seed=OPTIONS["seed"], record="series")
    peaks = np.max(np.abs(result.signals["acc"]), axis=1)
    assert float(row["acc_peak"]) == pytest.approx(np.mean(peaks), rel=1e-9)
    assert float(row["force_peak"]) == 0.0


def test_the_csv_files_hold_the_tables_of_the_run(short_reproduction, short_run):
    tabs = tables(short_run)
    for name, rows in (("table3.csv", tabs.table3), ("table4.csv", tabs.table4),
                       ("bump.csv", tabs.bump)):
        _, written = _read_csv(short_reproduction[0] / name)
        assert [r["method"] for r in written] == [r["method"] for r in rows]
        for row_csv, row in zip(written, rows):
            assert all(float(row_csv[k]) == v for k, v in row.items() if k != "method")
    assert list(tabs.by_method("bump")) == list(METHODS)


def test_bump_phases_split_car_0_at_the_bump(short_run):
    phases = tables(short_run).bump_car0
    passive = short_run.bump_series["Passive control"]
    largest = np.max(np.abs(passive.signals["swsc"][0]))
    assert max(phases["Passive control"]["swsc_rise"],
               phases["Passive control"]["swsc_after"]) <= largest
    # full-state LQR reads the ideal state: the sensor noise does not reach its curve
    assert phases["LQR"]["acc_noise_rms"] == 0.0
    assert phases["FSLQR"]["acc_noise_rms"] > 0.0


def test_mass_effect_and_monte_carlo_gap_are_relative_differences(short_run):
    tabs = tables(short_run)
    effect = mass_effect(short_run)
    assert 0 < effect < 0.2
    gap = mc_exact_gap(tabs.table3)
    row = tabs.by_method("table3")["LQR"]
    assert gap >= abs(row["acc_C_ours"] / row["acc_C_exact"] - 1.0)


def test_pooled_rms_is_the_rms_of_all_samples():
    x = np.array([[1.0, -1.0, 1.0, -1.0], [3.0, 3.0, -3.0, -3.0]])
    per_car = np.sqrt(np.mean(x ** 2, axis=1))
    assert pooled_rms(per_car) == pytest.approx(np.sqrt(5.0))
    assert np.isnan(pooled_rms([]))


def test_spread_of_one_car_has_no_deviation_and_of_none_is_missing():
    one = spread(np.array([0.3]))
    assert one == {"ours": pytest.approx(0.3), "std": 0.0, "p05": 0.3, "p95": 0.3}
    assert all(np.isnan(v) for v in spread(np.array([])).values())
