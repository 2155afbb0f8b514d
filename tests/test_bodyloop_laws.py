"""The whole car's loop under a law on its state or its sensors, with noise, an actuator lag
and the Wk filter, against computations that do not use the loop: a car in absolute
coordinates simulated in the test, sub-stepped between the samples, and quarter cars."""

import math

import numpy as np
import pytest
import scipy.linalg

from suspensim import QuarterCar, SuspensionError
from suspensim.actuator import Actuator
from suspensim.bodies import FullCar, HalfCar
from suspensim.bodyloop import (ACCELEROMETERS, WheelbaseDelay, body_closed_loop,
                                sensor_signals, state_law, stationary_rms)
from suspensim.bodysim import body_law, run_body
from suspensim.closedloop import closed_loop, inter_sample_mean_square
from suspensim.comfort import wk_filter
from suspensim.controllers import make_controller
from suspensim.controllers.body_lqr import body_lqr_design
from suspensim.law import DiscreteLaw
from suspensim.roads import RandomRoad
from suspensim.sensors import NO_NOISE, SensorNoise
from suspensim.signals import corner_signals, model_states
from suspensim.simulation import simulate
from suspensim.vehicle import PAPER_VEHICLE, VehicleBatch

DT = 1e-3
#: A small saloon that is none of examples/vehicles: one track, so its corners are a
#: rectangle and the body's acceleration at RR is FR + RL - FL.
CAR = FullCar(ms=900.0, iy=1300.0, ix=320.0, a=1.0, b=1.6, track=1.45,
              mu=(30.0, 30.0, 45.0, 45.0), ks=(26000.0, 26000.0, 21000.0, 21000.0),
              cs=1000.0, kt=190000.0, ct=(0.0, 0.0, 15.0, 15.0), anti_roll_front=9000.0)
HALF = HalfCar(ms=650.0, iy=1000.0, a=1.1, b=1.4, mu=(38.0, 42.0), ks=(28000.0, 24000.0),
               cs=(1100.0, 1000.0), kt=190000.0)
#: The law's gains: a spring on the travel (N/m), sky-hook on the leaky integral of the
#: body's acceleration at the corner (N s/m, integrator pole at 0.5 Hz), and a little of
#: the acceleration itself (kg), a feed-through on what carries the force of the step before.
SPRING, SKY, MASS = 5000.0, 1500.0, 20.0
LEAK = math.exp(-2 * math.pi * 0.5 * DT)


def sensor_law(car, dt=DT) -> DiscreteLaw:
    """Per corner ``u = -k travel - g c - m acc``, ``c[k+1] = leak c[k] + dt acc[k]``, from
    the car's own sensors (:data:`ACCELEROMETERS`; the full car's RR acceleration from the
    other three, ``FR + RL - FL``)."""
    model = car.model
    corners = car.corners
    reads = sensor_signals(car)
    n = len(corners)
    acc = np.zeros((n, len(reads)))  # the body's acceleration at each corner from the reads
    for i, c in enumerate(corners):
        if c in ACCELEROMETERS[model]:
            acc[i, reads.index(f"acc_measured_{c}")] = 1.0
        else:
            for other, sign in (("fr", 1.0), ("rl", 1.0), ("fl", -1.0)):
                acc[i, reads.index(f"acc_measured_{other}")] += sign
    travel = np.zeros((n, len(reads)))
    travel[np.arange(n), [reads.index(t) for t in corner_signals("travel_measured", model)]] = 1
    return DiscreteLaw(LEAK * np.eye(n), dt * acc, -SKY * np.eye(n),
                       -SPRING * travel - MASS * acc, "sensors", dt, reads=reads)


