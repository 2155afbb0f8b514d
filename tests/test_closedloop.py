"""The assembled discrete closed loop against a hand-stepped simulation and continuous theory."""

import math

import numpy as np
import pytest
import scipy.linalg

from suspensim import (
    NO_NOISE,
    Bump,
    FullStateLQR,
    MeasuredProfile,
    Passive,
    RandomRoad,
    SensorNoise,
    SuspensionError,
    UnstableDesignError,
    VehicleBatch,
    simulate,
    stationary_stats,
)
from suspensim.closedloop import (
    OUTPUTS,
    closed_loop,
    continuous_poles,
    discretise_plant,
    require_stable,
    vehicle_spectral_radius,
)

from conftest import CONTROLLERS, eq1_model, reference_simulation

ROADS = {
    "bump": Bump(start=0.1),
    "random": RandomRoad("C", 35.0),
    "profile": MeasuredProfile((0.0, 2.0, 2.5, 6.0), (0.0, 0.0, 0.03, -0.01), speed_kmh=50.0),
}


@pytest.mark.parametrize("road_name", ["bump", "random", "profile"])
@pytest.mark.parametrize("name", CONTROLLERS)
def test_closed_loop_matches_hand_stepped_simulation(car, controllers, name, road_name):
    """simulate() vs a plain loop (cont2discrete ZOH, AR(1) road, the law's equations,
    noisy sensors) on two sampled cars, same random numbers: equal to 1e-9 relative."""
    ctrl, road = controllers[name], ROADS[road_name]
    noise = SensorNoise.from_std(2e-4, 0.05, bandwidth_hz=200.0)
    dt, steps, seed = 1e-3, 1200, 21
    res = simulate(ctrl, road, car=car, duration=steps * dt, dt=dt, samples=2, seed=seed,
                   noise=noise, start="rest")
    assert not np.allclose(res.ms, car.ms)  # the cars differ from the design car
    for i in range(2):
        ref = reference_simulation(ctrl, road, nominal=car, ms=res.ms[i], mu=res.mu[i],
                                   noise=noise, dt=dt, steps=steps, seed=seed, index=i)
        assert set(ref) == set(OUTPUTS)
        for key, want in ref.items():
            scale = np.max(np.abs(want))
            if key == "force" and name == "passive":
                assert np.all(res.signals[key][i] == 0.0)
                continue
            assert scale > 0, key
            np.testing.assert_allclose(res.signals[key][i], want, rtol=0, atol=1e-9 * scale,
                                       err_msg=f"{name} {road_name} car {i} {key}")


def _continuous_passive_covariance(car, road):
    """Covariance of [SWSc, DTLc, acc, zr] of the continuous plant + road filter (eq. 24)."""
    A, B, E, Cr, Dr, Cs, Ds = eq1_model(car)
    a, b = road.pole, road.gain
    # state [x, zr]: x' = A x + E zr', zr' = -a zr + b w, E[w(t) w(s)] = 0.5 delta(t - s)
    Aa = np.zeros((5, 5))
    Aa[:4, :4] = A
    Aa[:4, 4] = -a * E[:, 0]
    Aa[4, 4] = -a
    Ba = np.concatenate([b * E[:, 0], [b]])[:, None]
    S = scipy.linalg.solve_continuous_lyapunov(Aa, -0.5 * Ba @ Ba.T)
    H = np.zeros((4, 5))
    H[0, :4], H[1, :4], H[2, :4] = Cr[0], Cr[1], Cr[2]
    H[3, 4] = 1.0
    return H @ S @ H.T


@pytest.mark.parametrize("road", [RandomRoad("C", 35.0), RandomRoad("B", 90.0)],
                         ids=["C35", "B90"])
def test_passive_stationary_covariance_is_the_continuous_lyapunov_solution(car, road):
    """The discrete loop reads the road as linear between samples; that is the only
    difference from the continuous system, and it shrinks as dt^2."""
    want = _continuous_passive_covariance(car, road)
    scale = np.sqrt(np.outer(np.diag(want), np.diag(want)))
    pick = [OUTPUTS.index(k) for k in ("swsc", "dtlc", "acc", "road_height")]
    errors = {}
    for dt in (1e-3, 1e-4):
        got = stationary_stats(Passive(), road, car=car, noise=NO_NOISE, dt=dt,
                               instant="samples").covariance[0]
        errors[dt] = np.max(np.abs(got[np.ix_(pick, pick)] - want) / scale)
    assert errors[1e-4] < 1e-6
    assert errors[1e-3] < 1e-4
    assert 50 < errors[1e-3] / errors[1e-4] < 200  # second order in dt


