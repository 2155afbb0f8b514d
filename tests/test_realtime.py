"""The real-time law (reset/step/output) and software in the loop agree with the simulator."""

import numpy as np
import pytest

from suspensim import (
    FSLQR,
    NO_NOISE,
    OUTPUTS,
    PAPER_VEHICLE,
    PID,
    Bump,
    FullStateLQR,
    Passive,
    RandomRoad,
    SuspensionError,
    simulate,
)
from suspensim.realtime import RealTimeController, drive

CAR = PAPER_VEHICLE
SENSOR_LAWS = {
    "fslqr": FSLQR.designed(CAR),
    "pid": PID(),
    "pid_feedthrough": PID(kp=150.0, ki=60_000.0, kd=1.0),
    "passive": Passive(),
}
ROADS = {"random": RandomRoad("C", 35.0), "bump": Bump()}


def _rel(a, b):
    scale = np.max(np.abs(b))
    return float(np.max(np.abs(a - b)) / scale) if scale > 0 else float(np.max(np.abs(a)))


@pytest.fixture(scope="module", params=sorted(SENSOR_LAWS))
def recorded(request):
    ctrl = SENSOR_LAWS[request.param]
    res = simulate(ctrl, ROADS["random"], duration=1.0, samples=2, seed=7, start="rest")
    return ctrl, res


def test_replaying_the_recorded_sensor_trace_gives_the_simulated_force(recorded):
    ctrl, res = recorded
    rt = RealTimeController(ctrl, dt=1e-3)
    for car in range(2):
        rt.reset()
        trace = np.column_stack([res.signals["travel_measured"][car],
                                 res.signals["acc_measured"][car]])
        force = rt.run(trace)
        assert _rel(force, res.signals["force"][car]) <= 1e-12


def test_fslqr_step_is_eq22_written_from_the_gain():
    ctrl = SENSOR_LAWS["fslqr"]
    k1, _, k3, _ = ctrl.gain
    rng = np.random.default_rng(1)
    rt = RealTimeController(ctrl)
    u = 0.0
    for travel, acc in rng.normal(size=(200, 2)) * (0.01, 1.0):
        assert rt.step([travel, acc]) == pytest.approx(u, rel=1e-13, abs=1e-9)
        # eq. 22, by hand: u[k+1] = -((K1 - K3 ks/cs) x1 + K3 (u/cs - ms acc/cs))
        u = -((k1 - k3 * CAR.ks / CAR.cs) * travel + k3 * (u / CAR.cs - CAR.ms * acc / CAR.cs))


@pytest.mark.parametrize("road", sorted(ROADS))
@pytest.mark.parametrize("name", ["fslqr", "pid", "passive", "lqr"])
def test_real_time_law_driving_the_car_reproduces_the_simulator(name, road):
    ctrl = FullStateLQR.designed(CAR) if name == "lqr" else SENSOR_LAWS[name]
    res = simulate(ctrl, ROADS[road], duration=1.0, samples=2, seed=11, start="rest")
    rt = RealTimeController(ctrl)
    out = drive(rt.step, ROADS[road], output=rt.output if rt.measures == "sensors" else None,
                measures=rt.measures, duration=1.0, seed=11, vehicle=1)
    for key in OUTPUTS:
        assert _rel(out[key], res.signals[key][1]) <= 1e-12, key
    rms = np.sqrt(np.mean(out["acc"] ** 2))
    assert rms == pytest.approx(res.rms_samples["acc"][1], rel=1e-12)


def test_feedthrough_law_reads_the_sample_before_the_force_steps_like_the_simulator():
    # the accelerometer is read at kT-, with the force of step k-1 still acting: by hand,
    # acc[k] = acc0[k] + u[k-1] / ms, then u[k] = Cc c + Dc [travel, acc] (no loop to solve)
    ctrl = SENSOR_LAWS["pid_feedthrough"]
    res = simulate(ctrl, ROADS["bump"], duration=0.5, samples=1, noise=NO_NOISE, ranges=None)
    rt = RealTimeController(ctrl)
    assert rt.feedthrough
    law = rt.law
    force = res.signals["force"][0]
    before = np.r_[0.0, force[:-1]]
    acc_without_u = res.signals["acc"][0] - force / CAR.ms
    np.testing.assert_allclose(res.signals["acc_measured"][0], acc_without_u + before / CAR.ms,
                               rtol=0, atol=1e-9 * np.max(np.abs(res.signals["acc"][0])))
    for k in range(500):
        m = np.array([res.signals["travel_measured"][0][k], acc_without_u[k] + before[k] / CAR.ms])
        u = float((law.Cc @ rt.state)[0] + law.Dc[0] @ m)
        assert rt.step(m) == pytest.approx(u, rel=1e-12, abs=1e-9)
        assert u == pytest.approx(force[k], rel=1e-9, abs=1e-6)
    # and it drives the simulated car, no output() needed
    out = drive(RealTimeController(ctrl).step, ROADS["random"], duration=1.0, seed=11,
                vehicle=1)
    sim = simulate(ctrl, ROADS["random"], duration=1.0, samples=2, seed=11, start="rest")
    for key in OUTPUTS:
        assert _rel(out[key], sim.signals[key][1]) <= 1e-12, key