class AbsoluteCar:
    """The car in absolute coordinates, written here from its geometry: ``q = [z, theta,
    (phi), wheels]``, ``M q'' + C q' + K q = T'u (body) - u (wheels) + Kt zr + Ct zr'``,
    the road ``zr`` moving linearly within a step and the force held; the exact step of
    ``[q, q', zr]`` over ``h`` from one matrix exponential."""

    def __init__(self, car):
        full = isinstance(car, FullCar)
        self.car = car
        x = np.array([car.a, car.a, -car.b, -car.b] if full else [car.a, -car.b])
        cols = [np.ones_like(x), x]
        if full:
            y = np.array([car.track[0], -car.track[0], car.track[1], -car.track[1]]) / 2
            cols.append(y)
        self.T = np.column_stack(cols)
        nb, nc = self.T.shape[1], len(x)
        body = [car.ms, car.iy] + ([car.ix] if full else [])
        self.nb, self.nc = nb, nc
        M = np.diag(body + list(car.mu))
        travel = np.hstack([self.T, -np.eye(nc)])  # zs at the corner minus zu
        ks, cs = np.diag(car.ks), np.diag(car.cs)
        K = travel.T @ ks @ travel
        C = travel.T @ cs @ travel
        if full:
            # an anti-roll bar: anti_roll / track^2 between the axle's two travels
            for axle, (left, right) in ((car.anti_roll_front, (0, 1)),
                                        (car.anti_roll_rear, (2, 3))):
                t = car.track[left // 2]
                bar = (travel[left] - travel[right])[None]
                K += axle / t**2 * bar.T @ bar
        K[nb:, nb:] += np.diag(car.kt)
        C[nb:, nb:] += np.diag(car.ct)
        n = nb + nc
        self.Minv = np.linalg.inv(M)
        self.K, self.C, self.n = K, C, n
        self.Bq = np.vstack([self.T.T, -np.eye(nc)])
        self.Kr = np.vstack([np.zeros((nb, nc)), np.diag(car.kt)])
        self.Cr = np.vstack([np.zeros((nb, nc)), np.diag(car.ct)])
        # s = [q, q', zr], inputs [u, w]
        A = np.zeros((2 * n + nc, 2 * n + nc + 2 * nc))
        A[:n, n:2 * n] = np.eye(n)
        A[n:2 * n, :n] = -self.Minv @ K
        A[n:2 * n, n:2 * n] = -self.Minv @ C
        A[n:2 * n, 2 * n:2 * n + nc] = self.Minv @ self.Kr
        A[n:2 * n, 2 * n + nc:2 * n + 2 * nc] = self.Minv @ self.Bq
        A[n:2 * n, 2 * n + 2 * nc:] = self.Minv @ self.Cr
        A[2 * n:, 2 * n + 2 * nc:] = np.eye(nc)
        self.A = A
        self.travel = travel
        share = np.where(x > 0, car.b, car.a) / car.wheelbase / (2 if full else 1)
        self.load = (car.ms * share + np.array(car.mu)) * car.g

    def step(self, h):
        m = self.A.shape[0]
        X = np.zeros((self.A.shape[1],) * 2)
        X[:m] = self.A
        E = scipy.linalg.expm(X * h)
        nc = self.nc
        return E[:m, :m], E[:m, m:m + nc], E[:m, m + nc:]

    def accelerations(self, s, u, w):
        n, nc = self.n, self.nc
        q, v, zr = s[:n], s[n:2 * n], s[2 * n:]
        return self.Minv @ (-self.K @ q - self.C @ v + self.Kr @ zr + self.Bq @ u
                            + self.Cr @ w)

    def outputs(self, s, u, u_before, w, w_before):
        """The loop's outputs by name: performance ones under the force of the step, the
        sensors' under the force of the step before (and the road velocity then)."""
        car, n, nb = self.car, self.n, self.nb
        corners = car.corners
        q, zr = s[:n], s[2 * n:]
        d = self.travel @ q
        e = q[nb:] - zr
        qdd = self.accelerations(s, u, w)
        read = self.accelerations(s, u_before, w_before)
        y = {"acc": qdd[0], "pitch_acc": qdd[1]}
        if nb == 3:
            y["roll_acc"] = qdd[2]
        for i, c in enumerate(corners):
            y[f"swsc_{c}"] = d[i] / car.z_max[i]
            y[f"dtlc_{c}"] = car.kt[i] * e[i] / self.load[i]
            y[f"acc_{c}"] = self.T[i] @ qdd[:nb]
            y[f"force_{c}"] = u[i]
            y[f"travel_measured_{c}"] = d[i]
            y[f"acc_measured_{c}"] = self.T[i] @ read[:nb]
            y[f"road_height_{c}"] = zr[i]
        return y


def run_loop(loop, steps, seed):
    """The loop's own recursion in numpy from rest, its outputs, inputs and states."""
    F, G, H, J = loop.F[0], loop.G[0], loop.H[0], loop.J[0]
    d = np.random.default_rng(seed).standard_normal((steps, G.shape[1]))
    xi = np.zeros(F.shape[0])
    ys, xs = [], []
    for k in range(steps):
        xs.append(xi)
        ys.append(H @ xi + J @ d[k])
        xi = F @ xi + G @ d[k]
    return np.array(ys), d, np.array(xs)


def run_absolute(car, law, zr, substeps=1):
    """``law`` on the absolute car over the wheels' road heights ``zr`` (steps + 1, corners),
    the sensors read before the force steps. Returns the outputs at the samples and each
    output's mean square over each step by Simpson's rule on ``substeps`` (even) sub-steps
    of the continuous car (None for one sub-step)."""
    plant = AbsoluteCar(car)
    Phi, Gu, Gw = plant.step(DT / substeps)
    steps = len(zr) - 1
    w = np.diff(zr, axis=0) / DT
    s = np.zeros(Phi.shape[0])
    s[2 * plant.n:] = zr[0]
    c = np.zeros(law.n_states)
    u_before = np.zeros(plant.nc)
    w_before = np.zeros(plant.nc)
    at_samples, within = [], []
    simpson = np.ones(substeps + 1)
    simpson[1:-1:2], simpson[2:-1:2] = 4.0, 2.0
    simpson /= simpson.sum()
    for k in range(steps):
        y = plant.outputs(s, u_before, u_before, w_before, w_before)
        m = np.array([y[r] for r in law.reads]) if law.measures == "sensors" else None
        u = law.Cc @ c + law.Dc @ m
        c = law.Ac @ c + law.Bc @ m
        y = plant.outputs(s, u, u_before, w[k], w_before)
        at_samples.append(y)
        if substeps > 1:
            sq = {name: 0.0 for name in y}
            sub = s
            for j in range(substeps + 1):
                yj = plant.outputs(sub, u, u, w[k], w[k])
                for name in sq:
                    sq[name] += simpson[j] * yj[name] ** 2
                sub = Phi @ sub + Gu @ u + Gw @ w[k]
            within.append(sq)
        for _ in range(substeps):
            s = Phi @ s + Gu @ u + Gw @ w[k]
        u_before, w_before = u, w[k]
    return at_samples, within or None


def test_a_state_law_is_the_gain():
    """(a) A law reading the state with Dc = -K is ``gain=K``, bit for bit."""
    road = RandomRoad("C", 80.0)
    K = body_lqr_design(CAR, {"swsc": 2.0, "dtlc": 1.0, "acc_corners": 5.0,
                              "force": 1e-6}).gain
    law = DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 15)), np.zeros((4, 0)), -K, "state",
                      DT, reads=model_states("full"))
    for options in (dict(), dict(noise=SensorNoise(), actuator=Actuator(bandwidth_hz=30.0),
                                 comfort=True)):
        a = body_closed_loop(CAR, road, law=law, **options)
        b = body_closed_loop(CAR, road, gain=K, **options)
        for m in ("F", "G", "H", "J"):
            np.testing.assert_array_equal(getattr(a, m), getattr(b, m))
        np.testing.assert_array_equal(a.hold.P, b.hold.P)
    # and the controller's dispatch gives the same loop as the controller's gain
    lqr = make_controller("lqr", PAPER_VEHICLE)
    by_law = stationary_rms(body_closed_loop(CAR, road, law=body_law(lqr, CAR, DT)))
    from suspensim.bodysim import body_gain
    by_gain = stationary_rms(body_closed_loop(CAR, road, gain=body_gain(lqr, CAR)))
    assert by_law == by_gain


