"""Per-car streams and the stationary start: its covariance, its road, its reproducibility."""

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from suspensim import DEFAULT_NOISE, NO_NOISE, QuarterCar, RandomRoad, simulate
from suspensim.closedloop import closed_loop
from suspensim.controllers import CONTROLLER_NAMES, make_controller
from suspensim.sampling import (
    START_STREAM,
    sample_batch,
    stationary_states,
    vehicle_streams,
)
from suspensim.vehicle import PAPER_RANGES, PAPER_VEHICLE, VehicleBatch

ROAD = RandomRoad("C", 35.0)
OTHER_CAR = QuarterCar(ms=300.0, mu=60.0, cs=1000.0, ks=16000.0, kt=190000.0, ct=0.0)


def _loop(name, car, n, *, comfort=False, seed=2):
    batch = sample_batch(car, None, seed, range(n)) if car is OTHER_CAR else \
        sample_batch(car, PAPER_RANGES, seed, range(n))
    return closed_loop(batch, make_controller(name, car).law(1e-3), ROAD, DEFAULT_NOISE, 1e-3,
                       comfort=comfort)


def _scipy_lyapunov(F, G):
    """SciPy's solution of ``S = F S F' + G G'``: the better (smaller residual) of its
    bilinear solve and its Kronecker solve of the balanced loop.

    Newtons beside metres, and for FSLQR the held force beside the law's last one (two
    nearly equal states), leave each of them 1e-7 to 1e-4 off in some cases (measured);
    their residuals say which one to believe.
    """
    Q = G @ G.T
    _, (scale, _) = scipy.linalg.matrix_balance(F, permute=False, separate=True)
    Fb, Gb = F * scale[None, :] / scale[:, None], G / scale[:, None]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
        tries = [scipy.linalg.solve_discrete_lyapunov(F, Q, method="bilinear"),
                 scipy.linalg.solve_discrete_lyapunov(Fb, Gb @ Gb.T, method="direct")
                 * np.outer(scale, scale)]

    def residual(S):
        d = np.sqrt(np.abs(np.diag(S)))
        return np.max(np.abs(S - F @ S @ F.T - Q) / (np.outer(d, d) + 1e-300))

    return min(tries, key=residual)


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_stationary_covariance_is_scipys_lyapunov_solution(name):
    """The batched doubling against SciPy's Bartels-Stewart solve, car by car."""
    for car in (PAPER_VEHICLE, OTHER_CAR):
        for comfort in (False, True):
            loop = _loop(name, car, 3, comfort=comfort)
            S = loop.stationary_covariance()
            for b in range(3):
                want = _scipy_lyapunov(loop.F[b], loop.G[b])
                scale = np.sqrt(np.outer(np.diag(want), np.diag(want))) + 1e-300
                assert np.max(np.abs(S[b] - want) / scale) < 1e-7, (name, comfort, b)
            # the road and the sensors' noise are stationary at their own variances
            assert S[0, 4, 4] == pytest.approx(ROAD.height_std**2, rel=1e-12)
            sn = loop.states["noise"]
            np.testing.assert_allclose(np.diag(S[0])[sn], np.square(DEFAULT_NOISE.std),
                                       rtol=1e-12)


def test_a_loop_without_a_stationary_state_gets_nan_and_starts_at_rest():
    from suspensim import FullStateLQR

    batch = VehicleBatch.repeat(PAPER_VEHICLE, 2)
    bad = closed_loop(batch, FullStateLQR([-1e6, 0.0, 0.0, 0.0]).law(1e-3), ROAD, NO_NOISE,
                      1e-3)
    S = bad.stationary_covariance()
    assert np.all(np.isnan(S))
    x0 = stationary_states(S, 0, range(2), 4, ROAD.height_std)
    assert np.all(x0[:, :4] == 0) and np.all(x0[:, 4] != 0)


