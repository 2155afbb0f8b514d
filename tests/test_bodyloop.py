"""The whole car's loop: the wheelbase delay, tracks, exact statistics against simulations,
the wheelbase filter, and the half car that is two quarter cars."""

import numpy as np
import pytest

from suspensim import QuarterCar, SuspensionError
from suspensim.actuator import Actuator
from suspensim.analysis import stationary_stats
from suspensim.bodies import FullCar, HalfCar
from suspensim.bodyloop import (WheelbaseDelay, body_closed_loop, continuous_response,
                                simulate_samples, stationary_rms)
from suspensim.controllers import FullStateLQR, make_controller
from suspensim.controllers.body_lqr import body_lqr_design
from suspensim.roads import RandomRoad
from suspensim.sensors import NO_NOISE, SensorNoise
from suspensim.vehicle import PAPER_VEHICLE

FULL_WEIGHTS = {"swsc": 2.0, "dtlc": 1.0, "acc_corners": 5.0, "force": 1e-6}


def test_delay_is_whole_steps_when_it_can_be():
    assert WheelbaseDelay.of(2.7, 27.0, 1e-3) == WheelbaseDelay(100, 0.0)
    d = WheelbaseDelay.of(2.7, 25.0, 1e-3)
    assert d.steps == 108 and d.fraction == pytest.approx(0.0, abs=1e-9)
    d = WheelbaseDelay.of(2.5, 20.0, 1e-3 / 0.3)  # 37.5 steps
    assert (d.steps, d.fraction) == (37, pytest.approx(0.5))
    np.testing.assert_allclose(d.weights[-2:], [0.5, 0.5])
    with pytest.raises(SuspensionError, match="speed must be > 0"):
        WheelbaseDelay.of(2.7, 0.0, 1e-3)


@pytest.mark.parametrize("speed_kmh", [97.2, 80.0], ids=["whole-steps", "fractional"])
def test_the_loops_rear_road_is_the_front_road_delayed(speed_kmh):
    """The Lyapunov covariance of front and rear road heights is the AR(1) road's
    autocovariance at the wheelbase delay: var phi^n, or the interpolated one."""
    car = HalfCar()
    road = RandomRoad("C", speed_kmh)
    dt = 1e-3
    loop = body_closed_loop(car, road, dt=dt)
    S = loop.stationary_covariance()[0]
    H = loop.H[0]
    f, r = loop.output_index("road_height_f"), loop.output_index("road_height_r")
    cov = H[[f, r]] @ S @ H[[f, r]].T
    phi, sigma = road.ar1(dt)
    var = sigma**2 / (1 - phi**2)
    d = WheelbaseDelay.of(car.wheelbase, road.speed, dt)
    lag = (1 - d.fraction) * phi**d.steps + d.fraction * phi ** (d.steps + 1)
    assert cov[0, 0] == pytest.approx(var, rel=1e-9)
    assert cov[0, 1] == pytest.approx(var * lag, rel=1e-9)
    # and the simulation's rear road is the front's, sample for sample
    y = simulate_samples(car, road, steps=2000, seed=4, dt=dt)
    if d.fraction == 0:
        np.testing.assert_allclose(y["road_height_r"][d.steps:], y["road_height_f"][:-d.steps],
                                   rtol=0, atol=1e-15)


