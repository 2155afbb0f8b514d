"""FSLQR: the weight optimisation of eq. 15-18 and the sensor-only law of eq. 19-22."""

import math

import numpy as np
import pytest
import scipy.optimize

from suspensim import FSLQR, QuarterCar, SuspensionError, fslqr_design, fslqr_objective, lqr_design
from suspensim.analysis import closed_loop_poles
from suspensim.controllers import PAPER_FSLQR_WEIGHTS
from suspensim._checks import SuspensimDeprecationWarning

from conftest import eq1_model

LOWER = (1.0, 1.0, 1.0, 0.0)
UPPER = (1e4, 1e4, 1e4, 1e4)
#: A box around the optimum with q1 and q4 fixed: two free axes, a fast design.
NARROW = dict(lower=(1.0, 1.0, 1.0, 0.0), upper=(1.0, 1e4, 1e4, 0.0))


@pytest.fixture(scope="module")
def optimised(car):
    return fslqr_design(car, lower=LOWER, upper=UPPER, seed=0)


def test_optimum_is_no_worse_than_table2(car, optimised):
    paper = lqr_design(car, PAPER_FSLQR_WEIGHTS).gain
    assert optimised.objective <= fslqr_objective(paper)
    k = optimised.gain
    assert abs(k[2] + k[3]) <= 1e-6 * abs(k[2])  # eq. 17
    assert optimised.constraint_residual == pytest.approx(k[2] + k[3], abs=1e-12)
    assert optimised.objective == pytest.approx(abs(k[1]) / min(abs(k[0]), abs(k[2]),
                                                                abs(k[3])), rel=1e-12)
    assert all(lo <= q <= hi for lo, q, hi in zip(LOWER, optimised.weights, UPPER))
    # the final gain is the SciPy design of the reported weights
    np.testing.assert_allclose(k, lqr_design(car, optimised.weights).gain, rtol=1e-12)
    assert optimised.feasible_starts >= 1


def test_optimum_beats_an_independent_scan_of_the_constraint(car, optimised):
    """Points of K3 + K4 = 0 found by bisection on q3 for a grid of q2, none better."""

    def g(q2, log_q3):
        k = lqr_design(car, (1.0, q2, 10**log_q3, 0.0)).gain
        return (k[2] + k[3]) / abs(k[2])

    found = []
    for q2 in np.geomspace(100.0, 1e4, 5):
        grid = np.linspace(0.0, 4.0, 9)
        vals = [g(q2, t) for t in grid]
        for a, b, va, vb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
            if np.sign(va) != np.sign(vb):
                t = scipy.optimize.brentq(lambda s: g(q2, s), a, b, xtol=1e-14)
                found.append(fslqr_objective(lqr_design(car, (1.0, q2, 10**t, 0.0)).gain))
    assert found
    assert optimised.objective <= min(found) * (1 + 1e-9)


def test_design_is_deterministic_for_a_seed(car):
    a = fslqr_design(car, seed=3, starts=4, **NARROW)
    b = fslqr_design(car, seed=3, starts=4, **NARROW)
    assert a.weights == b.weights
    np.testing.assert_array_equal(a.gain, b.gain)
    assert (a.seed, a.starts) == (3, 4)


@pytest.mark.parametrize("kwargs, message", [
    (dict(lower=(10.0, 1.0, 1.0, 0.0), upper=(1.0, 1e4, 1e4, 1e4)),
     r"lower <= upper; got lower\[0\] = 10 > upper\[0\] = 1"),
    (dict(lower=(1.0, 1.0, 1.0, 5.0), upper=(1e4, 1e4, 1e4, 1.0)),
     r"lower\[3\] = 5 > upper\[3\] = 1"),
    (dict(lower=(0.0, 1.0, 1.0, 0.0)), r"lower\[0\] must be > 0"),
    (dict(lower=(1.0, -1.0, 1.0, 0.0)), r"lower\[1\] must be >= 0; got -1"),
    (dict(lower=(1.0, math.nan, 1.0, 0.0)), r"lower\[1\] must be finite"),
    (dict(upper=(1e4, 1e4, math.inf, 1e4)), r"upper\[2\] must be finite"),
    (dict(upper=(1e4, 1e4)), r"upper must be 4 numbers; got 2"),
    (dict(seed=-1), "seed must be an integer >= 0; got -1"),
    (dict(starts=0), "starts must be an integer >= 1; got 0"),
    # Table 2's LQR weights, fixed: K3 + K4 != 0 there
    (dict(lower=(2.0, 1.0, 5.0, 0.0), upper=(2.0, 1.0, 5.0, 0.0)),
     "give K3 \\+ K4 = 0 .*widen the bounds"),
])
def test_bad_bounds(car, kwargs, message):
    with pytest.raises(SuspensionError, match=message):
        fslqr_design(car, **kwargs)


