"""Sky-hook: the tuned damping is a minimum of the cost; the structure is PID's."""

from __future__ import annotations

import numpy as np
import pytest

from suspensim import QuarterCar
from suspensim.analysis import stationary_stats
from suspensim.controllers import PID, h2_cost, make_controller
from suspensim.controllers.h2 import DEFAULT_ROAD, StaticOutputFeedback
from suspensim.controllers.skyhook import Skyhook, skyhook_design
from suspensim._checks import SuspensimDeprecationWarning, SuspensionError

CAR = QuarterCar()


def test_tuned_c_sky_is_a_minimum_of_the_cost():
    sky = Skyhook.designed(CAR)
    cost = h2_cost(sky)[0]
    assert cost == pytest.approx(sky.design.cost, rel=1e-9)
    for factor in (0.9, 1.1):
        assert h2_cost(Skyhook(sky.c_sky * factor))[0] > cost
    assert cost < sky.design.baselines["passive"]


def test_sensor_skyhook_is_the_leaky_pid_with_ki_c_sky():
    a = stationary_stats(Skyhook(30000.0, leak_hz=0.05), DEFAULT_ROAD).mean_rms()
    b = stationary_stats(PID(ki=30000.0, leak_hz=0.05), DEFAULT_ROAD).mean_rms()
    for k in ("swsc", "dtlc", "acc", "force"):
        assert a[k] == pytest.approx(b[k], rel=1e-9)


def test_ideal_skyhook_is_output_feedback_on_sprung_velocity():
    a = h2_cost(Skyhook(4000.0, measures="state"))[0]
    b = h2_cost(StaticOutputFeedback([4000.0], ("sprung_velocity",)))[0]
    assert a == pytest.approx(b, rel=1e-12)


def test_registry_builds_the_tuned_skyhook():
    sky = make_controller("skyhook", CAR)
    assert sky.c_sky == pytest.approx(skyhook_design(CAR).gains[0], rel=1e-9)
    assert np.isfinite(sky.describe()["cost"])


def test_errors():
    with pytest.raises(SuspensionError, match="leak_hz must be > 0"):
        Skyhook(1000.0, leak_hz=0.0)
    with pytest.raises(SuspensionError, match="measures must be one of"):
        Skyhook(1000.0, measures="gps")
    with pytest.raises(SuspensionError, match="c_sky must be finite"):
        Skyhook(float("nan"))


def test_tuned_is_a_deprecated_spelling_of_designed():
    with pytest.warns(SuspensimDeprecationWarning, match="Skyhook: 'tuned"):
        old = Skyhook.tuned(CAR, measures="state")
    new = Skyhook.designed(CAR, measures="state")
    assert old.c_sky == new.c_sky and old.measures == "state"
