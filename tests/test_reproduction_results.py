"""Tests of results.json and the CSV writer of a rerun."""

import csv
import json

import numpy as np
import pytest

from conftest import SHORT_REPRODUCTION
from suspensim import PAPER_VEHICLE
from suspensim.controllers import PAPER_FSLQR_WEIGHTS, lqr_design
from suspensim.reproduction.results import write_csv, write_json
from suspensim.reproduction.tables import TABLE3_FIELDS

OPTIONS = SHORT_REPRODUCTION


def test_results_json_holds_the_tables_and_settings(short_reproduction):
    out = short_reproduction[0]
    results = json.loads((out / "results.json").read_text())
    with (out / "table3.csv").open(newline="") as fh:
        t3 = list(csv.DictReader(fh))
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


def test_results_json_keys(short_reproduction):
    results = json.loads((short_reproduction[0] / "results.json").read_text())
    assert list(results) == ["settings", "table3", "table4", "bump", "bump_car0",
                             "exact_noise_free", "exact_mass_corners", "exact_pid_slow_leak",
                             "fslqr_optimised", "findings", "timings_s", "files"]


def test_csv_keeps_every_digit(tmp_path):
    path = write_csv(tmp_path / "t.csv", ("method", "x"),
                     [{"method": "LQR", "x": np.float64(0.1) + 0.2}])
    with path.open(newline="") as fh:
        (row,) = csv.DictReader(fh)
    assert float(row["x"]) == 0.1 + 0.2 and row["method"] == "LQR"


def test_json_writes_nan_as_null(tmp_path):
    path = write_json(tmp_path / "r.json", {"a": np.array([1.0, np.nan]), "n": np.int64(3)})
    assert json.loads(path.read_text()) == {"a": [1.0, None], "n": 3}