@pytest.mark.parametrize("car", [CAR, HALF], ids=["full", "half"])
def test_b_a_sensor_law_against_the_car_simulated_in_the_test(car):
    """(b) The loop's outputs under a sensor law equal the absolute car's, sensors read
    before the force steps, on the loop's own road heights (noise-free)."""
    road = RandomRoad("D", 70.0)
    law = sensor_law(car)
    loop = body_closed_loop(car, road, law=law)
    steps = 3000
    y, _, _ = run_loop(loop, steps + 1, seed=7)
    zr = y[:, [loop.output_index(k) for k in corner_signals("road_height", car.model)]]
    want, _ = run_absolute(car, law, zr)
    assert len(want) == steps
    for name in loop.outputs:
        got = y[:steps, loop.output_index(name)]
        ref = np.array([w[name] for w in want])
        scale = np.max(np.abs(ref))
        assert scale > 0, name
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * scale, err_msg=name)


def _hold_mean_square(loop, steps, seed):
    """The loop run in numpy from rest, and each output's mean square over the run from
    its Hold's sum of ``s_k s_k'`` (as the kernel streams it)."""
    y, d, xs = run_loop(loop, steps + 1, seed)
    hold = loop.hold
    s = (hold.P[0] @ np.hstack([xs, d]).T).T[:steps]
    outer = np.array([s[:, i] * s[:, j] for j in range(hold.size) for i in range(j + 1)])
    return y, s, inter_sample_mean_square(hold, outer.sum(axis=1)[None])[0] / steps