def test_reset_restarts_and_output_is_the_force_before_the_samples():
    rt = RealTimeController(SENSOR_LAWS["fslqr"])
    first = [rt.step([0.01 * i, -0.3 * i]) for i in range(5)]
    before = rt.output()
    assert rt.step([0.2, 1.0]) == before
    rt.reset()
    assert rt.output() == 0.0
    assert np.all(rt.state == 0.0)
    assert [rt.step([0.01 * i, -0.3 * i]) for i in range(5)] == first


def test_output_refuses_a_law_with_feedthrough():
    rt = RealTimeController(SENSOR_LAWS["pid_feedthrough"])
    with pytest.raises(SuspensionError, match="feed-through"):
        rt.output()


def test_full_state_lqr_reads_the_four_states():
    ctrl = FullStateLQR.designed(CAR)
    rt = RealTimeController(ctrl)
    x = np.array([0.01, -0.002, 0.3, -0.5])
    assert rt.measurement_names[1] == "tyre_deflection"
    assert rt.step(x) == pytest.approx(-ctrl.gain @ x, rel=1e-14)


@pytest.mark.parametrize("bad, match", [
    ([0.1], r"Incompatible dimensions of measurements; expected \(2,\), found \(1,\)"),
    ([0.1, float("nan")], "measurements must be finite"),
    (["a", "b"], "measurements must be 2 numbers"),
])
def test_bad_measurements_are_refused(bad, match):
    rt = RealTimeController(SENSOR_LAWS["fslqr"])
    with pytest.raises(SuspensionError, match=match):
        rt.step(bad)


def test_bad_construction_is_refused():
    with pytest.raises(SuspensionError, match="controller must be a Controller or a DiscreteLaw"):
        RealTimeController("fslqr")
    with pytest.raises(SuspensionError, match="dt must be within"):
        RealTimeController(Passive(), dt=-1)
    law = Passive().law(1e-3)
    with pytest.raises(SuspensionError, match="dt must equal the law's sample time 0.001"):
        RealTimeController(law, dt=2e-3)
    with pytest.raises(SuspensionError,
                       match=r"Incompatible dimensions of trace; expected \(T, 2\)"):
        RealTimeController(law).run(np.zeros((3, 4)))


def test_drive_refuses_what_it_cannot_run():
    fs = RealTimeController(SENSOR_LAWS["fslqr"])
    with pytest.raises(SuspensionError, match=r"output\(\) must be the force that step\(\)"):
        # output() of one law, step() of another: their forces disagree
        drive(lambda m: fs.step(m) + 1.0, Bump(), output=fs.output, duration=0.1)
    with pytest.raises(SuspensionError, match="duration must be a whole number of time steps"):
        drive(fs.step, Bump(), output=fs.output, duration=0.0105)
    with pytest.raises(SuspensionError, match="measures must be one of sensors, state; got 'x'"):
        drive(fs.step, Bump(), output=fs.output, measures="x")


# --- a half or a full car's law: every read by name, a force per corner ----------------

def _body_law(rng, reads, corners=4, states=3):
    """A stable random law with feed-through, reading ``reads``."""
    from suspensim.law import DiscreteLaw

    Ac = 0.5 * np.linalg.qr(rng.standard_normal((states, states)))[0]
    return DiscreteLaw(Ac, rng.standard_normal((states, len(reads))),
                       rng.standard_normal((corners, states)),
                       rng.standard_normal((corners, len(reads))), "sensors", 1e-3,
                       reads=reads)


FULL_READS = ("travel_measured_fl", "travel_measured_fr", "travel_measured_rl",
              "travel_measured_rr", "acc_measured_fl", "acc_measured_fr", "acc_measured_rl")