def test_stationary_draws_have_the_stationary_covariance():
    """Sample covariance of 20,000 cars' starts vs SciPy's solution, within its error."""
    n = 20_000
    loop = closed_loop(VehicleBatch.repeat(PAPER_VEHICLE, n), make_controller(
        "fslqr", PAPER_VEHICLE).law(1e-3), ROAD, DEFAULT_NOISE, 1e-3)
    want = scipy.linalg.solve_discrete_lyapunov(loop.F[0], loop.G[0] @ loop.G[0].T,
                                                method="bilinear")
    x0 = stationary_states(np.broadcast_to(want, (n,) + want.shape), 9, range(n), 4,
                           ROAD.height_std)
    got = x0.T @ x0 / n
    sd = np.sqrt(np.diag(want))
    corr_err = (got - want) / np.outer(sd, sd)
    # each entry of a sample covariance of n Gaussian draws has relative error <= sqrt(2/n)
    assert np.max(np.abs(corr_err)) < 5 * math.sqrt(2 / n)
    assert np.max(np.abs(x0.mean(axis=0) / sd)) < 5 / math.sqrt(n)


def test_the_start_is_the_cars_own_whatever_the_batch():
    """Car i's start depends on (seed, i) only; the road's height is that of its road
    stream, so the road is the same whatever the start; the rest comes from stream 3."""
    loop = _loop("fslqr", PAPER_VEHICLE, 6)
    S = loop.stationary_covariance()
    whole = stationary_states(S, 5, range(10, 16), 4, ROAD.height_std)
    part = stationary_states(S[3:], 5, range(13, 16), 4, ROAD.height_std)
    np.testing.assert_array_equal(whole[3:], part)
    for i in range(6):
        _, road_rng, _ = vehicle_streams(5, 10 + i)
        assert whole[i, 4] == ROAD.height_std * road_rng.standard_normal()
    # the other states come from the start stream: another seed, another start
    other = stationary_states(S[:1], 6, [10], 4, ROAD.height_std)
    assert np.all(other[0, :4] != whole[0, :4])
    assert START_STREAM not in (0, 1, 2)  # not the masses', the road's or the noise's


def test_simulated_start_is_drawn_from_the_stationary_state():
    """Across 3,000 cars, the first samples' variance is the stationary one (a car at
    rest would start with zero travel); the same seed gives the same numbers."""
    ctrl = make_controller("passive", PAPER_VEHICLE)
    res = simulate(ctrl, ROAD, duration=0.002, samples=3000, seed=4, ranges=None)
    from suspensim import stationary_stats

    exact = stationary_stats(ctrl, ROAD)
    for key in ("swsc", "dtlc", "acc"):
        v = np.mean(res.signals[key][:, 0] ** 2)
        assert abs(v / exact.rms[key][0] ** 2 - 1) < 5 * math.sqrt(2 / 3000), key
    rest = simulate(ctrl, ROAD, duration=0.002, samples=3, seed=4, ranges=None, start="rest")
    assert np.all(rest.signals["swsc"][:, 0] == 0)
    np.testing.assert_array_equal(rest.signals["road_height"], res.signals["road_height"][:3])


def test_rest_start_reproduces_the_numbers_before_the_stationary_start():
    """``start="rest"`` gives the signals of the release before it (bit for bit then, to
    1e-9 since NumPy/SciPy releases moved their last bits): the
    passive car with sensor noise (no law reads it), recorded by that release (commit
    5a0d47e), and FSLQR with ideal sensors and the Wk filter, recorded again when the
    sensors came to be read just before the force steps (issue 11), which moves it."""
    want = json.loads((Path(__file__).parent / "data" / "rest_start_signals.json").read_text())
    runs = {
        "passive_default_noise": simulate(make_controller("passive", PAPER_VEHICLE), ROAD,
                                          duration=2.0, samples=3, seed=3, start="rest"),
        "fslqr_no_noise_comfort": simulate(make_controller("fslqr", PAPER_VEHICLE), ROAD,
                                           duration=2.0, samples=3, seed=3, noise=NO_NOISE,
                                           comfort=True, start="rest"),
    }
    for run, signals in want.items():
        for key, cars in signals.items():
            got = runs[run].signals[key]
            for i, values in enumerate(cars):
                # to 1e-9, not bit for bit: a NumPy/SciPy release moves the last bits
                # (numpy 2.4.6 / scipy 1.17.1: 2e-12 after FSLQR's design)
                np.testing.assert_allclose([got[i, j] for j in (1, 999, 1999)],
                                           [float.fromhex(v) for v in values], rtol=1e-9,
                                           atol=0, err_msg=str((run, key, i)))