@pytest.mark.parametrize("car", [CAR, HALF], ids=["full", "half"])
@pytest.mark.parametrize("options", [
    dict(), dict(noise=SensorNoise()),
    dict(noise=SensorNoise(), actuator=Actuator(bandwidth_hz=30.0), comfort=True)],
    ids=["ideal", "noise", "lag-comfort"])
def test_the_holds_pairs_are_every_entry_an_output_reads(car, options):
    """The kernel sums only the entries of ``sum s_k s_k'`` that :meth:`Hold.pairs` names.
    An entry left out changes no output's mean square, to the bit, whatever it holds;
    and the mean squares from the pairs' sums alone are the full triangle's bits."""
    loop = body_closed_loop(car, RandomRoad("C", 90.0), law=sensor_law(car), **options)
    hold, m = loop.hold, loop.hold.size
    pairs = hold.pairs()
    i, j = pairs.astype(int)
    assert np.all(i <= j) and len(set(zip(i, j))) == len(i)
    assert np.array_equal(np.lexsort((i, j)), np.arange(len(i)))  # column by column
    rng = np.random.default_rng(4)
    X = rng.standard_normal((m, 3 * m))
    S = (X @ X.T)[None]
    base = np.diagonal(hold.mean_covariance(S), axis1=1, axis2=2)
    left = np.ones((m, m), dtype=bool)
    left[i, j] = left[j, i] = False
    if options.get("noise"):
        # a sensor's held noise with another sensor's is read by no output
        assert left.any()
    junk = rng.standard_normal((m, m)) * 1e3
    T = S.copy()
    T[0][left] = (junk + junk.T)[left]
    np.testing.assert_array_equal(
        np.diagonal(hold.mean_covariance(T), axis1=1, axis2=2), base)
    _, s, full = _hold_mean_square(loop, 300, seed=5)
    outer = np.array([s[:, a] * s[:, b] for a, b in zip(i, j)]).sum(axis=1)
    np.testing.assert_array_equal(inter_sample_mean_square(hold, outer[None], pairs)[0] / 300,
                                  full)


