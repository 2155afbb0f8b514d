"""The whole car's finite-state law: its estimate, its forces, the H2 gradient, the two
designs against full-state LQR, the decoupled half car, bad input."""

import math

import numpy as np
import pytest
import scipy.linalg
from conftest import cli_json

from suspensim import QuarterCar, SuspensionError
from suspensim.analysis import stationary_stats
from suspensim.bodies import FullCar, HalfCar, load_vehicle, state_space
from suspensim.bodyloop import body_closed_loop, stationary_rms
from suspensim.controllers import make_controller
from suspensim.controllers.body_fs import (
    DEFAULT_EPSILON,
    _Loop,
    body_finite_state,
    body_fslqr_design,
    body_h2_design,
    design_cost,
    finite_state_law,
    missed_force_share,
    projected_gains,
    structure_rows,
    velocity_estimator,
)
from suspensim.controllers.body_lqr import body_lqr_design
from suspensim.controllers.h2 import StaticOutputFeedback
from suspensim.roads import Bump, RandomRoad
from suspensim.sensors import DEFAULT_NOISE, NO_NOISE

#: A car of our own: lighter, shorter, stiffer at the front, with anti-roll bars and
#: unequal tracks.
OWN = FullCar(ms=900.0, iy=1300.0, ix=320.0, a=1.0, b=1.6, track=(1.5, 1.45),
              mu=(32.0, 32.0, 38.0, 38.0), ks=(34000.0, 34000.0, 26000.0, 26000.0),
              cs=(1400.0, 1400.0, 1100.0, 1100.0), kt=190000.0,
              anti_roll_front=14000.0, anti_roll_rear=5000.0)
ROAD = RandomRoad("C", 100.0)
DT = 2e-3


def _gains(car, seed):
    """Some finite-state gains (the tests of the law hold for any)."""
    rng = np.random.default_rng(seed)
    nc, nb = len(car.corners), car.body_mass.shape[0]
    return 3000.0 * rng.standard_normal((nc, nc)), 0.5 * rng.standard_normal((nc, nb))


def _by_hand(car):
    """The body's matrices written out from the car's parameters (not state_space)."""
    T = car.corner_geometry
    Mb = car.body_mass
    Ks = np.diag(car.ks).astype(float)
    if isinstance(car, FullCar):
        for axle, bar in enumerate((car.anti_roll_front, car.anti_roll_rear)):
            k = bar / car.track[axle] ** 2
            Ks[2 * axle:2 * axle + 2, 2 * axle:2 * axle + 2] += k * np.array([[1, -1], [-1, 1]])
    return T, Mb, Ks, np.diag(car.cs)


