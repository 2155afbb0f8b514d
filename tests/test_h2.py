"""H2 design: the cost against the Lyapunov statistics, exact gradients, the LQR check, CLI."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from suspensim import QuarterCar, RandomRoad, VehicleBatch
from suspensim.analysis import stationary_stats
from suspensim.cli import main
from suspensim.controllers import FSLQR, FullStateLQR, Passive, lqr_design, lqr_weights
from suspensim.controllers.h2 import (
    DEFAULT_ROAD,
    H2FSLQR,
    StaticOutputFeedback,
    _bfgs,
    _continuous_problem,
    _discrete_problem,
    fslqr_family,
    h2_cost,
    h2_design,
    output_family,
)
from suspensim.sensors import DEFAULT_NOISE
from suspensim._checks import SuspensionError

CAR = QuarterCar()
Q = (2.0, 1.0, 5.0, 0.0)
ALL_STATES = ("suspension_travel", "tyre_deflection", "sprung_velocity", "unsprung_velocity")


@pytest.fixture(scope="module")
def design():
    return h2_design(CAR)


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


@pytest.mark.parametrize("ctrl", [Passive(), FullStateLQR.from_weights(CAR),
                                  FSLQR.from_weights(CAR)], ids=lambda c: c.name)
def test_h2_cost_equals_weighted_stationary_variances(ctrl):
    rms = stationary_stats(ctrl, DEFAULT_ROAD).mean_rms()
    expected = sum(q * rms[k] ** 2 for q, k in zip(Q, ("swsc", "dtlc", "acc", "force")))
    assert h2_cost(ctrl)[0] == pytest.approx(expected, rel=1e-9)


def test_h2_cost_is_infinite_for_an_unstable_law():
    bad = FSLQR(np.array([1e6, 0.0, -1e5, 1e5]), CAR)
    assert np.isinf(h2_cost(bad)[0])


@pytest.mark.parametrize("model", ["discrete", "continuous"])
def test_gradient_matches_central_differences(model):
    batch = VehicleBatch(CAR, np.array([950.0, 974.0]), np.array([118.0, 110.0]))
    if model == "discrete":
        prob = _discrete_problem(fslqr_family(CAR), batch, Q, DEFAULT_ROAD, DEFAULT_NOISE, 1e-3)
        phi = np.array([-3.0, 0.5])
    else:
        prob = _continuous_problem(output_family(ALL_STATES), batch, Q, DEFAULT_ROAD)
        phi = np.array([-0.9, 0.15, 0.1, -0.12])
    assert prob.stable(phi)
    _, grad = prob.cost_and_gradient(phi)
    h = 1e-5
    for i, e in enumerate(np.eye(phi.size)):
        up = prob.cost_and_gradient(phi + h * e, gradient=False)[0]
        dn = prob.cost_and_gradient(phi - h * e, gradient=False)[0]
        np.testing.assert_allclose(grad[:, i], (up - dn) / (2 * h), rtol=2e-4, atol=1e-9)


def test_unrestricted_state_feedback_optimum_is_the_lqr_gain():
    # white road velocity into the plant (the road state decoupled): the setting in which
    # LQR minimises E[x'Qx + 2x'Nu + u'Ru] over every static state feedback
    fam = output_family(ALL_STATES)
    prob = _continuous_problem(fam, VehicleBatch.repeat(CAR, 1), Q, DEFAULT_ROAD)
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


def test_h2_design_sits_between_the_lqr_floor_and_fslqr(design):
    assert design.converged and design.gradient_norm < 1e-5
    assert design.baselines["lqr"] < design.cost < design.baselines["fslqr"]
    ctrl = H2FSLQR(design.gain, CAR, design)
    assert h2_cost(ctrl)[0] == pytest.approx(design.cost, rel=1e-9)
    # a local minimum: every small move of the gains costs more
    for dk in ([200.0, 0.0], [-200.0, 0.0], [0.0, 20.0], [0.0, -20.0]):
        k1, k3 = design.gains + dk
        assert h2_cost(FSLQR(np.array([k1, 0.0, k3, -k3]), CAR))[0] > design.cost


def test_continuous_design_cancels_the_spring_and_is_fragile_when_sampled(design):
    # in continuous time the optimum of this structure is on the stability boundary:
    # K1 -> -ks removes the spring (the cost stays finite because the road of eq. 24
    # has no power below f0). The discrete design, with the delay of eq. 22, stays inside.
    cont = h2_design(CAR, model="continuous")
    assert cont.cost == pytest.approx(design.cost, rel=0.05)
    assert abs(cont.gains[0] + CAR.ks) < 1e-3 * CAR.ks
    assert abs(design.gains[0] + CAR.ks) > 1e-4 * CAR.ks
    assert h2_cost(FSLQR(cont.gain, CAR))[0] > 10 * design.cost


def test_output_feedback_on_travel_and_sprung_velocity():
    d = h2_design(CAR, structure="output", outputs=("suspension_travel", "sprung_velocity"))
    sof = StaticOutputFeedback(d.gains, d.gain_names, d)
    assert h2_cost(sof)[0] == pytest.approx(d.cost, rel=1e-9)
    assert d.baselines["lqr"] <= d.cost < d.baselines["passive"]


def test_min_damping_is_met(design):
    d = h2_design(CAR, min_damping=0.15)
    assert d.damping >= 0.15 - 1e-9
    assert design.damping < 0.15 and d.cost >= design.cost


def test_errors_name_the_cause():
    with pytest.raises(SuspensionError, match="initial gains .* do not stabilise"):
        h2_design(CAR, initial=(1e6, -1e5))
    with pytest.raises(SuspensionError, match="min_damping = 0.5 is infeasible"):
        h2_design(CAR, structure="output", outputs=("suspension_travel",), min_damping=0.5)
    with pytest.raises(SuspensionError, match="min_damping must be in"):
        h2_design(CAR, min_damping=1.5)
    with pytest.raises(SuspensionError, match="at least one signal"):
        output_family(())
    with pytest.raises(SuspensionError, match="output must be one of"):
        output_family(("wheel_speed",))
    with pytest.raises(SuspensionError, match="linearly dependent"):
        output_family(("travel_rate", "sprung_velocity", "unsprung_velocity"))
    with pytest.raises(SuspensionError, match=r"weights\[1\] must be >= 0"):
        h2_design(CAR, weights=(1, -1, 1, 0))
    with pytest.raises(SuspensionError, match="needs a RandomRoad"):
        h2_cost(Passive(), road="bump")
    with pytest.raises(SuspensionError, match="structure must be one of"):
        h2_design(CAR, structure="pid")


def _cli(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_cli_design_h2_prints_the_keys_of_design_lqr_plus_the_cost(capsys):
    code, out, _ = _cli(["design", "lqr", "--json"], capsys)
    lqr_keys = set(json.loads(out))
    code, out, _ = _cli(["design", "h2", "--json"], capsys)
    assert code == 0
    payload = json.loads(out)
    assert lqr_keys | {"cost", "baselines"} <= set(payload)
    assert payload["controller"] == "h2"
    assert payload["cost"] < payload["baselines"]["fslqr"]


def test_cli_infeasible_damping_is_one_line_exit_2(capsys):
    code, out, err = _cli(["design", "h2", "--structure", "output", "--outputs",
                           "suspension_travel", "--min-damping", "0.5"], capsys)
    assert code == 2 and err.startswith("suspensim: error: min_damping = 0.5 is infeasible")
    assert err.count("\n") == 1