def test_plant_discretisation_is_the_matrix_exponential(car):
    batch = VehicleBatch(car, np.array([950.0, 974.0]), np.array([118.0, 110.0]))
    dt = 2e-3
    Phi, Gu, Gw = discretise_plant(batch, dt)
    for i in range(2):
        A, B, E, *_ = eq1_model(batch.car(i))
        np.testing.assert_allclose(Phi[i], scipy.linalg.expm(A * dt), rtol=1e-12, atol=1e-14)
        # Gamma = int_0^dt e^{A s} ds B, by the series A^-1 (e^{A dt} - I) B
        integral = np.linalg.solve(A, scipy.linalg.expm(A * dt) - np.eye(4))
        np.testing.assert_allclose(Gu[i], integral @ B, rtol=1e-8, atol=1e-14)
        np.testing.assert_allclose(Gw[i], integral @ E, rtol=1e-8, atol=1e-14)


def test_structure_of_the_loop(car, controllers):
    batch = VehicleBatch.repeat(car, 3)
    dt = 1e-3
    for name, ctrl in controllers.items():
        law = ctrl.law(dt)
        loop = closed_loop(batch, law, RandomRoad(), SensorNoise(), dt)
        # one held force (what acts when the sensors are read), two noise low-passes
        ns = 5 + law.n_states + 1 + 2
        assert loop.F.shape == (3, ns, ns) and loop.G.shape == (3, ns, 3)
        # the ideal actuator's state is the force of the step before: the next one is the
        # command, and a clipped command is what it holds
        sa = loop.states["actuator"]
        assert sa == slice(5 + law.n_states, 6 + law.n_states)
        np.testing.assert_array_equal(loop.F[:, sa, :], loop.command[:, :, :ns])
        np.testing.assert_array_equal(loop.command_input[:, sa, 0], 1.0)
        # each sensor's noise: an AR(1) sampling of its first-order low-pass at 500 Hz,
        # driven by its own normal only, stationary at the standard deviation per sample
        sn = loop.states["noise"]
        assert sn == slice(ns - 2, ns)
        a = math.exp(-2 * math.pi * 500.0 * dt)
        np.testing.assert_allclose(loop.F[0, sn, sn], a * np.eye(2), rtol=1e-15)
        np.testing.assert_array_equal(loop.F[0, sn, :sn.start], 0.0)
        np.testing.assert_allclose(loop.G[0, sn, 1:], np.diag([1e-4, 0.03]) * math.sqrt(1 - a * a),
                                   rtol=1e-12)
        np.testing.assert_array_equal(loop.G[0, sn, 0], 0.0)
        # the sensors read the states, not a fresh normal: no direct feed-through of noise
        np.testing.assert_array_equal(loop.J[:, :, 1:], 0.0)
        assert loop.H.shape == (3, len(OUTPUTS), ns) and loop.J.shape == (3, len(OUTPUTS), 3)
        # the road state is driven only by its own normal and never by the car
        phi, sigma = RandomRoad().ar1(dt)
        np.testing.assert_array_equal(loop.F[:, 4, :4], 0.0)
        assert loop.F[0, 4, 4] == phi and loop.G[0, 4, 0] == sigma
        assert np.all(vehicle_spectral_radius(loop) < 1), name
    deterministic = closed_loop(batch, Passive().law(dt), Bump(), NO_NOISE, dt)
    assert deterministic.F[0, 4, 4] == 1.0 and deterministic.G[0, 4, 0] == dt
    # the road's integrator is not counted as an instability
    assert np.all(vehicle_spectral_radius(deterministic) < 1)


def test_unstable_loop_is_refused(car):
    # u = +1e6 x1: a negative spring far stiffer than ks
    bad = FullStateLQR([-1e6, 0.0, 0.0, 0.0])
    loop = closed_loop(VehicleBatch.repeat(car, 2), bad.law(1e-3), Bump(), NO_NOISE, 1e-3)
    with pytest.raises(UnstableDesignError, match=r"controller 'lqr' does not stabilise car 0: "
                                                  r"closed-loop spectral radius .* >= 1"):
        require_stable(loop, "lqr")


def test_law_and_loop_time_steps_must_agree(car):
    with pytest.raises(SuspensionError, match="the law runs at dt = 0.001, the simulation at 0.002"):
        closed_loop(VehicleBatch.repeat(car, 1), Passive().law(1e-3), Bump(), NO_NOISE, 2e-3)
    with pytest.raises(SuspensionError, match="dt must be within"):
        closed_loop(VehicleBatch.repeat(car, 1), Passive().law(1e-3), Bump(), NO_NOISE, -1e-3)