def test_stationary_draws_have_the_covariance_and_depend_on_the_car_only():
    from suspensim.sampling import stationary_draws

    rng = np.random.default_rng(0)
    A = rng.standard_normal((3, 3))
    S = A @ A.T
    S[2, :] = S[:, 2] = 0.0  # a state that never moves stays at zero
    S = np.vstack([S[None]] * 20000)
    x = stationary_draws(S, 5, range(20000))
    np.testing.assert_allclose(np.cov(x.T), S[0], atol=0.05 * np.abs(S[0]).max())
    assert np.all(x[:, 2] == 0.0)
    np.testing.assert_array_equal(stationary_draws(S[:7], 5, range(13, 20)), x[13:20])
    bad = S[:2].copy()
    bad[1] = np.nan
    assert np.all(stationary_draws(bad, 5, range(2))[1] == 0.0)


def test_road_first_stationary_draws_have_the_covariance_even_with_a_singular_road():
    from suspensim.sampling import stationary_draws

    rng = np.random.default_rng(3)
    A = rng.standard_normal((7, 7))
    A[5] = A[4]  # two road states always equal (identical tracks): Srr is singular
    other = A.copy()
    other[:3] = rng.standard_normal((3, 7))  # the same road for both cars, another car
    S = np.stack([A @ A.T, other @ other.T])
    n = 40000
    x = np.stack([stationary_draws(S[b:b + 1].repeat(n, 0), 5, range(n), road=slice(3, 7))
                  for b in range(2)])
    for b in range(2):
        np.testing.assert_allclose(x[b, :, 4], x[b, :, 5], rtol=0, atol=1e-12)
        cov = x[b].T @ x[b] / n
        # the sample covariance's standard error, sqrt((S_ii S_jj + S_ij^2) / n)
        d = np.sqrt(np.diag(S[b]))
        err = np.sqrt((np.outer(d, d) ** 2 + S[b] ** 2) / n)
        assert np.all(np.abs(cov - S[b]) < 5 * err)
    # a car's draws depend on the car only
    np.testing.assert_array_equal(
        stationary_draws(S[:1].repeat(5, 0), 5, range(20, 25), road=slice(3, 7)),
        stationary_draws(S[:1].repeat(30, 0), 5, range(30), road=slice(3, 7))[20:25])


def test_road_first_stationary_draws_are_continuous_in_the_covariance():
    """A covariance with repeated eigenvalues (four sensors' noise of one variance, two
    tracks alike), changed by rounding alone, gives the same draws to about the square
    root of the change: the roots are the symmetric ones (an eigenvector basis turns
    freely within a repeated eigenvalue's space, and drew another sample)."""
    from suspensim.sampling import stationary_draws

    rng = np.random.default_rng(6)
    A = np.zeros((11, 17))
    A[:3, :9] = rng.standard_normal((3, 9))  # the car's motion
    # four sensors' noise, one variance, independent of each other and of the road
    A[3:7, 13:17] = 0.3 * np.eye(4)
    A[7:, 9:13] = np.kron(np.eye(2), rng.standard_normal((2, 2)))  # two tracks alike
    A[:3, 9:13] = 0.2 * rng.standard_normal((3, 4))
    S = A @ A.T
    # the repeated eigenvalues are in the road's block and in the car's given the road
    lam_road = np.linalg.eigvalsh(S[7:, 7:])
    assert np.isclose(lam_road[0], lam_road[1]) and np.isclose(lam_road[2], lam_road[3])
    E = rng.standard_normal(S.shape)
    T = S + 1e-15 * np.abs(S).max() * (E + E.T)
    x, y = (stationary_draws(C[None].repeat(50, 0), 8, range(50), road=slice(7, 11))
            for C in (S, T))
    assert np.abs(x - y).max() < 1e-6 * np.sqrt(np.abs(S).max())