@pytest.mark.parametrize("car, sensors", [
    (HalfCar(), None), (FullCar(), None), (OWN, ("fr", "rl", "rr")),
    (OWN, ("fl", "fr", "rl", "rr")),
], ids=["half", "full", "own-three", "own-four"])
def test_the_law_reads_the_sensors_and_gives_the_state_feedback(car, sensors):
    """(a) the estimate is T' Cs d' of the exact state and (b) the sensor law's force is
    -K_fs x[k], in a simulation of the sampled car written here: sensors read at kT-
    (the accelerometers carry u[k-1]), the law's force held over the step."""
    ss = state_space(car)
    nx, nc = ss.B.shape
    nb = car.body_mass.shape[0]
    T, Mb, Ks, Cs = _by_hand(car)
    chosen = sensors or {"half": ("f", "r"), "full": ("fl", "fr", "rl")}[car.model]
    at = [car.corners.index(c) for c in chosen]
    M = np.zeros((nx + 2 * nc, nx + 2 * nc))
    M[:nx, :nx], M[:nx, nx:nx + nc], M[:nx, nx + nc:] = ss.A, ss.B, ss.E
    X = scipy.linalg.expm(M * 1e-3)
    Phi, Gu, Gw = X[:nx, :nx], X[:nx, nx:nx + nc], X[:nx, nx + nc:]
    Kd, Kv = _gains(car, 3)
    law = finite_state_law(car, (Kd, Kv), 1e-3, sensors)
    same = finite_state_law(car, np.hstack([Kd, Kv]) @ structure_rows(car), 1e-3, sensors)
    np.testing.assert_allclose(same.Dc, law.Dc, rtol=1e-9, atol=1e-9 * np.abs(law.Dc).max())
    assert law.reads[:nc] == tuple(f"travel_measured_{c}" for c in car.corners)
    assert law.reads[nc:] == tuple(f"acc_measured_{c}" for c in chosen)
    Ed, Ea, Eu = velocity_estimator(car, sensors)
    rng = np.random.default_rng(5)
    x = 1e-3 * rng.standard_normal(nx)
    u_prev, c = np.zeros(nc), np.zeros(law.n_states)
    worst_p = worst_u = 0.0
    for _ in range(400):
        d, vb, vu = x[:nc], x[2 * nc:2 * nc + nb], x[2 * nc + nb:]
        rate = T @ vb - vu
        body_acc = np.linalg.solve(Mb, T.T @ (u_prev - Ks @ d - Cs @ rate))
        m = np.concatenate([d, (T @ body_acc)[at]])
        p_true = T.T @ Cs @ rate
        p_est = Ed @ d + Ea @ m[nc:] + Eu @ u_prev
        u = law.Cc @ c + law.Dc @ m
        c = law.Ac @ c + law.Bc @ m
        want = -(Kd @ d + Kv @ p_true)
        worst_p = max(worst_p, np.max(np.abs(p_est - p_true)) / np.max(np.abs(p_true)))
        worst_u = max(worst_u, np.max(np.abs(u - want)) / np.max(np.abs(want)))
        np.testing.assert_allclose(u, -(np.hstack([Kd, Kv]) @ structure_rows(car) @ x),
                                   rtol=1e-9, atol=1e-9 * np.max(np.abs(want)))
        x = Phi @ x + Gu @ u + Gw @ (0.05 * rng.standard_normal(nc))
        u_prev = u
    assert worst_p < 1e-9 and worst_u < 1e-9