@pytest.mark.parametrize("car", [CAR, HALF, PAPER_VEHICLE], ids=["full", "half", "quarter"])
@pytest.mark.parametrize("options", [
    dict(), dict(noise=SensorNoise()),
    dict(noise=SensorNoise(), actuator=Actuator(bandwidth_hz=30.0), comfort=True)],
    ids=["ideal", "noise", "lag-comfort"])
def test_mean_squares_by_groups_are_the_whole_integrals(car, options):
    """:meth:`Hold.mean_squares` (each group of outputs' block through the step integral
    on its own) against the diagonal of :meth:`Hold.mean_covariance` (the whole Hold's),
    on a random covariance: the same to rounding, for every model; on the full car the
    road heights' group is apart from the car's motion."""
    if isinstance(car, QuarterCar):
        noise = options.get("noise", NO_NOISE)
        loop = closed_loop(VehicleBatch.repeat(car, 1), make_controller("fslqr", car).law(DT),
                           RandomRoad("C", 90.0), noise, DT,
                           actuator=options.get("actuator", Actuator()),
                           comfort=options.get("comfort", False))
    else:
        loop = body_closed_loop(car, RandomRoad("C", 90.0), law=sensor_law(car), **options)
    hold, m = loop.hold, loop.hold.size
    X = np.random.default_rng(8).standard_normal((m, 3 * m))
    S = (X @ X.T)[None]
    whole = np.diagonal(hold.mean_covariance(S), axis1=1, axis2=2)
    np.testing.assert_allclose(hold.mean_squares(S), whole, rtol=1e-12)
    groups = hold.groups()
    assert sorted(np.concatenate([rows for *_, rows in groups]).tolist()) == list(range(
        len(loop.outputs)))
    if car is CAR:
        heights = [loop.outputs.index(k) for k in corner_signals("road_height", "full")]
        assert len(groups) == 2 and set(heights) <= set(groups[1][2].tolist())
        assert groups[0][0].size < m


@pytest.mark.parametrize("car", [CAR, HALF], ids=["full", "half"])
def test_c_the_continuous_rms_against_a_sub_stepped_car(car):
    """(c) The Hold's mean square over the steps of one run equals the absolute car's,
    sub-stepped 20 times per step (Simpson's rule), on the same road under the same law,
    and differs from the samples' where the held force steps (the accelerations)."""
    road = RandomRoad("C", 90.0)
    law = sensor_law(car)
    loop = body_closed_loop(car, road, law=law)
    steps = 1500
    y, _, got = _hold_mean_square(loop, steps, seed=3)
    zr = y[:, [loop.output_index(k) for k in corner_signals("road_height", car.model)]]
    _, within = run_absolute(car, law, zr, substeps=20)
    moved = 0
    for name in loop.outputs:
        if name.startswith(("travel_measured", "acc_measured")):
            continue  # the sensors read at kT-: their samples are not the Hold's t = 0
        ref = np.mean([w[name] for w in within])
        assert got[loop.output_index(name)] == pytest.approx(ref, rel=1e-6), name
        samples = np.mean(y[:steps, loop.output_index(name)] ** 2)
        moved += abs(samples / ref - 1) > 1e-3
    assert moved >= 3  # acc, pitch_acc, acc_<c>: the force steps at the samples


def test_c_a_lagged_holds_start_is_the_sample():
    """With a lag the force is continuous: the Hold at t = 0 gives every output's sample
    but the sensors' (read just before)."""
    loop = body_closed_loop(CAR, RandomRoad("C", 90.0), law=sensor_law(CAR),
                            actuator=Actuator(bandwidth_hz=40.0), noise=SensorNoise())
    y, s, got = _hold_mean_square(loop, 400, seed=1)
    start = (loop.hold.C[0] @ s.T).T
    for name in loop.outputs:
        i = loop.output_index(name)
        if not name.startswith(("travel_measured", "acc_measured")):
            np.testing.assert_allclose(start[:, i], y[:400, i], rtol=0,
                                       atol=1e-12 * np.max(np.abs(y[:, i])), err_msg=name)
    assert np.all(np.isfinite(got)) and np.all(got > 0)