def test_a_whole_car_law_steps_as_scipy_dlsim_runs_it_and_names_its_forces():
    import scipy.signal

    rng = np.random.default_rng(4)
    law = _body_law(rng, FULL_READS)
    trace = rng.standard_normal((200, len(FULL_READS)))
    _, expected, _ = scipy.signal.dlsim((law.Ac, law.Bc, law.Cc, law.Dc, law.dt), trace)
    rt = RealTimeController(law)
    assert rt.whole_car and rt.feedthrough
    assert rt.measurement_names == FULL_READS
    assert rt.force_names == ("force_fl", "force_fr", "force_rl", "force_rr")
    by_array = rt.run(trace)
    assert list(by_array) == list(rt.force_names)
    np.testing.assert_allclose(np.column_stack(list(by_array.values())), expected,
                               rtol=1e-12, atol=1e-12)
    rt.reset()
    # by name, in any order of the mapping; step by step as run does
    named = {n: trace[:, i] for i, n in reversed(list(enumerate(FULL_READS)))}
    np.testing.assert_array_equal(np.column_stack(list(rt.run(named).values())),
                                  np.column_stack(list(by_array.values())))
    rt.reset()
    for k in range(5):
        u = rt.step({n: trace[k, i] for i, n in enumerate(FULL_READS)})
        assert list(u) == list(rt.force_names)
        np.testing.assert_allclose(list(u.values()), expected[k], rtol=1e-12, atol=1e-12)


def test_a_whole_car_state_law_is_minus_the_lqr_gain_on_the_named_states():
    from suspensim.bodies import HalfCar
    from suspensim.controllers.body_lqr import body_lqr_design
    from suspensim.law import DiscreteLaw
    from suspensim.signals import model_states

    car = HalfCar()
    gain = body_lqr_design(car).gain
    reads = model_states("half")
    law = DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 8)), np.zeros((2, 0)), -gain, "state",
                      1e-3, reads=reads)
    rt = RealTimeController(law)
    x = np.random.default_rng(1).standard_normal(8)
    u = rt.step(dict(zip(reads, x)))
    np.testing.assert_allclose([u["force_f"], u["force_r"]], -gain @ x, rtol=1e-12)
    assert rt.feedthrough
    with pytest.raises(SuspensionError, match="has feed-through"):
        rt.output()


def test_a_whole_car_law_without_feedthrough_gives_its_force_before_the_samples():
    from suspensim.bodies import FullCar
    from suspensim.controllers.body_skyhook import body_skyhook_law

    rt = RealTimeController(body_skyhook_law(FullCar(), 2500.0, 1e-3))
    trace = np.random.default_rng(2).standard_normal((30, 3))
    for row in trace:
        promised = rt.output()
        assert rt.step(row) == promised


@pytest.mark.parametrize("bad, match", [
    ({"acc_measured_fl": 0.0}, ("measurements must name every signal the law reads "
     r"\(travel_measured_fl, .*\); missing travel_measured_fl, .*acc_measured_rl$")),
    ({**dict.fromkeys(FULL_READS, 0.0), "acc_measured_rr": 1.0},
     "measurements must name every signal .*; unknown acc_measured_rr$"),
    ([0.0] * 4, r"Incompatible dimensions of measurements; expected \(7,\), found \(4,\)"),
    ({**dict.fromkeys(FULL_READS, 0.0), "acc_measured_fl": float("inf")},
     "measurements must be finite"),
    (["a"] * 7, "measurements must be 7 numbers"),
])
def test_bad_whole_car_measurements_are_refused(bad, match):
    rt = RealTimeController(_body_law(np.random.default_rng(0), FULL_READS))
    with pytest.raises(SuspensionError, match=match) as e:
        rt.step(bad)
    assert e.value.argument == "measurements"


def test_a_whole_car_law_that_fits_no_car_is_refused():
    from suspensim.law import DiscreteLaw

    rng = np.random.default_rng(0)
    with pytest.raises(SuspensionError, match="one force per corner .* this one commands 3"):
        RealTimeController(_body_law(rng, FULL_READS, corners=3))
    with pytest.raises(SuspensionError, match="reads acc_measured_fl, no signal of the half car"):
        RealTimeController(_body_law(rng, ("travel_measured_f", "acc_measured_fl"), corners=2))
    with pytest.raises(SuspensionError, match="a half car's state law must read every state"):
        RealTimeController(DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((2, 0)),
                                       np.zeros((2, 2)), "state", 1e-3,
                                       reads=("suspension_travel_f", "suspension_travel_r")))
    rt = RealTimeController(_body_law(rng, FULL_READS))
    with pytest.raises(SuspensionError, match=r"expected \(T, 7\), found \(3, 2\)"):
        rt.run(np.zeros((3, 2)))
    with pytest.raises(SuspensionError, match="trace must name every signal .* missing"):
        rt.run({"acc_measured_fl": np.zeros(3)})
