"""The H2 optimiser: the LQR check of the descent, damping, and what it refuses."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from suspensim import QuarterCar, VehicleBatch
from suspensim.controllers import lqr_design
from suspensim.controllers._h2problem import DEFAULT_ROAD, continuous_problem
from suspensim.controllers._optimise import _bfgs, optimise_family, smallest_damping
from suspensim.controllers.h2 import fslqr_family, h2_design, output_family
from suspensim._checks import SuspensionError

CAR = QuarterCar()
Q = (2.0, 1.0, 5.0, 0.0)
ALL_STATES = ("suspension_travel", "tyre_deflection", "sprung_velocity", "unsprung_velocity")


@pytest.fixture(scope="module")
def design():
    return optimise_family(fslqr_family(CAR), VehicleBatch.repeat(CAR, 1))


def test_unrestricted_state_feedback_optimum_is_the_lqr_gain():
    # white road velocity into the plant (the road state decoupled): the setting in which
    # LQR minimises E[x'Qx + 2x'Nu + u'Ru] over every static state feedback
    fam = output_family(ALL_STATES)
    prob = continuous_problem(fam, VehicleBatch.repeat(CAR, 1), Q, DEFAULT_ROAD)
    F0 = prob.F0.copy()
    F0[:, :4, 4] = 0.0
    white = dataclasses.replace(prob, F0=F0)

    def fun(phi):
        if not white.stable(phi):
            return np.inf, None
        c, g = white.cost_and_gradient(phi)
        return float(c[0]), g[0]

    phi, cost, _, _, _ = _bfgs(fun, np.zeros(4), max_iter=500, tol=1e-14)
    k_lqr = lqr_design(CAR, Q).gain
    np.testing.assert_allclose(phi * fam.scale, k_lqr, rtol=1e-5)
    assert fun(k_lqr / fam.scale)[0] == pytest.approx(cost, rel=1e-9)


def test_min_damping_is_met(design):
    d = h2_design(CAR, min_damping=0.15)
    assert d.damping >= 0.15 - 1e-9
    assert design.damping < 0.15 and d.cost >= design.cost


def test_smallest_damping_counts_a_deadbeat_pole_as_fully_damped():
    s = np.array([-1.0 + 1.0j, -3.0, -np.inf + 0.0j, 0.0])
    assert smallest_damping(s) == pytest.approx(1.0 / np.sqrt(2.0), rel=1e-15)
    assert smallest_damping(np.array([0.5 + 2.0j])) < 0
    assert smallest_damping(np.array([-np.inf + 0.0j])) == 1.0


def test_errors_name_the_cause():
    with pytest.raises(SuspensionError, match="initial gains .* do not stabilise"):
        h2_design(CAR, initial=(1e6, -1e5))
    with pytest.raises(SuspensionError, match="min_damping = 0.5 is infeasible"):
        h2_design(CAR, structure="output", outputs=("suspension_travel",), min_damping=0.5)
    with pytest.raises(SuspensionError, match="min_damping must be in"):
        h2_design(CAR, min_damping=1.5)
    with pytest.raises(SuspensionError, match=r"weights\[1\] must be >= 0"):
        h2_design(CAR, weights=(1, -1, 1, 0))
    with pytest.raises(SuspensionError, match="aggregate must be one of"):
        optimise_family(output_family(), VehicleBatch.repeat(CAR, 1), aggregate="median")