def test_c_monte_carlo_agrees_with_the_exact_continuous_rms():
    """(c) The compiled kernel's streamed continuous RMS, a sensor law with noise and a
    lag, against the exact one: the mean ratio is 1 within 4 standard errors."""
    road = RandomRoad("C", 80.0)
    law = sensor_law(CAR)
    noise = SensorNoise()
    actuator = Actuator(bandwidth_hz=25.0)
    run = run_body(CAR, law, road, tracks="independent", dt=DT, steps=8000, warm=0,
                   samples=12, seed=5, ranges=None, series=False, stationary=True,
                   allow_unstable=False, chunk_size=256, first_vehicle=0, name="test",
                   noise=noise, actuator=actuator)
    exact = stationary_rms(body_closed_loop(CAR, road, law=law, noise=noise,
                                            actuator=actuator))
    assert np.all(run.finite)
    for name in ("acc", "pitch_acc", "roll_acc", "swsc_fl", "dtlc_rr", "force_fl",
                 "acc_measured_rl", "travel_measured_fr"):
        i = run.outputs.index(name)
        ratios = run.rms[:, i] / exact[name]
        se = ratios.std(ddof=1) / np.sqrt(len(ratios))
        assert abs(ratios.mean() - 1) < 4 * se, (name, ratios.mean(), se)
        # what the stationary start drew from is the same exact RMS
        np.testing.assert_allclose(run.exact_rms[:, i], exact[name], rtol=1e-9)


def test_d_a_very_fast_lag_is_the_ideal_actuator():
    """(d) A 1e5 Hz lag: every RMS within tau / dt = 1.6e-3 of the ideal actuator's."""
    road = RandomRoad("C", 80.0)
    law = sensor_law(CAR)
    ideal = stationary_rms(body_closed_loop(CAR, road, law=law))
    fast = stationary_rms(body_closed_loop(CAR, road, law=law,
                                           actuator=Actuator(bandwidth_hz=1e5)))
    slow = stationary_rms(body_closed_loop(CAR, road, law=law,
                                           actuator=Actuator(bandwidth_hz=5.0)))
    bound = 1 / (2 * math.pi * 1e5 * DT)
    for name, value in ideal.items():
        assert fast[name] == pytest.approx(value, rel=bound), name
    assert abs(slow["force_fl"] / ideal["force_fl"] - 1) > 0.05


@pytest.mark.parametrize("instant", ["continuous", "samples"])
def test_e_noise_adds_its_variance_to_what_the_sensors_read(instant):
    """(e) Under a law that reads no sensor, each sensor's noise adds exactly its variance
    (the density over the bandwidth) to the measured signal, over all time and at the
    samples, and nothing to anything else; under a sensor law it reaches the car."""
    road = RandomRoad("C", 80.0)
    noise = SensorNoise.of(travel_noise=2e-4, acc_noise=0.05)
    gain = body_lqr_design(CAR, {"swsc": 2.0, "dtlc": 1.0, "acc_corners": 5.0,
                                 "force": 1e-6}).gain
    clean = stationary_rms(body_closed_loop(CAR, road, gain=gain), instant)
    noisy = stationary_rms(body_closed_loop(CAR, road, gain=gain, noise=noise), instant)
    travel, acc = noise.std
    for name in clean:
        extra = travel if name.startswith("travel_measured") else (
            acc if name.startswith("acc_measured") else 0.0)
        assert noisy[name] ** 2 == pytest.approx(clean[name] ** 2 + extra**2, rel=1e-9), name
    law = sensor_law(CAR)
    a = stationary_rms(body_closed_loop(CAR, road, law=law), instant)
    loud = SensorNoise.of(travel_noise=5e-3, acc_noise=1.0)
    b = stationary_rms(body_closed_loop(CAR, road, law=law, noise=loud), instant)
    assert b["force_fl"] > 1.01 * a["force_fl"] and b["acc"] > a["acc"]