def test_coefficients_are_the_expansion_of_eq21(car):
    ctrl = FSLQR.designed(car)
    k1, _, k3, _ = ctrl.gain
    a_travel, a_acc, a_u = ctrl.coefficients
    # eq. 21: -(K1 x1 + K3 (u - ms x3' - ks x1) / cs), collected by x1, x3' and u
    assert a_travel == pytest.approx(-(k1 - k3 * car.ks / car.cs), rel=1e-14)
    assert a_acc == pytest.approx(k3 * car.ms / car.cs, rel=1e-14)
    assert a_u == pytest.approx(-k3 / car.cs, rel=1e-14)
    law = ctrl.law(1e-3)
    assert law.measures == "sensors" and law.n_states == 1
    np.testing.assert_array_equal(law.Dc, np.zeros((1, 2)))


@pytest.mark.parametrize("source", ["paper", "optimised"])
def test_law_reproduces_the_relative_velocity_feedback_one_step_late(car, optimised, source):
    """With the nominal car and ideal sensors, eq. 22 is u[k+1] = -(K1 x1 + K3 (x3 - x4)).

    The DiscreteLaw is stepped by hand on arbitrary states; the acceleration it reads is
    eq. 7 of the nominal car, which depends on the law's own output u[k].
    """
    ctrl = (FSLQR(optimised.gain, car) if source == "optimised"
            else FSLQR.designed(car, weights=PAPER_FSLQR_WEIGHTS))
    law = ctrl.law(1e-3)
    _, _, _, _, _, Cs, Ds = eq1_model(car)
    k1, _, k3, _ = ctrl.gain
    rng = np.random.default_rng(11)
    c = np.zeros(law.n_states)
    for k in range(50):
        x = rng.standard_normal(4) * [0.02, 0.005, 0.3, 0.5]
        u = (law.Cc @ c + law.Dc @ np.zeros(2)).item()  # u[k] = c[k]: Dc is zero
        m = Cs @ x + Ds[:, 0] * u  # ideal sensors of eq. 6-7
        c = law.Ac @ c + law.Bc @ m
        expected = -(k1 * x[0] + k3 * (x[2] - x[3]))
        assert c[0] == pytest.approx(expected, rel=1e-9, abs=1e-9 * abs(k1) * 0.02)
    if source == "optimised":
        # and with K4 = -K3 to 1e-6, that is the full-state law minus its K2 term
        x = np.array([0.01, 0.002, 0.1, -0.2])
        u_full = -(ctrl.gain @ x) + ctrl.gain[1] * x[1]
        assert expected != u_full
        assert abs(-(k1 * x[0] + k3 * (x[2] - x[3])) - u_full) < 1e-6 * abs(k3) * 0.3


def test_law_on_a_different_car_keeps_the_nominal_model(car):
    """The law uses the nominal ms: on a heavier car eq. 22 no longer cancels u exactly."""
    ctrl = FSLQR.designed(car)
    law = ctrl.law(1e-3)
    _, _, _, _, _, Cs, Ds = eq1_model(car.replace(ms=974.0))
    x = np.array([0.01, 0.0, 0.1, -0.1])
    u = 500.0
    c_next = (law.Ac[0, 0] * u + law.Bc @ (Cs @ x + Ds[:, 0] * u)).item()
    k1, _, k3, _ = ctrl.gain
    exact = -(k1 * x[0] + k3 * (x[2] - x[3]))
    # the mismatch is K3 u (ms_nominal / ms_true - 1) / cs ... plus the ks, cs terms
    assert abs(c_next - exact) > 1e-3


def test_optimised_law_stabilises_the_car(car, optimised):
    poles = closed_loop_poles(FSLQR(optimised.gain, car), car=car)
    assert np.all(poles.real < 0)
    assert optimised.poles.real.max() < 0


def test_describe(car):
    out = FSLQR.designed(car).describe()
    assert out["controller"] == "fslqr"
    assert out["weights"] == list(PAPER_FSLQR_WEIGHTS)
    assert len(out["gain"]) == 4
    with pytest.raises(SuspensionError, match=r"gain\[0\] must be finite"):
        FSLQR([math.nan, 0, 0, 0], car)


def test_default_car_design_has_the_objective_in_the_doc():
    """The Examples section's claim, on a car other than the nominal one."""
    other = QuarterCar(ms=974.0, mu=118.0)
    d = fslqr_design(other, seed=1, **NARROW)
    assert d.objective <= fslqr_objective(lqr_design(other, PAPER_FSLQR_WEIGHTS).gain)


def test_from_weights_is_a_deprecated_spelling_of_designed():
    car = QuarterCar(ms=300.0, mu=40.0)
    with pytest.warns(SuspensimDeprecationWarning, match="FSLQR: 'from_weights"):
        old = FSLQR.from_weights(car)
    new = FSLQR.designed(car)
    assert old.gain.tobytes() == new.gain.tobytes()
    assert new.design.weights == PAPER_FSLQR_WEIGHTS and new.car == car