def _batch_means_bound(x: np.ndarray, batches: int = 50) -> tuple[float, float]:
    """The mean square of ``x`` and five standard errors of it from batch means."""
    means = (x[: len(x) // batches * batches] ** 2).reshape(batches, -1).mean(axis=1)
    return float(np.mean(x**2)), 5 * float(np.std(means, ddof=1) / np.sqrt(batches))


@pytest.mark.parametrize("car, design", [
    (HalfCar(), None),
    (FullCar(track=(1.6, 1.5), anti_roll_front=15000.0), FULL_WEIGHTS),
], ids=["half-passive", "full-lqr"])
def test_exact_statistics_against_a_long_simulation(car, design):
    road = RandomRoad("C", 90.0)
    gain = None if design is None else body_lqr_design(car, design).gain
    exact = stationary_rms(body_closed_loop(car, road, dt=2e-3, gain=gain), "samples")
    y = simulate_samples(car, road, steps=200_000, seed=11, dt=2e-3, gain=gain, warmup=2000)
    checked = 0
    for name, rms in exact.items():
        if name.startswith("force") and gain is None:
            assert np.all(y[name] == 0)
            continue
        mean_square, bound = _batch_means_bound(y[name])
        assert abs(mean_square - rms**2) <= bound, (name, mean_square, rms**2, bound)
        checked += 1
    assert checked >= 12


def test_identical_tracks_never_roll():
    car = FullCar(a=1.1, b=1.6, mu=(35, 35, 42, 42), anti_roll_rear=6000.0)
    road = RandomRoad("D", 70.0)
    gain = body_lqr_design(car, FULL_WEIGHTS).gain
    for g in (None, gain):
        loop = body_closed_loop(car, road, gain=g, tracks="identical")
        apart = stationary_rms(body_closed_loop(car, road, gain=g))
        assert apart["roll_acc"] > 0.1 * apart["pitch_acc"]
        # the roll's variance is round-off (1e-11 of the pitch's: the products of the
        # mirrored corners are summed in different orders), its RMS 1e-5 of the pitch's
        for instant in ("continuous", "samples"):
            same = stationary_rms(loop, instant)
            assert same["roll_acc"] <= 1e-5 * same["pitch_acc"]
            assert same["swsc_fl"] == pytest.approx(same["swsc_fr"], rel=1e-9)
    y = simulate_samples(car, road, steps=5000, seed=2, tracks="identical")
    assert np.max(np.abs(y["roll_acc"])) <= 1e-9 * np.max(np.abs(y["pitch_acc"]))


def test_wheelbase_filter_of_a_symmetric_half_car():
    """a = b, equal axles: no heave at f = V / (2 (a + b)), no pitch at f = V / (a + b)."""
    car = HalfCar(ms=620.0, iy=950.0, a=1.35, b=1.35, mu=38.0, ks=29000.0, cs=1300.0)
    speed = 20.0
    f_heave, f_pitch = speed / (2 * car.wheelbase), speed / car.wheelbase
    grid = np.array([f_heave, f_pitch, 1.3 * f_heave])
    r = continuous_response(car, speed, grid)
    assert abs(r["acc"][0]) <= 1e-12 * abs(r["acc"][2])
    assert abs(r["pitch_acc"][1]) <= 1e-12 * abs(r["pitch_acc"][2])
    assert abs(r["acc"][1]) > 0.1 and abs(r["pitch_acc"][0]) > 0.1
    # the same with LQR acting: the filter is the road's, whatever the law
    gain = body_lqr_design(car, {"swsc": 2, "dtlc": 1, "acc_corners": 5, "force": 0}).gain
    r = continuous_response(car, speed, grid, gain=gain)
    assert abs(r["acc"][0]) <= 1e-10 * abs(r["acc"][2])
    assert abs(r["pitch_acc"][1]) <= 1e-10 * abs(r["pitch_acc"][2])


@pytest.mark.parametrize("name", ["passive", "lqr"])
def test_decoupled_half_car_is_two_quarter_cars(name):
    """iy = ms a b puts the body's mass at the axles: each axle is a quarter car of
    ms b / (a + b) (front) or ms a / (a + b) (rear), the quarter car's path's numbers."""
    ms, a, b = 610.0, 1.15, 1.55
    car = HalfCar(ms=ms, iy=ms * a * b, a=a, b=b, mu=(36.0, 44.0), ks=(31000.0, 27000.0),
                  cs=(1250.0, 1100.0), kt=(205000.0, 195000.0), ct=(0.0, 0.0))
    road = RandomRoad("C", 60.0)
    gain = None
    if name == "lqr":
        gain = body_lqr_design(car, {"swsc": 2, "dtlc": 1, "acc_corners": 5, "force": 0}).gain
    loop = body_closed_loop(car, road, gain=gain)
    for instant in ("continuous", "samples"):
        half = stationary_rms(loop, instant)
        for i, (corner, share) in enumerate((("f", b / (a + b)), ("r", a / (a + b)))):
            quarter = QuarterCar(ms=ms * share, mu=car.mu[i], ks=car.ks[i], cs=car.cs[i],
                                 kt=car.kt[i], ct=car.ct[i])
            law = (make_controller("passive", quarter) if name == "passive"
                   else FullStateLQR.designed(quarter, weights=(2, 1, 5, 0)))
            want = stationary_stats(law, road, car=quarter, noise=NO_NOISE, instant=instant)
            for signal in ("swsc", "dtlc", "acc", "force"):
                got = half[f"{signal}_{corner}"]
                assert got == pytest.approx(float(want.rms[signal][0]), rel=1e-8,
                                            abs=1e-12), (instant, signal)


def test_bad_lqr_weights_and_loops():
    with pytest.raises(SuspensionError, match="'pitch' is no output of the full car"):
        body_lqr_design(FullCar(), {"pitch": 1.0})
    with pytest.raises(SuspensionError, match="R = D' W D singular"):
        body_lqr_design(FullCar(), {"swsc": 1.0, "acc_corners": 1.0})
    with pytest.raises(SuspensionError, match=r"weights\[swsc\] must be >= 0"):
        body_lqr_design(HalfCar(), {"swsc": -1.0})
    with pytest.raises(SuspensionError,
                       match="tracks must be one of independent, identical, coherent"):
        body_closed_loop(FullCar(), RandomRoad(), tracks="braided")
    with pytest.raises(SuspensionError, match="vehicle must be a HalfCar or FullCar"):
        body_closed_loop(QuarterCar(), RandomRoad())
    with pytest.raises(SuspensionError, match=r"Incompatible dimensions of gain"):
        body_closed_loop(HalfCar(), RandomRoad(), gain=np.zeros((4, 15)))


@pytest.mark.parametrize("options", [{}, {"comfort": True},
                                     {"actuator": Actuator(bandwidth_hz=20.0)}])
def test_a_batch_of_cars_has_each_cars_own_loop(options):
    """``body_closed_loops`` builds a Monte Carlo's cars at once; each car's rows are the
    ones ``body_closed_loop`` gives it alone (to rounding: the batch's products)."""
    from suspensim import bodysim
    from suspensim.bodyloop import body_closed_loops

    car = FullCar()
    law = bodysim.body_law(make_controller("fslqr", PAPER_VEHICLE), car, 1e-3)
    cars = bodysim.body_cars(car, bodysim.body_ranges(None), 5, range(6))
    road = RandomRoad("C", 90.0)
    batch = body_closed_loops(cars, road, law=law, noise=SensorNoise(), **options)
    for b, c in enumerate(cars):
        one = body_closed_loop(c, road, law=law, noise=SensorNoise(), **options)
        pairs = [(batch.F, one.F), (batch.G, one.G), (batch.H, one.H), (batch.J, one.J),
                 (batch.hold.P, one.hold.P), (batch.hold.M, one.hold.M),
                 (batch.hold.C, one.hold.C), (batch.staged.F, one.staged.F),
                 (batch.staged.G, one.staged.G), (batch.command, one.command)]
        for x, y in pairs:
            np.testing.assert_allclose(x[b], y[0], rtol=0, atol=1e-13 * np.abs(y).max())
        assert batch.states == one.states and batch.outputs == one.outputs


def test_a_batch_of_cars_shares_one_geometry():
    from suspensim.bodyloop import body_closed_loops

    with pytest.raises(SuspensionError, match="share a model, a wheelbase and a track") as e:
        body_closed_loops([FullCar(), FullCar(a=1.0)], RandomRoad("C", 90.0))
    assert e.value.argument == "cars"
    with pytest.raises(SuspensionError, match="at least one car"):
        body_closed_loops([], RandomRoad("C", 90.0))
