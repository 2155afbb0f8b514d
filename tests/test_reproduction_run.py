"""Tests of the rerun's settings and of the frozen record of what it simulated."""

import dataclasses

import numpy as np
import pytest

from suspensim import SuspensionError
from suspensim.paper import METHODS, TABLE_CLASSES
from suspensim.reproduction import ReproductionSettings
from suspensim.signals import PERFORMANCE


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


def test_bad_settings_name_their_argument():
    with pytest.raises(SuspensionError) as err:
        ReproductionSettings(plot_duration_s=40.0)
    assert err.value.argument == "plot_duration_s"


def test_the_run_is_a_frozen_record_of_every_method_and_road(short_run):
    with pytest.raises(dataclasses.FrozenInstanceError):
        short_run.random = {}
    assert list(short_run.random) == list(TABLE_CLASSES)
    for road_class in TABLE_CLASSES:
        assert list(short_run.random[road_class]) == list(METHODS)
        for method in METHODS:
            result = short_run.random[road_class][method]
            assert result.samples == short_run.settings.samples and result.ok.all()
            corners = short_run.mass_corners[road_class][method]
            assert all(len(corners[m]) == 4 for m in PERFORMANCE)
    assert list(short_run.timings) == ["random_roads_s", "bump_s", "optimised_fslqr_s"]


def test_the_figures_car_is_car_0_of_the_monte_carlo(short_run):
    series = short_run.bump_series["Passive control"]
    stats = short_run.bump["Passive control"]
    assert series.ms[0] == stats.ms[0] and series.mu[0] == stats.mu[0]
    peak = np.max(np.abs(series.signals["acc"][0]))
    assert peak == pytest.approx(stats.peak["acc"][0], rel=1e-12)


def test_the_slow_leak_pid_has_a_tenth_of_the_leak(short_run):
    pid = short_run.settings.case.controller("PID")
    for road_class in TABLE_CLASSES:
        assert short_run.pid_leak[road_class]["leak_hz"] == pytest.approx(pid.leak_hz / 10)