def test_the_h2_gradient_is_exact():
    """(c) the cost's gradient in every gain against central finite differences, with
    sensor noise (which enters through the gains) and without."""
    car = FullCar(a=1.1, b=1.5, anti_roll_front=8000.0)
    lqr = body_lqr_design(car)
    Kd, Kv, _ = projected_gains(car, lqr.gain, ROAD)
    nc, ny = Kd.shape[0], Kd.shape[0] + Kv.shape[1]
    scale = np.concatenate([np.full(nc, 1e4), np.ones(ny - nc)])
    basis = [np.outer(np.eye(nc)[i], np.eye(ny)[j] * scale[j])
             for i in range(nc) for j in range(ny)]
    phi = (np.hstack([Kd, Kv]) / scale).ravel()
    rng = np.random.default_rng(1)
    for noise in (DEFAULT_NOISE, NO_NOISE):
        loop = _Loop(car, lqr.weights, ROAD, DT, "independent", basis, noise=noise,
                     accelerometers=("fl", "fr", "rl"))
        value, grad = loop.cost(phi, scale)
        assert value == pytest.approx(design_cost(car, (Kd, Kv), road=ROAD, dt=DT,
                                                  noise=noise), rel=1e-9)
        for i in rng.choice(len(phi), 8, replace=False):
            # central differences at h and h/2, Richardson-extrapolated: the loop's slow
            # poles make the cost strongly curved, so plain differences converge slowly
            fd = [(loop.cost(phi + h * e, scale, gradient=False)[0]
                   - loop.cost(phi - h * e, scale, gradient=False)[0]) / (2 * h)
                  for e in [np.eye(len(phi))[i]] for h in (1e-4, 5e-5)]
            fd = (4 * fd[1] - fd[0]) / 3
            assert grad[i] == pytest.approx(fd, rel=1e-6, abs=1e-8 * np.max(np.abs(grad)))
    # the cost solves the road block apart (Stein equations): the whole loop's Lyapunov
    # equation agrees, on a coherent pair of tracks too (its road block is no shift)
    coherent = _Loop(car, lqr.weights, ROAD, DT, "coherent", basis, noise=DEFAULT_NOISE,
                     accelerometers=("fl", "fr", "rl"))
    assert coherent.cost(phi, scale)[0] == pytest.approx(
        design_cost(car, (Kd, Kv), road=ROAD, dt=DT, tracks="coherent"), rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("car", [
    load_vehicle("examples/vehicles/half.toml"), load_vehicle("examples/vehicles/full.toml"),
    OWN], ids=["half.toml", "full.toml", "own"])
def test_h2_design_between_lqr_and_the_projected_lqr(car):
    """(d) H2 <= the projected LQR (its start), >= the best full-state feedback on the
    same loop and cost (which is within 10 % of LQR's); the generalised FSLQR better
    than passive; every design stable."""
    h2 = body_h2_design(car, road=ROAD, dt=DT, floor=True)
    lqr = body_lqr_design(car)
    Kd, Kv, _ = projected_gains(car, lqr.gain, ROAD)
    projected = design_cost(car, (Kd, Kv), road=ROAD, dt=DT)
    assert h2.lqr_cost == pytest.approx(design_cost(car, lqr.gain, road=ROAD, dt=DT))
    assert h2.cost == pytest.approx(design_cost(car, h2, road=ROAD, dt=DT), rel=1e-12)
    floor = h2.details["full_state_floor"]
    assert floor <= min(h2.cost, h2.lqr_cost) and h2.cost <= projected
    # the continuous LQR gain is near the sampled optimum: at 2 ms within 15 % (0.88 of it
    # on half.toml, whose comfort-heavy gains are fast)
    assert floor > 0.85 * h2.lqr_cost
    assert h2.cost < 1.2 * h2.lqr_cost and h2.spectral_radius < 1
    assert h2.details["converged"]
    fs = body_fslqr_design(car, road=ROAD, dt=DT, starts=2)
    assert floor <= fs.cost <= projected and fs.spectral_radius < 1
    assert 0 <= fs.details["missed_share"] <= DEFAULT_EPSILON
    # the law that runs is the design's state feedback, its noise-free cost the loop's
    y = stationary_rms(body_closed_loop(car, ROAD, dt=DT, gain=h2.gain))
    assert y["acc"] < stationary_rms(body_closed_loop(car, ROAD, dt=DT))["acc"]


@pytest.mark.slow
def test_weight_search_within_rms_limits():
    """With rms_limit the search keeps to laws whose SWSc and DTLc stay within it (the
    continuous metric car; the sampled loop agrees within a few per cent)."""
    car = HalfCar()
    free = body_fslqr_design(car, road=ROAD, dt=DT, starts=0, objective="structure")
    limited = body_fslqr_design(car, road=ROAD, dt=DT, starts=0, objective="structure",
                                rms_limit=1 / 3)
    assert free.details["within_limits"] is None and limited.details["within_limits"]
    y = stationary_rms(body_closed_loop(car, ROAD, dt=DT, gain=limited.gain))
    assert max(y[k] for k in ("swsc_f", "swsc_r", "dtlc_f", "dtlc_r")) < 0.35
    y_free = stationary_rms(body_closed_loop(car, ROAD, dt=DT, gain=free.gain))
    assert y_free["dtlc_f"] > 1.0  # the unlimited search's law lifts the wheel
    assert limited.details["missed_share"] > free.details["missed_share"]


def test_generalised_eq16_is_zero_for_a_finite_state_gain_and_not_for_lqr():
    car = HalfCar(mu=(36.0, 41.0))
    # a finite-state gain: a little more damping of the travel rates, some travel stiffness
    Kd, Kv = np.array([[2000.0, 300.0], [-100.0, 1500.0]]), np.array([[0.3, 0.1], [0.1, 0.2]])
    stab = np.hstack([Kd, Kv]) @ structure_rows(car)
    assert missed_force_share(car, stab, ROAD) < 1e-12
    Kd2, Kv2, missed = projected_gains(car, stab, ROAD)
    np.testing.assert_allclose(Kd2, Kd, rtol=1e-8)
    np.testing.assert_allclose(Kv2, Kv, rtol=1e-8)
    assert missed < 1e-12
    # Table 2's comfort-heavy weights at every corner are nearly finite-state already (the
    # gain cancels most of the springs); a travel-heavy cost's gain is not
    assert missed_force_share(car, body_lqr_design(car).gain, ROAD) > 1e-5
    travel_heavy = {"swsc": 1e3, "dtlc": 1.0, "acc_corners": 1.0, "force": 1e-8}
    assert missed_force_share(car, body_lqr_design(car, travel_heavy).gain, ROAD) > 1e-2


def test_decoupled_half_car_is_the_quarter_cars_finite_state_law():
    """(e) iy = ms a b: the estimate is eq. 19-21 of each axle's quarter car (its share
    of the body's mass, the force of the step before), and the law with the quarter
    car's structure (K1 on the travel, K3 on its rate, K2 = 0, K4 = -K3) at each axle
    gives each axle's quarter-car numbers."""
    ms, a, b = 610.0, 1.15, 1.55
    car = HalfCar(ms=ms, iy=ms * a * b, a=a, b=b, mu=(36.0, 44.0), ks=(31000.0, 27000.0),
                  cs=(1250.0, 1100.0), kt=(205000.0, 195000.0))
    shares = np.array([b, a]) / (a + b)
    Ed, Ea, Eu = velocity_estimator(car)
    Tinv_t = np.linalg.inv(car.corner_geometry.T)
    # in corner coordinates, cs_i s_i' = u_i - ks_i s_i - m_i acc_i: one corner each
    np.testing.assert_allclose(Tinv_t @ Ea, -np.diag(ms * shares), atol=1e-9)
    np.testing.assert_allclose(Tinv_t @ Ed, -np.diag(car.ks), atol=1e-9)
    np.testing.assert_allclose(Tinv_t @ Eu, np.eye(2), atol=1e-12)
    K1, K3 = np.array([4000.0, 2500.0]), np.array([1800.0, 1500.0])
    Kd, Kv = np.diag(K1), np.diag(K3) @ np.linalg.inv(np.diag(car.cs)) @ Tinv_t
    gain = np.hstack([Kd, Kv]) @ structure_rows(car)
    nx = gain.shape[1]
    for i in range(2):  # per corner [K1, 0 (tyre), K3 (body at the corner), -K3 (wheel)]
        row = np.zeros(nx)
        row[[i, 2 + i, 6 + i]] = K1[i], 0.0, -K3[i]
        np.testing.assert_allclose(gain[i, [0, 1, 2, 3, 6, 7]], row[[0, 1, 2, 3, 6, 7]],
                                   atol=1e-9)
    road = RandomRoad("C", 60.0)
    half = stationary_rms(body_closed_loop(car, road, dt=DT, gain=gain), instant="samples")
    for i, corner in enumerate(("f", "r")):
        quarter = QuarterCar(ms=ms * shares[i], mu=car.mu[i], ks=car.ks[i], cs=car.cs[i],
                             kt=car.kt[i], ct=car.ct[i])
        law = StaticOutputFeedback([K1[i], K3[i]], ("suspension_travel", "travel_rate"))
        want = stationary_stats(law, road, car=quarter, noise=NO_NOISE, dt=DT,
                                instant="samples")
        for signal in ("swsc", "dtlc", "acc", "force"):
            assert half[f"{signal}_{corner}"] == pytest.approx(
                float(want.rms[signal][0]), rel=1e-8), signal


@pytest.mark.slow
def test_body_finite_state_maps_the_quarter_cars_names():
    car = HalfCar()
    law = body_finite_state(make_controller("h2", QuarterCar()), car, DT)
    assert law.measures == "sensors" and law.n_forces == 2
    assert law.reads == ("travel_measured_f", "travel_measured_r", "acc_measured_f",
                         "acc_measured_r")
    fs = body_finite_state(make_controller("fslqr", QuarterCar()), car, DT)
    assert fs.reads == law.reads and not np.allclose(fs.Dc, law.Dc)
    with pytest.raises(SuspensionError, match="controller 'pid' has no finite-state law "
                                              "for a half car; give fslqr or h2"):
        body_finite_state(make_controller("pid", QuarterCar()), car, DT)


def test_bad_input():
    """(f) one clear message naming the argument."""
    full = FullCar()
    with pytest.raises(SuspensionError, match="'pitch' is no output of the full car") as e:
        body_h2_design(full, {"pitch": 1.0})
    assert e.value.argument == "weights"
    with pytest.raises(SuspensionError, match="'pitch' is no output"):
        body_fslqr_design(full, {"pitch": 1.0})
    with pytest.raises(SuspensionError, match=r"accelerometers at \['fl', 'fr'\] do not fix "
                       "the body's heave, pitch, roll accelerations: a full car needs 3 "
                       "at distinct corners not on one line") as e:
        finite_state_law(full, _gains(full, 0), 1e-3, ("fl", "fr"))
    assert e.value.argument == "accelerometers"
    with pytest.raises(SuspensionError, match="do not fix"):
        velocity_estimator(full, ("fl", "fl", "fr"))
    with pytest.raises(SuspensionError, match=r"a half car needs 2 at distinct corners, "):
        velocity_estimator(HalfCar(), ("f", "f"))
    with pytest.raises(SuspensionError, match=r"accelerometers must be corners of the full "
                                              r"car \(fl, fr, rl, rr\); got 'f'"):
        velocity_estimator(full, ("f", "fr", "rl"))
    with pytest.raises(SuspensionError, match="Incompatible dimensions of the finite-state "
                                              r"gains; expected travel \(4, 4\)") as e:
        finite_state_law(full, (np.zeros((4, 3)), np.zeros((4, 3))), 1e-3)
    assert e.value.argument == "gain"
    with pytest.raises(SuspensionError, match="gain is not finite-state") as e:
        finite_state_law(full, body_lqr_design(full).gain, 1e-3)
    assert e.value.argument == "gain"
    with pytest.raises(SuspensionError, match="vehicle must be a HalfCar or FullCar"):
        body_h2_design(QuarterCar())
    with pytest.raises(SuspensionError, match="the finite-state designs need a RandomRoad; "
                                              "got Bump") as e:
        body_fslqr_design(HalfCar(), road=Bump())
    assert e.value.argument == "road"
    with pytest.raises(SuspensionError, match="gain does not stabilise the car") as e:
        projected_gains(HalfCar(), -1e6 * np.hstack([np.eye(2), np.zeros((2, 6))]))
    assert e.value.argument == "gain"
    with pytest.raises(SuspensionError, match="the force weight's bounds must be "
                                              "0 < lower <= upper; got 0, 1e-06"):
        body_fslqr_design(HalfCar(), lower=(1, 1, 1, 0.0), upper=(1e4, 1e4, 1e4, 1e-6))
    with pytest.raises(SuspensionError, match="rms_limit must be > 0") as e:
        body_fslqr_design(HalfCar(), rms_limit=-0.1)
    assert e.value.argument == "rms_limit"
    with pytest.raises(SuspensionError, match="initial gains do not stabilise the car"):
        body_h2_design(HalfCar(), road=ROAD, dt=DT,
                       initial=(-1e6 * np.eye(2), np.zeros((2, 2))))
    assert math.isinf(design_cost(HalfCar(), (-1e6 * np.eye(2), np.zeros((2, 2))),
                                  road=ROAD, dt=DT))


@pytest.mark.parametrize("car", [load_vehicle("examples/vehicles/half.toml"), OWN],
                         ids=["half.toml", "own"])
def test_cost_search_never_worse_than_the_projected_lqr_and_within_epsilon(car):
    """(item 1) The default weight search: its law costs no more than the projection of
    the judged weights' LQR gain (computed here on its own), its missed share (recomputed
    from the weights it found) is within epsilon, and it costs less than the structural
    search's law, which cancels the suspension."""
    fs = body_fslqr_design(car, road=ROAD, dt=DT, starts=2, max_iter=60)
    Kd, Kv, missed0 = projected_gains(car, body_lqr_design(car).gain, ROAD)
    projected = design_cost(car, (Kd, Kv), road=ROAD, dt=DT)
    assert fs.details["objective"] == "cost"
    assert fs.details["start_cost"] == pytest.approx(projected, rel=1e-9)
    assert fs.details["start_missed_share"] == pytest.approx(missed0, rel=1e-9)
    assert fs.cost <= projected and fs.cost == pytest.approx(design_cost(car, fs, road=ROAD,
                                                                         dt=DT), rel=1e-9)
    found = body_lqr_design(car, fs.details["lqr_weights"]).gain
    missed = missed_force_share(car, found, ROAD)
    assert missed == pytest.approx(fs.details["missed_share"], rel=1e-9)
    assert missed <= DEFAULT_EPSILON and fs.details["epsilon"] == DEFAULT_EPSILON
    structure = body_fslqr_design(car, road=ROAD, dt=DT, starts=0, max_iter=40,
                                  objective="structure")
    assert structure.details["missed_share"] < missed
    assert fs.cost < 0.75 * structure.cost and fs.spectral_radius < 1
    assert fs.lqr_cost < fs.cost < fs.passive_cost


def test_cost_search_is_deterministic_and_keeps_a_tight_epsilon():
    """Seeded: the same weights twice. An epsilon below the start's missed share keeps
    the start's share as the bound (the start stays feasible), and it holds."""
    car = HalfCar()
    first = body_fslqr_design(car, road=ROAD, dt=DT, starts=2, max_iter=30, epsilon=1e-6)
    again = body_fslqr_design(car, road=ROAD, dt=DT, starts=2, max_iter=30, epsilon=1e-6)
    assert first.details["lqr_weights"] == again.details["lqr_weights"]
    assert first.cost == again.cost
    start = first.details["start_missed_share"]
    assert start > 1e-6 and first.details["missed_share_bound"] == start
    assert first.details["missed_share"] <= start
    assert first.cost <= first.details["start_cost"]


@pytest.mark.slow
def test_fslqr_on_full_toml_keeps_the_tyres_on_the_road(capsys):
    """(item 1) ``analyze --vehicle full.toml --controller fslqr`` at class C, 100 km/h:
    every corner's DTLc RMS below 3 x passive's (the truth measured: 0.47-0.53, passive
    0.27-0.33, LQR of Table 2's weights 0.81-0.95), where the structural search's law
    gave 0.93-1.12."""
    fs, passive = (cli_json(["analyze", "--vehicle", "examples/vehicles/full.toml",
                             "--controller", name, "--speed-kmh", "100"], capsys)
                   for name in ("fslqr", "passive"))
    for c in ("fl", "fr", "rl", "rr"):
        assert fs["rms"][f"dtlc_{c}"] < 3 * passive["rms"][f"dtlc_{c}"]
        assert fs["rms"][f"dtlc_{c}"] < 0.6
    car = load_vehicle("examples/vehicles/full.toml")
    structure = body_fslqr_design(car, dict(zip(("swsc", "dtlc", "acc_corners", "force"),
                                                 (1.0, 9990.0, 2197.0, 1e-8))),
                                  objective="structure", starts=0, max_iter=40)
    old = stationary_rms(body_closed_loop(car, RandomRoad("C", 100.0), dt=1e-3,
                                          law=structure.law(), noise=DEFAULT_NOISE))
    assert min(old[f"dtlc_{c}"] for c in ("fl", "fr", "rl", "rr")) > 0.8
    # the payload describes the whole car's law, not the quarter car's
    assert fs["method"] == "fslqr" and fs["objective"] == "cost"
    assert fs["missed_share"] <= fs["epsilon"] and fs["cost_vs_lqr"] < 1.1
    assert "weights_source" not in fs and "gain" not in fs



def test_bad_search_options():
    """(item 1) one line each, naming the argument."""
    for value in ("bogus", None):
        with pytest.raises(SuspensionError, match=f"objective must be one of cost, "
                                                  f"structure; got {value!r}") as e:
            body_fslqr_design(HalfCar(), objective=value)
        assert e.value.argument == "objective"
    for value in (0.0, -0.1, 1.5, True, "0.1"):
        with pytest.raises(SuspensionError, match=r"epsilon is a share of the force's "
                                                  r"variance, 0 < epsilon <= 1; got ") as e:
            body_fslqr_design(HalfCar(), epsilon=value)
        assert e.value.argument == "epsilon"


def test_body_description_is_the_whole_cars_law():
    """(item 2) Every controller's description of the whole car: its keys, and numbers
    equal to the design's (not the quarter car's gain and "paper Table 2")."""
    from suspensim.bodysim import body_description, body_lqr_weights
    from suspensim.controllers.body_fs import body_finite_state_design
    from suspensim.controllers.body_skyhook import corner_skyhook_c_sky
    from suspensim.summaries import body_analysis_summary

    car, q = HalfCar(), QuarterCar()
    assert body_description(make_controller("passive", q), car, DT) == {"controller": "passive"}
    lqr = make_controller("lqr", q)
    d = body_description(lqr, car, DT)
    assert d == {"controller": "lqr", "method": "lqr", "measures": "state",
                 "weights": body_lqr_design(car, body_lqr_weights(lqr.design.weights)).weights}
    assert d["weights"]["dtlc_r"] == lqr.design.weights[1]
    sky = make_controller("skyhook", q)
    d = body_description(sky, car, DT)
    expected = corner_skyhook_c_sky(car, weights=sky.design.weights, leak_hz=sky.leak_hz,
                                    measures=sky.measures)
    assert d["c_sky"] == dict(zip(("f", "r"), map(float, np.broadcast_to(expected, 2))))
    assert d["leak_hz"] == sky.leak_hz and d["measures"] == sky.measures
    for name in ("fslqr", "h2"):
        controller = make_controller(name, q)
        d = body_description(controller, car, DT)
        design = body_finite_state_design(controller, car, DT)
        assert d["method"] == name and d["measures"] == "sensors"
        assert d["reads"] == ["travel_measured_f", "travel_measured_r", "acc_measured_f",
                              "acc_measured_r"] == list(design.law().reads)
        assert d["weights"] == design.weights and d["weights"]["dtlc_f"] == \
            controller.design.weights[1]
        assert d["gains"] == design.named_gains()
        assert d["gains"]["travel"]["force_r"]["suspension_travel_f"] == design.travel_gain[1, 0]
        assert d["cost"] == design.cost and d["lqr_cost"] == design.lqr_cost
        assert d["cost_vs_lqr"] == pytest.approx(design.cost / design.lqr_cost, rel=1e-15)
        assert d["cost_vs_passive"] == pytest.approx(design.cost / design.passive_cost,
                                                     rel=1e-15)
        assert d["spectral_radius"] == design.spectral_radius < 1
        assert d["design_loop"] == {"road_class": "C", "speed_kmh": 100.0, "dt": DT,
                                    "tracks": "independent"}
        assert ("missed_share" in d) == (name == "fslqr")
        if name == "fslqr":
            assert d["objective"] == "cost" and d["epsilon"] == DEFAULT_EPSILON
            assert d["lqr_weights"] == design.details["lqr_weights"]
            assert d["missed_share"] == design.details["missed_share"] <= DEFAULT_EPSILON
        payload = body_analysis_summary(name, controller, ROAD, car=car, dt=DT)
        assert payload["cost"] == d["cost"] and payload["reads"] == d["reads"]
        assert "weights_source" not in payload and "gain" not in payload
    with pytest.raises(SuspensionError, match="controller 'pid' does not run on a half "
                                              "car yet") as e:
        body_description(make_controller("pid", q), car, DT)
    assert e.value.argument == "controller"


def test_export_records_the_whole_cars_finite_state_design():
    """(item 2) export json of a whole car's fslqr carries the design's description."""
    from suspensim.bodysim import body_description
    from suspensim.export import design_record

    car = HalfCar()
    controller = make_controller("fslqr", QuarterCar())
    rec = design_record(controller, car=car, dt=DT, date="2024-01-01")
    d = body_description(controller, car, DT)
    assert rec["design"]["method"] == "fslqr" and rec["design"]["cost"] == d["cost"]
    assert rec["design"]["reads"] == rec["law"]["measurements"] == d["reads"]
    assert rec["design"]["missed_share"] == d["missed_share"]