def test_f_comfort_is_the_wk_filter_of_the_heave():
    """(f) ``acc_weighted`` is the quarter car's Wk filter applied to the body's ``acc``
    series (heave at the CG), from rest; VDV and aw follow."""
    r = simulate(make_controller("lqr", PAPER_VEHICLE), RandomRoad("C", 90.0), car=CAR,
                 duration=4.0, samples=2, seed=8, ranges=None, start="rest", comfort=True)
    want = wk_filter(r.signals["acc"], DT)
    np.testing.assert_allclose(r.signals["acc_weighted"], want, rtol=0,
                               atol=1e-9 * np.max(np.abs(want)))
    comfort = r.comfort()
    np.testing.assert_allclose(comfort.vdv, (np.sum(want**4, axis=1) * DT) ** 0.25,
                               rtol=1e-9)
    np.testing.assert_allclose(r.rms_samples["acc_weighted"],
                               np.sqrt(np.mean(want**2, axis=1)), rtol=1e-9)
    # the filter only listens: the other outputs are those of the run without it
    plain = simulate(make_controller("lqr", PAPER_VEHICLE), RandomRoad("C", 90.0), car=CAR,
                     duration=4.0, samples=2, seed=8, ranges=None, start="rest")
    for name in plain.rms:
        np.testing.assert_allclose(r.rms[name], plain.rms[name], rtol=1e-12, atol=1e-300)


def test_g_a_decoupled_half_car_is_two_quarter_cars_under_a_sensor_law():
    """(g) iy = ms a b decouples the axles: with a sensor law per axle, noise on every
    sensor and a lag, each axle is the quarter car of its share of the body under the same
    law through ``closedloop.closed_loop``, over all time and at the samples, to 1e-9 (the
    two Lyapunov solvers agree to about 1e-10)."""
    ms, a, b = 610.0, 1.15, 1.55
    car = HalfCar(ms=ms, iy=ms * a * b, a=a, b=b, mu=(36.0, 44.0), ks=(31000.0, 27000.0),
                  cs=(1250.0, 1100.0), kt=(205000.0, 195000.0), ct=(0.0, 20.0))
    road = RandomRoad("C", 97.2)  # 2.7 m at 27 m/s: 100 steps, no interpolation
    assert WheelbaseDelay.of(car.wheelbase, road.speed, DT).fraction == 0.0
    noise = SensorNoise()
    actuator = Actuator(bandwidth_hz=20.0)
    law = sensor_law(car)
    loop = body_closed_loop(car, road, law=law, noise=noise, actuator=actuator)
    half = {instant: stationary_rms(loop, instant) for instant in ("continuous", "samples")}
    quarter_law = DiscreteLaw([[LEAK]], [[0.0, DT]], [[-SKY]], [[-SPRING, -MASS]], "sensors",
                              DT)
    for i, (corner, share) in enumerate((("f", b / (a + b)), ("r", a / (a + b)))):
        quarter = QuarterCar(ms=ms * share, mu=car.mu[i], ks=car.ks[i], cs=car.cs[i],
                             kt=car.kt[i], ct=car.ct[i])
        q = closed_loop(VehicleBatch(quarter, [quarter.ms], [quarter.mu]), quarter_law, road,
                        noise, DT, actuator)
        continuous, samples = q.output_covariance(q.stationary_covariance())
        for instant, cov in (("continuous", continuous), ("samples", samples)):
            rms = dict(zip(q.outputs, np.sqrt(np.diagonal(cov[0]))))
            for signal, mine in (("swsc", "swsc"), ("dtlc", "dtlc"), ("acc", "acc"),
                                 ("force", "force"), ("travel_measured", "travel_measured"),
                                 ("acc_measured", "acc_measured")):
                got = half[instant][f"{mine}_{corner}"]
                assert got == pytest.approx(rms[signal], rel=1e-9), (instant, signal)


