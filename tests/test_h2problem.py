"""The H2 problem: the cost against the Lyapunov statistics and its exact gradient."""

from __future__ import annotations

import numpy as np
import pytest

from suspensim import QuarterCar, VehicleBatch
from suspensim.analysis import stationary_stats
from suspensim.controllers import FSLQR, FullStateLQR, Passive, lqr_weights
from suspensim.controllers._h2problem import (
    DEFAULT_ROAD,
    continuous_problem,
    discrete_problem,
    h2_cost,
)
from suspensim.controllers.h2 import fslqr_family, output_family
from suspensim.sensors import DEFAULT_NOISE
from suspensim._checks import SuspensionError

CAR = QuarterCar()
Q = (2.0, 1.0, 5.0, 0.0)
ALL_STATES = ("suspension_travel", "tyre_deflection", "sprung_velocity", "unsprung_velocity")


def test_cost_weights_are_the_q_n_r_of_eq_11():
    Qm, N, R = lqr_weights(CAR, Q)
    m = CAR.matrices()
    rng = np.random.default_rng(0)
    for _ in range(5):
        x, u = rng.normal(size=(4, 1)), rng.normal(size=(1, 1)) * 1e3
        yr = m.Cr @ x + m.Dr @ u
        direct = float(sum(q * y**2 for q, y in zip(Q[:3], yr.ravel())) + Q[3] * u[0, 0] ** 2)
        quad = (x.T @ Qm @ x + 2 * x.T @ N @ u + u.T @ R @ u).item()
        assert quad == pytest.approx(direct, rel=1e-10)


@pytest.mark.parametrize("ctrl", [Passive(), FullStateLQR.designed(CAR),
                                  FSLQR.designed(CAR)], ids=lambda c: c.name)
def test_h2_cost_equals_weighted_stationary_variances(ctrl):
    # the H2 cost is the discrete loop's, at the samples
    rms = stationary_stats(ctrl, DEFAULT_ROAD, instant="samples").mean_rms()
    expected = sum(q * rms[k] ** 2 for q, k in zip(Q, ("swsc", "dtlc", "acc", "force")))
    assert h2_cost(ctrl)[0] == pytest.approx(expected, rel=1e-9)


def test_h2_cost_is_infinite_for_an_unstable_law():
    bad = FSLQR(np.array([1e6, 0.0, -1e5, 1e5]), CAR)
    assert np.isinf(h2_cost(bad)[0])


@pytest.mark.parametrize("model", ["discrete", "continuous"])
def test_gradient_matches_central_differences(model):
    batch = VehicleBatch(CAR, np.array([950.0, 974.0]), np.array([118.0, 110.0]))
    if model == "discrete":
        prob = discrete_problem(fslqr_family(CAR), batch, Q, DEFAULT_ROAD, DEFAULT_NOISE, 1e-3)
        phi = np.array([-3.0, 0.5])
    else:
        prob = continuous_problem(output_family(ALL_STATES), batch, Q, DEFAULT_ROAD)
        phi = np.array([-0.9, 0.15, 0.1, -0.12])
    assert prob.stable(phi)
    _, grad = prob.cost_and_gradient(phi)
    h = 1e-5
    for i, e in enumerate(np.eye(phi.size)):
        up = prob.cost_and_gradient(phi + h * e, gradient=False)[0]
        dn = prob.cost_and_gradient(phi - h * e, gradient=False)[0]
        np.testing.assert_allclose(grad[:, i], (up - dn) / (2 * h), rtol=2e-4, atol=1e-9)


def test_errors_name_the_cause():
    with pytest.raises(SuspensionError, match=r"weights\[1\] must be >= 0"):
        h2_cost(Passive(), weights=(1, -1, 1, 0))
    with pytest.raises(SuspensionError, match="needs a RandomRoad"):
        h2_cost(Passive(), road="bump")
