"""Full-state LQR (eq. 10-14) against python-control, the Riccati residual and bad weights."""

import math

import control
import numpy as np
import pytest
import scipy.linalg

from suspensim import FullStateLQR, QuarterCar, SuspensionError, lqr_design
from suspensim.controllers import PAPER_FSLQR_WEIGHTS, PAPER_LQR_WEIGHTS, lqr_weights
from suspensim._checks import SuspensimDeprecationWarning

from conftest import eq1_model

WEIGHTS = [PAPER_LQR_WEIGHTS, PAPER_FSLQR_WEIGHTS, (10.0, 100.0, 1.0, 1e-6),
           (1.0, 1.0, 0.0, 1e-4), (1e3, 1e-2, 50.0, 1e-5)]


@pytest.mark.parametrize("weights", WEIGHTS)
def test_gain_and_riccati_match_python_control(car, weights):
    d = lqr_design(car, weights)
    m = car.matrices()
    # Cr' Qr Cr is symmetric only up to rounding; python-control demands exact symmetry
    K, S, E = control.lqr(m.A, m.B, 0.5 * (d.Q + d.Q.T), d.R, d.N)
    np.testing.assert_allclose(d.gain, np.ravel(K), rtol=1e-7)
    np.testing.assert_allclose(d.P, S, rtol=1e-6, atol=1e-9 * np.max(np.abs(S)))
    distance = np.abs(d.poles[:, None] - np.asarray(E)[None, :]).min(axis=1)
    assert np.all(distance < 1e-6 * np.abs(d.poles))


@pytest.mark.parametrize("weights", WEIGHTS)
def test_riccati_residual_of_eq13_vanishes(car, weights):
    d = lqr_design(car, weights)
    m = car.matrices()
    P, N, R, Q = d.P, d.N, d.R, d.Q
    PBN = P @ m.B + N
    residual = m.A.T @ P + P @ m.A - PBN @ np.linalg.solve(R, PBN.T) + Q  # eq. 13
    scale = np.max(np.abs(m.A.T @ P)) + np.max(np.abs(Q))
    assert np.max(np.abs(residual)) < 1e-9 * scale
    np.testing.assert_allclose(d.gain, np.linalg.solve(R, PBN.T).ravel(), rtol=1e-12)  # eq. 12
    assert np.all(np.linalg.eigvalsh(0.5 * (P + P.T)) > -1e-9 * np.max(np.abs(P)))


@pytest.mark.parametrize("weights", WEIGHTS[:3])
def test_riccati_solution_is_the_cost_of_the_closed_loop(car, weights):
    """x0' P x0 equals the integral of eq. 10 along u = -K x (a Lyapunov equation)."""
    d = lqr_design(car, weights)
    A, B, E, Cr, Dr, Cs, Ds = eq1_model(car)
    K = d.gain[None, :]
    Acl = A - B @ K
    Ccl = Cr - Dr @ K  # yr along the closed loop
    Qr = np.diag(weights[:3])
    W = Ccl.T @ Qr @ Ccl + weights[3] * K.T @ K  # integrand of eq. 10
    X = scipy.linalg.solve_continuous_lyapunov(Acl.T, -W)
    np.testing.assert_allclose(X, d.P, rtol=1e-6, atol=1e-8 * np.max(np.abs(d.P)))


def test_cost_matrices_of_eq11_expand_eq10(car):
    """x'Qx + 2x'Nu + u'Ru = yr' Qr yr + q4 u^2 for random x, u."""
    weights = (3.0, 7.0, 11.0, 0.5)
    Q, N, R = lqr_weights(car, weights)
    A, B, E, Cr, Dr, Cs, Ds = eq1_model(car)
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = rng.standard_normal(4) * [0.01, 0.01, 0.1, 0.1]
        u = rng.standard_normal() * 100
        yr = Cr @ x + Dr[:, 0] * u
        lhs = x @ Q @ x + 2 * x @ N[:, 0] * u + R[0, 0] * u * u
        rhs = yr @ np.diag(weights[:3]) @ yr + weights[3] * u * u
        assert lhs == pytest.approx(rhs, rel=1e-12)


def test_full_state_law_is_minus_k_x(car):
    ctrl = FullStateLQR.designed(car)
    law = ctrl.law(1e-3)
    assert law.measures == "state" and law.n_states == 0
    np.testing.assert_array_equal(law.Dc, -ctrl.gain[None, :])
    assert ctrl.describe()["weights"] == list(PAPER_LQR_WEIGHTS)
    assert len(ctrl.describe()["gain"]) == 4


def test_design_depends_on_the_car():
    a = lqr_design(QuarterCar(ms=950.0), PAPER_LQR_WEIGHTS).gain
    b = lqr_design(QuarterCar(ms=974.0), PAPER_LQR_WEIGHTS).gain
    assert not np.allclose(a, b)


@pytest.mark.parametrize("weights, message", [
    ((1.0, 1.0, 0.0, 0.0), r"unsolvable: R = q3/ms\^2 \+ q4 must be > 0"),
    ((0.0, 0.0, 0.0, 0.0), r"unsolvable: R = q3/ms\^2 \+ q4 must be > 0"),
    ((2.0, -1.0, 5.0, 0.0), r"weights\[1\] must be >= 0; got -1"),
    ((2.0, 1.0, 5.0, -1e-3), r"weights\[3\] must be >= 0"),
    ((math.nan, 1.0, 1.0, 1.0), r"weights\[0\] must be finite; got nan"),
    ((1.0, math.inf, 1.0, 1.0), r"weights\[1\] must be finite; got inf"),
    ((1.0, 1.0, 1.0), r"weights must be 4 numbers; got 3"),
    (("a", 1.0, 1.0, 1.0), r"weights\[0\] must be a number; got 'a'"),
])
def test_bad_weights(car, weights, message):
    with pytest.raises(SuspensionError, match=message):
        lqr_design(car, weights)


def test_bad_gain(car):
    with pytest.raises(SuspensionError, match=r"gain\[2\] must be finite"):
        FullStateLQR([1.0, 2.0, math.nan, 3.0])
    with pytest.raises(SuspensionError, match="gain must be 4 numbers; got 2"):
        FullStateLQR([1.0, 2.0])


def test_from_weights_is_a_deprecated_spelling_of_designed():
    car = QuarterCar(ms=300.0, mu=40.0)
    with pytest.warns(SuspensimDeprecationWarning, match="'from_weights.*use 'designed"):
        old = FullStateLQR.from_weights(car, (3.0, 1.0, 2.0, 0.0))
    new = FullStateLQR.designed(car, weights=(3.0, 1.0, 2.0, 0.0))
    assert old.gain.tobytes() == new.gain.tobytes()
    assert old.design.weights == new.design.weights