def test_named_state_blocks_leave_out_the_road_and_the_filter(car, controllers):
    loop = closed_loop(VehicleBatch.repeat(car, 1), controllers["fslqr"].law(1e-3),
                       RandomRoad(), NO_NOISE, 1e-3, comfort=True)
    law = controllers["fslqr"].law(1e-3)
    assert loop.states["plant"] == slice(0, 4)
    assert loop.states["road"] == slice(4, 5)
    assert loop.states["controller"] == slice(5, 5 + law.n_states)
    assert loop.states["actuator"] == slice(5 + law.n_states, 6 + law.n_states)
    assert loop.states["filters"] == slice(6 + law.n_states, loop.n_states)
    assert loop.filter_states == 8
    keep = loop.car_states
    assert keep.tolist() == [0, 1, 2, 3] + list(range(5, 6 + law.n_states))
    # nothing feeds back into the road: its row has no entry of a car or controller state
    assert np.all(loop.F[0, loop.states["road"], keep] == 0.0)
    rho = np.max(np.abs(np.linalg.eigvals(loop.F[0][np.ix_(keep, keep)])))
    assert vehicle_spectral_radius(loop)[0] == rho
    assert loop.output_index("acc_weighted") == len(loop.outputs) - 1


def test_continuous_poles_are_the_log_over_dt_and_zero_is_minus_infinity():
    dt = 1e-3
    s = np.array([-2.0 + 30.0j, -0.5, -700.0 - 5.0j])
    np.testing.assert_allclose(continuous_poles(np.exp(s * dt), dt), s, rtol=1e-12)
    out = continuous_poles(np.array([0.0, 1.0]), dt)
    assert out[0] == -np.inf and out[1] == 0.0
    assert out.shape == (2,) and np.iscomplexobj(out)


def _van_loan_step_mean(A, S, dt):
    """(1/dt) int_0^dt e^{A t} S e^{A' t} dt from Van Loan's block exponential (one car)."""
    m = A.shape[0]
    Z = np.zeros((2 * m, 2 * m))
    Z[:m, :m], Z[:m, m:], Z[m:, m:] = -A, S, A.T
    X = scipy.linalg.expm(Z * dt)
    return X[m:, m:].T @ X[:m, m:] / dt


def _held_system(rng, moving, held, scale):
    """A Hold-like A: the first ``moving`` rows move (read every entry), the rest are zero."""
    m = moving + held
    A = np.zeros((m, m))
    A[:moving] = rng.standard_normal((moving, m)) * scale
    L = rng.standard_normal((m, m))
    return A, L @ L.T


def test_step_mean_by_blocks_is_van_loans_integral():
    """The integral by the moving rows' blocks against Van Loan's block exponential, for
    held rows in any place, none held, a stiff row and a batch of mixed patterns; a car's
    result is the same bits alone and in the batch."""
    from suspensim.closedloop import step_mean

    rng = np.random.default_rng(11)
    dt = 1e-3
    cases = [_held_system(rng, 5, 4, 300.0), _held_system(rng, 7, 0, 50.0),
             _held_system(rng, 3, 6, 5.0), _held_system(rng, 6, 3, 300.0)]
    # the held rows in the middle, not only last, and one car with a stiffer row
    perm = rng.permutation(9)
    cases[0] = (cases[0][0][perm][:, perm], cases[0][1][perm][:, perm])
    cases[3][0][0] *= 30.0
    for A, S in cases:
        got = step_mean(A[None], S[None], dt)[0]
        want = _van_loan_step_mean(A, S, dt)
        # the doublings' rounding grows with their number: 2e-13 at |A| dt = 2, 3e-12 at 50
        assert np.max(np.abs(got - want)) <= 1e-11 * np.max(np.abs(want))
        np.testing.assert_array_equal(got, got.T)
    batch = [c for c in cases if c[0].shape[0] == 9]
    A = np.stack([a for a, _ in batch])
    S = np.stack([s for _, s in batch])
    together = step_mean(A, S, dt)
    for b, (a, s) in enumerate(batch):
        np.testing.assert_array_equal(together[b], step_mean(a[None], s[None], dt)[0])


def test_mean_squares_of_a_group_of_held_outputs_only():
    """A group of outputs none of whose entries move (a held output alone) is its sums
    themselves, as in the whole Hold's integral; and a batch of no cars has no integrals."""
    from suspensim.closedloop import Hold, step_mean

    M = np.zeros((2, 3, 3))
    M[:, 0, 0], M[:, 0, 1] = [-40.0, -55.0], [7.0, 3.0]
    C = np.zeros((2, 2, 3))
    C[:, 0, 0], C[:, 1, 2] = 1.0, 2.0
    hold = Hold(M=M, P=np.zeros((2, 3, 1)), C=C, clip_input=np.zeros((2, 3, 1)), dt=1e-3,
                moving=2)
    X = np.random.default_rng(5).standard_normal((2, 3, 9))
    S = X @ np.swapaxes(X, 1, 2)
    whole = np.diagonal(hold.mean_covariance(S), axis1=1, axis2=2)
    np.testing.assert_allclose(hold.mean_squares(S), whole, rtol=1e-13)
    np.testing.assert_array_equal(hold.mean_squares(S)[:, 1], 4.0 * S[:, 2, 2])
    assert step_mean(np.zeros((0, 4, 4)), np.zeros((0, 4, 4)), 1e-3).shape == (0, 4, 4)
