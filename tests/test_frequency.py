"""Frequency responses: the sampled loop against the continuous car, the invariant points."""

from __future__ import annotations

import numpy as np
import pytest

from suspensim import QuarterCar
from suspensim.controllers import FSLQR, LQG, PID, FullStateLQR, Passive, lqr_design
from suspensim.controllers.h2 import H2FSLQR, StaticOutputFeedback
from suspensim.controllers.skyhook import Skyhook
from suspensim.frequency import (
    continuous_response,
    frequency_response,
    invariant_frequencies,
)
from suspensim._checks import SuspensionError
from suspensim.signals import PERFORMANCE

CAR = QuarterCar()
CAR0 = CAR.replace(ct=0.0)  # the invariant points are exact without tyre damping


def _laws(car):
    k = lqr_design(car).gain
    return [Passive(), FullStateLQR(k), FSLQR.designed(car), PID(),
            H2FSLQR(np.array([-42695.0, 0.0, -690.0, 690.0]), car), Skyhook(9e4),
            LQG(k, car), StaticOutputFeedback([1e4, 3e3], ("suspension_travel", "travel_rate"))]


@pytest.mark.parametrize("road_input", ["height", "velocity"])
def test_sampled_passive_car_matches_the_continuous_one(road_input):
    f = np.array([0.3, 1.0, 3.0, 8.0, 12.0, 20.0])
    d = frequency_response(Passive(), f, car=CAR, road_input=road_input)
    c = continuous_response(f, car=CAR, road_input=road_input)
    for k in PERFORMANCE:
        np.testing.assert_allclose(np.abs(d.response[k]), np.abs(c.response[k]), rtol=2e-3)


def test_continuous_acceleration_invariant_point_for_any_state_feedback():
    f = invariant_frequencies(CAR0)["acc"]
    for gain in (None, lqr_design(CAR0).gain, [3e4, -2e3, 5e3, -1e3]):
        r = continuous_response([f], gain=gain, car=CAR0)
        assert abs(r.response["acc"][0]) == pytest.approx(CAR0.kt / CAR0.ms, rel=1e-9)


def test_travel_invariant_point_holds_for_every_sampled_law():
    f = invariant_frequencies(CAR0)["swsc"]
    w2 = (2 * np.pi * f) ** 2
    expected = abs(CAR0.kt / (CAR0.mu * w2 - CAR0.kt)) / CAR0.z_max
    for law in _laws(CAR0):
        r = frequency_response(law, [f], car=CAR0)
        assert abs(r.response["swsc"][0]) == pytest.approx(expected, rel=1e-4), law.name


def test_sampled_acceleration_invariant_point_is_broken_by_order_dt():
    # at the samples the zero-order hold breaks the acceleration invariant by O(dt); it
    # returns as dt -> 0 (the continuous response keeps it: test_continuous_time.py)
    f = invariant_frequencies(CAR0)["acc"]
    target = CAR0.kt / CAR0.ms
    for law in _laws(CAR0):
        err = [abs(abs(frequency_response(law, [f], car=CAR0, dt=dt, instant="samples")
                       .response["acc"][0]) - target) / target for dt in (1e-3, 1e-4)]
        assert err[1] < 0.015, law.name
        assert err[1] <= err[0] + 1e-4, law.name


def test_active_laws_cut_the_body_resonance():
    f = np.logspace(-1, np.log10(3.0), 60)
    passive = np.max(frequency_response(Passive(), f).magnitude("acc"))
    for law in _laws(CAR)[1:]:
        assert np.max(frequency_response(law, f).magnitude("acc")) < passive, law.name


def test_errors():
    with pytest.raises(SuspensionError, match="below the Nyquist frequency 500"):
        frequency_response(Passive(), [600.0])
    with pytest.raises(SuspensionError, match="frequency_hz must be positive"):
        frequency_response(Passive(), [0.0, 1.0])
    with pytest.raises(SuspensionError, match="road_input must be one of"):
        frequency_response(Passive(), [1.0], road_input="slope")
    with pytest.raises(SuspensionError, match="output must be one of"):
        frequency_response(Passive(), [1.0]).magnitude("force")
    with pytest.raises(SuspensionError, match="Incompatible dimensions of gain"):
        continuous_response([1.0], gain=[1.0, 2.0])
