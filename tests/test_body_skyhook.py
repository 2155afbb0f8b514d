"""Sky-hook at every corner: a decoupled half car is two quarter cars, the rigid body fixes
the fourth corner, and the ideal law damps the body."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from suspensim import QuarterCar, RandomRoad
from suspensim._checks import SuspensionError
from suspensim.bodies import FullCar, HalfCar, state_space
from suspensim.bodyloop import body_closed_loop, stationary_rms
from suspensim.controllers.body_skyhook import (
    DEFAULT_ACCELEROMETERS,
    body_skyhook_law,
    check_accelerometers,
    corner_quarter_cars,
    corner_skyhook_c_sky,
    rigid_body_interpolation,
)
from suspensim.controllers.skyhook import Skyhook
from suspensim.realtime import RealTimeController
from suspensim.signals import corner_signals

DT = 1e-3
# a = b would do; unequal axles and masses show the split of the body by the lever rule
A, B, MS = 1.1, 1.6, 700.0
DECOUPLED = HalfCar(ms=MS, iy=MS * A * B, a=A, b=B, mu=(45.0, 60.0), ks=(21000.0, 26000.0),
                    cs=(1500.0, 1100.0), kt=(190000.0, 210000.0), ct=(0.0, 40.0))


def _zoh(A_, B_, dt):
    """``Phi, Gamma`` of a zero-order hold of every input (SciPy, not the project's)."""
    n = A_.shape[0]
    Phi, Gam, *_ = scipy.signal.cont2discrete((A_, B_, np.eye(n), np.zeros((n, B_.shape[1]))),
                                              dt, method="zoh")
    return Phi, Gam


def _run(A_, Bu, Ew, Cm, Dm, step, w, dt):
    """A sampled loop as an ECU runs it: read ``m = Cm x + Dm u[k-1]`` (the force of the
    step before still acting), apply ``u = step(m)`` over the step."""
    nu = Bu.shape[1]
    Phi, Gam = _zoh(A_, np.hstack([Bu, Ew]), dt)
    x, before = np.zeros(A_.shape[0]), np.zeros(nu)
    forces = np.empty((len(w), nu))
    for k in range(len(w)):
        u = np.atleast_1d(step(Cm @ x + Dm @ before))
        forces[k] = u
        x = Phi @ x + Gam @ np.concatenate([u, w[k]])
        before = u
    return forces


@pytest.mark.parametrize("measures", ["sensors", "state"])
def test_decoupled_half_car_under_skyhook_is_two_quarter_cars_under_the_quarter_skyhook(measures):
    """iy = ms a b: the body's mass splits onto the axles (ms b/(a+b) front, ms a/(a+b)
    rear) and the corners do not couple; each runs the quarter car's sky-hook."""
    c_sky = (3000.0, 2200.0)
    rng = np.random.default_rng(3)
    steps = 1500
    w = rng.standard_normal((steps, 2)) * 0.05  # each wheel's road velocity, m/s
    ss = state_space(DECOUPLED)
    law = body_skyhook_law(DECOUPLED, c_sky, DT, measures=measures)
    rt = RealTimeController(law, dt=DT)
    if measures == "state":
        Cm, Dm = np.eye(ss.A.shape[0]), np.zeros((ss.A.shape[0], 2))
    else:
        rows = [ss.outputs.index(n) for n in law.reads]
        Cm, Dm = ss.C[rows], ss.D[rows]

    def half_step(m):
        u = rt.step(m)
        return [u["force_f"], u["force_r"]]

    half = _run(ss.A, ss.B, ss.E, Cm, Dm, half_step, w, DT)
    masses = (MS * B / (A + B), MS * A / (A + B))
    for i, ms in enumerate(masses):
        q = QuarterCar(ms=ms, mu=DECOUPLED.mu[i], ks=DECOUPLED.ks[i], cs=DECOUPLED.cs[i],
                       kt=DECOUPLED.kt[i], ct=DECOUPLED.ct[i])
        assert corner_quarter_cars(DECOUPLED)[i].ms == pytest.approx(ms, rel=1e-12)
        m = q.matrices()
        sky = RealTimeController(Skyhook(c_sky[i], measures=measures), dt=DT)
        Cq, Dq = (np.eye(4), np.zeros((4, 1))) if measures == "state" else (m.Cs, m.Ds)
        quarter = _run(m.A, m.B, m.E, Cq, Dq, sky.step, w[:, i:i + 1], DT)
        scale = np.max(np.abs(quarter))
        assert scale > 10.0
        assert np.max(np.abs(half[:, i] - quarter[:, 0])) <= 1e-9 * scale


def test_three_accelerometers_give_the_fourth_corner_of_a_rigid_body():
    car = FullCar(track=1.6)
    P = rigid_body_interpolation(car)
    # a rigid rectangle: a_RR = a_FR + a_RL - a_FL, whatever the body's motion
    np.testing.assert_allclose(P, [[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 1, 1]], atol=1e-12)
    # unequal tracks: check on random rigid motions against the corners' geometry
    car = FullCar(track=(1.55, 1.62), a=1.0, b=1.8)
    T = car.corner_geometry
    motions = np.random.default_rng(0).standard_normal((3, 20))
    np.testing.assert_allclose(rigid_body_interpolation(car) @ T[:3] @ motions, T @ motions,
                               rtol=1e-12, atol=1e-12)
    # four accelerometers: least squares, still exact on a rigid motion
    four = rigid_body_interpolation(car, ("fl", "fr", "rl", "rr"))
    np.testing.assert_allclose(four @ T @ motions, T @ motions, atol=1e-12)


def test_sensor_skyhook_integrates_the_corner_acceleration_with_the_leak():
    car = FullCar()
    law = body_skyhook_law(car, 2000.0, DT, leak_hz=0.05)
    rt = RealTimeController(law, dt=DT)
    assert rt.measurement_names == ("acc_measured_fl", "acc_measured_fr", "acc_measured_rl")
    assert not rt.feedthrough
    body = np.array([0.3, -0.2, 0.1])  # heave m/s^2, pitch and roll rad/s^2, held
    acc = car.corner_geometry @ body
    leak = np.exp(-2 * np.pi * 0.05 * DT)
    v = np.zeros(4)
    for _ in range(5):
        u = rt.step(dict(zip(rt.measurement_names, acc[:3])))
        np.testing.assert_allclose([u[n] for n in rt.force_names], -2000.0 * v, atol=1e-12)
        v = leak * v + DT * acc


def test_ideal_skyhook_on_the_full_car_damps_the_body():
    car = FullCar()
    road = RandomRoad("C", 72.0)
    passive = stationary_rms(body_closed_loop(car, road, dt=DT))
    law = body_skyhook_law(car, corner_skyhook_c_sky(car, measures="state"), DT,
                           measures="state")
    sky = stationary_rms(body_closed_loop(car, road, dt=DT, gain=-law.Dc))
    for name in ("acc", "pitch_acc", "roll_acc", *corner_signals("acc", "full")):
        assert sky[name] < 0.8 * passive[name], name


def test_corner_c_sky_is_the_quarter_design_of_each_corner():
    car = HalfCar(ms=500.0, mu=(30.0, 45.0))
    c = corner_skyhook_c_sky(car, measures="state")
    assert len(c) == 2 and c[0] != c[1]
    assert c[1] == pytest.approx(Skyhook.designed(corner_quarter_cars(car)[1],
                                                  measures="state").c_sky, rel=1e-12)


def test_defaults_and_bad_input():
    assert check_accelerometers(FullCar()) == DEFAULT_ACCELEROMETERS["full"] == ("fl", "fr", "rl")
    assert check_accelerometers(HalfCar()) == ("f", "r")
    assert check_accelerometers(FullCar(), ["RL", "fl", "fr"]) == ("fl", "fr", "rl")
    with pytest.raises(SuspensionError, match="accelerometers must be distinct corners of the "
                       "full car") as e:
        check_accelerometers(FullCar(), ["fl", "fl", "rr"])
    assert e.value.argument == "accelerometers"
    with pytest.raises(SuspensionError, match="accelerometers must be distinct corners"):
        check_accelerometers(FullCar(), ["f", "r"])
    with pytest.raises(SuspensionError, match="do not fix the body's heave, pitch, roll: the "
                       "full car needs 3 corners that are not on one line"):
        check_accelerometers(FullCar(), ["fl", "rl"])
    with pytest.raises(SuspensionError, match="half car needs 2"):
        check_accelerometers(HalfCar(), ["f"])
    with pytest.raises(SuspensionError, match=r"c_sky must be one number or 4 \(FL, FR, RL, "
                       r"RR\); got 2") as e:
        body_skyhook_law(FullCar(), [1.0, 2.0], DT)
    assert e.value.argument == "c_sky"
    with pytest.raises(SuspensionError, match="c_sky must be finite"):
        body_skyhook_law(HalfCar(), float("nan"), DT)
    with pytest.raises(SuspensionError, match="measures must be one of"):
        body_skyhook_law(HalfCar(), 1.0, DT, measures="gps")
    with pytest.raises(SuspensionError, match="leak_hz must be > 0"):
        body_skyhook_law(HalfCar(), 1.0, DT, leak_hz=0.0)
    with pytest.raises(SuspensionError, match="vehicle must be a HalfCar or FullCar"):
        body_skyhook_law(QuarterCar(), 1.0, DT)