def test_the_sensor_set_and_the_measured_outputs():
    assert sensor_signals(HALF) == ("travel_measured_f", "travel_measured_r",
                                    "acc_measured_f", "acc_measured_r")
    # a law that reads the RR accelerometer gets one
    reads = ("travel_measured_fl", "acc_measured_rr")
    law = DiscreteLaw([], np.zeros((0, 2)), np.zeros((4, 0)), np.zeros((4, 2)), "sensors",
                      DT, reads=reads)
    loop = body_closed_loop(CAR, RandomRoad("C", 60.0), law=law, noise=SensorNoise())
    assert "acc_measured_rr" in loop.outputs and "acc_measured_rl" in loop.outputs
    assert loop.states["noise"].stop - loop.states["noise"].start == 8
    passive = body_closed_loop(CAR, RandomRoad("C", 60.0))
    assert "acc_measured_rr" not in passive.outputs
    assert passive.outputs[-4:] == corner_signals("road_height", "full")


def test_simulate_runs_noise_lag_and_comfort_on_the_whole_car():
    r = simulate(make_controller("lqr", PAPER_VEHICLE), RandomRoad("C", 80.0), car=HALF,
                 duration=2.0, samples=3, seed=2, actuator=Actuator(bandwidth_hz=30.0),
                 comfort=True, record="stats")
    assert r.instant == "continuous" and (r.status == "ok").all()
    assert r.exact_rms is not None and "acc_weighted" in r.rms
    assert r.settings["law"] is not None and r.vdv.shape == (3,)
    at = simulate(make_controller("lqr", PAPER_VEHICLE), RandomRoad("C", 80.0), car=HALF,
                  duration=2.0, samples=3, seed=2, actuator=Actuator(bandwidth_hz=30.0),
                  comfort=True, record="stats", instant="samples")
    np.testing.assert_array_equal(at.rms["acc"], r.rms_samples["acc"])


@pytest.mark.parametrize("change, argument, match", [
    (dict(law="lqr"), "law", "law must be a DiscreteLaw"),
    (dict(law=DiscreteLaw([], np.zeros((0, 2)), np.zeros((1, 0)), [[0.0, 0.0]], "sensors",
                          DT)), "law", "quarter car's"),
    (dict(law=DiscreteLaw([], np.zeros((0, 1)), np.zeros((2, 0)), np.zeros((2, 1)),
                          "sensors", DT, reads=("travel_measured_fl",))), "law",
     "2 forces; the full car has 4"),
    (dict(law=sensor_law(CAR, dt=2e-3)), "dt", "the law runs at dt = 0.002"),
    (dict(law=DiscreteLaw([], np.zeros((0, 1)), np.zeros((4, 0)), np.zeros((4, 1)),
                          "sensors", DT, reads=("acc_measured_x",))), "reads",
     "'acc_measured_x' is no sensor of the full car"),
    (dict(law=DiscreteLaw([], np.zeros((0, 2)), np.zeros((4, 0)), np.zeros((4, 2)),
                          "state", DT, reads=("sprung_velocity", "pitch_rate"))), "reads",
     "reads its states"),
    (dict(law=sensor_law(CAR), gain=np.zeros((4, 15))), "gain", "a law or a gain"),
    (dict(actuator=Actuator(force_limit=1000.0)), "force_limit", "no force limit"),
    (dict(actuator=Actuator(rate_limit=1e5)), "rate_limit", "no rate limit"),
    (dict(noise=0.1), "noise", "noise must be a SensorNoise"),
    (dict(comfort="yes"), "comfort", "comfort must be True or False"),
    (dict(comfort=True, dt=4e-3), "dt", "2.5 ms"),
])
def test_bad_laws_and_options_name_their_argument(change, argument, match):
    with pytest.raises(SuspensionError, match=match) as info:
        body_closed_loop(CAR, RandomRoad("C", 60.0), **change)
    assert info.value.argument == argument


def test_state_law_checks_the_gain():
    with pytest.raises(SuspensionError, match="Incompatible dimensions of gain") as info:
        state_law(CAR, np.zeros((4, 14)), DT)
    assert info.value.argument == "gain"
    assert NO_NOISE.active is False
