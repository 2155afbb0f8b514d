"""The whole car's sampled-data frequency response for any law, against the continuous car,
a long simulation of a sinusoidal road written here, and the wheelbase filter."""

import numpy as np
import pytest
import scipy.linalg
from conftest import cli_json, run_cli

from suspensim import SuspensionError
from suspensim._checks import UnstableDesignError
from suspensim.actuator import Actuator
from suspensim.bodies import FullCar, HalfCar, state_space
from suspensim.bodyloop import continuous_response, frequency_response, state_law
from suspensim.bodysim import BODY_CONTROLLERS
from suspensim.controllers.body_fs import finite_state_law
from suspensim.controllers.body_lqr import body_lqr_design
from suspensim.controllers.body_skyhook import body_skyhook_law

#: Cars that are none of the examples: a light half car on unequal axles, a full car.
HALF = HalfCar(ms=540.0, iy=760.0, a=1.05, b=1.45, mu=(32.0, 41.0), ks=(26000.0, 23000.0),
               cs=(1100.0, 950.0), kt=(185000.0, 190000.0), ct=(0.0, 0.0))
FULL = FullCar(ms=1350.0, iy=2100.0, ix=480.0, a=1.25, b=1.6, track=1.6,
               mu=(38.0, 38.0, 45.0, 45.0), ks=(32000.0, 32000.0, 28000.0, 28000.0),
               cs=1300.0, kt=210000.0, ct=0.0)
WEIGHTS = {"swsc": 2.0, "dtlc": 1.0, "acc_corners": 5.0, "force": 1e-6}
GRID = np.logspace(-1, np.log10(40.0), 25)


def _scaled_error(r, c):
    """The largest error of each output, relative to the largest response of the car."""
    scale = max(np.max(np.abs(v)) for v in c.values())
    return max(np.max(np.abs(r[k] - c[k])) for k in c) / scale


def _sensor_law(car, dt):
    """A finite-state law on the travel and the accelerometers: a travel spring and half
    the dampers' force on the body again, at each corner (``Kv`` rows ``[1, x_i] / 2``
    on ``p``, the dampers' heave force and pitch moment), symmetric when a = b."""
    x = np.array([car.a, -car.b])
    Kv = 0.5 * np.column_stack([np.ones(2), x])
    return finite_state_law(car, (1500.0 * np.eye(2), Kv), dt)


@pytest.mark.parametrize("car", [HALF, FULL, HalfCar()], ids=["half", "full", "half0"])
@pytest.mark.parametrize("tracks", ["independent", "identical"])
def test_passive_is_the_continuous_car(car, tracks):
    """No sampled law: the fundamental is the continuous car's, to rounding."""
    for speed in (8.0, 31.0):
        r = frequency_response(car, None, speed, GRID, dt=1e-3, tracks=tracks)
        c = continuous_response(car, speed, GRID, tracks=tracks)
        assert list(r) == list(c)
        assert _scaled_error(r, c) < 1e-9


@pytest.mark.parametrize("car", [HALF, FULL], ids=["half", "full"])
def test_lqr_tends_to_the_continuous_law_in_o_dt(car):
    """The sampled LQR's fundamental tends to the continuous ``u = -K x`` as dt -> 0, its
    error halving with dt (the law's zero-order hold is O(dt))."""
    K = body_lqr_design(car, WEIGHTS).gain
    c = continuous_response(car, 20.0, GRID, gain=K)
    errors = [_scaled_error(frequency_response(car, state_law(car, K, dt), 20.0, GRID, dt=dt),
                            c) for dt in (1e-3, 5e-4, 2.5e-4)]
    assert errors[2] < 0.05
    for coarse, fine in zip(errors, errors[1:]):
        assert 1.8 < coarse / fine < 2.2


def _simulate_sinusoid(car, law, speed, f, dt, *, lag_hz=None, periods=3, substeps=200,
                       seconds=40.0):
    """``zr = cos(w t)`` under the left track's front wheel, ``cos(w (t - tau))`` under its
    rear, the right track flat: the car, the road's oscillator ``q = [cos, sin]`` (and the
    lag's force) in one state, stepped by its exact exponential with the force held; the
    law reads at kT (the accelerometers under the force acting then). Returns the
    fundamental of the samples and of the continuous outputs (midpoints of ``substeps``
    per step), fitted over the last whole ``periods``, keyed by output."""
    ss = state_space(car)
    nx, nw = ss.B.shape
    w = 2 * np.pi * f
    tau = car.wheelbase / speed
    Omega = np.array([[0.0, -w], [w, 0.0]])
    Z = np.zeros((nw, 2))
    for i, name in enumerate(car.corners):
        if name in ("f", "r") or name[1] == "l":
            Z[i] = [1.0, 0.0] if name[0] == "f" else [np.cos(w * tau), np.sin(w * tau)]
    nl = 0 if lag_hz is None else nw
    n = nx + nl + 2
    A = np.zeros((n, n))
    Bu = np.zeros((n, nw))
    A[:nx, :nx] = ss.A
    A[:nx, nx + nl:] = ss.E @ Z @ Omega
    A[nx + nl:, nx + nl:] = Omega
    if lag_hz is None:
        Bu[:nx] = ss.B
    else:
        om = 2 * np.pi * lag_hz
        A[:nx, nx:nx + nl] = ss.B
        A[nx:nx + nl, nx:nx + nl] = -om * np.eye(nw)
        Bu[nx:nx + nl] = om * np.eye(nw)

    def step(h):
        big = np.zeros((n + nw, n + nw))
        big[:n, :n], big[:n, n:] = A, Bu
        E = scipy.linalg.expm(big * h)
        return E[:n, :n], E[:n, n:]

    Phi, Gam = step(dt)
    subs = [step((i + 0.5) * dt / substeps) for i in range(substeps)]
    Psub, Gsub = np.array([P for P, _ in subs]), np.array([G for _, G in subs])
    names = [k for k in ss.outputs]
    Cy = np.array([ss.output(k)[0] for k in names])
    Dy = np.array([ss.output(k)[1] for k in names])
    late = np.array([k.startswith(("travel_measured", "acc_measured")) for k in names])
    per = round(1.0 / (f * dt))
    assert abs(per * f * dt - 1.0) < 1e-12
    total = round(seconds / dt / per) * per
    window = periods * per
    s = np.zeros(n)
    s[nx + nl:] = [1.0, 0.0]
    c = np.zeros(law.n_states) if law is not None else None
    u_prev = np.zeros(nw)
    reads = None if law is None or law.measures == "state" else \
        [names.index(r) for r in law.reads]
    samples = np.zeros((window, len(names)))
    cont = np.zeros((window, substeps, len(names)))
    for k in range(total):
        x = s[:nx]
        acting = u_prev if lag_hz is None else s[nx:nx + nl]
        if law is None:
            u = np.zeros(nw)
        else:
            m = x if reads is None else (Cy @ x + Dy @ acting)[reads]
            u = law.Cc @ c + law.Dc @ m
            c = law.Ac @ c + law.Bc @ m
        j = k - (total - window)
        if j >= 0:
            after = u if lag_hz is None else s[nx:nx + nl]
            samples[j] = np.where(late, Cy @ x + Dy @ acting, Cy @ x + Dy @ after)
            si = Psub @ s + Gsub @ u
            force = np.broadcast_to(u, (substeps, nw)) if lag_hz is None else si[:, nx:nx + nl]
            cont[j] = si[:, :nx] @ Cy.T + force @ Dy.T
        s = Phi @ s + Gam @ u
        u_prev = u
    t0 = (total - window) * dt
    tk = t0 + dt * np.arange(window)
    ti = tk[:, None] + (np.arange(substeps) + 0.5) * dt / substeps
    at_samples = 2 * np.mean(samples * np.exp(-1j * w * tk)[:, None], axis=0)
    continuous = 2 * np.mean(cont * np.exp(-1j * w * ti)[:, :, None], axis=(0, 1))
    return dict(zip(names, at_samples)), dict(zip(names, continuous))


@pytest.mark.parametrize("which", ["lqr", "lqr-lag", "sensors", "skyhook"])
def test_a_law_against_a_long_simulation_of_a_sinusoidal_road(which):
    """The fundamental at the samples and over all time, of a state law (with and without
    an actuator lag), a finite-state sensor law and a sky-hook per corner, against the
    car stepped in the test through 40 s of a sinusoidal road (the rear wheel's delay
    exact), fitted over whole periods."""
    car, dt, speed = HALF, 2e-3, 17.0
    lag = 25.0 if which == "lqr-lag" else None
    if which.startswith("lqr"):
        law = state_law(car, body_lqr_design(car, WEIGHTS).gain, dt)
    elif which == "skyhook":
        law = body_skyhook_law(car, [1800.0, 1500.0], dt)
    else:
        law = _sensor_law(car, dt)
    actuator = Actuator() if lag is None else Actuator(bandwidth_hz=lag)
    for f in (2.5, 10.0):
        sim_samples, sim_cont = _simulate_sinusoid(car, law, speed, f, dt, lag_hz=lag)
        got = {instant: frequency_response(car, law, speed, [f], dt=dt, actuator=actuator,
                                           instant=instant)
               for instant in ("samples", "continuous")}
        for instant, sim in (("samples", sim_samples), ("continuous", sim_cont)):
            for k, v in sim.items():
                # each output against the largest of its kind (travel, tyre load, ...)
                kind = max(abs(sim[j]) for j in sim if j.split("_")[0] == k.split("_")[0])
                assert abs(got[instant][k][0] - v) <= 1e-6 * kind, (instant, f, k)
        # the two instants differ where the held force steps (body acceleration)
        acc = abs(got["continuous"]["acc"][0])
        assert abs(got["samples"]["acc"][0] - got["continuous"]["acc"][0]) > 1e-3 * acc


@pytest.mark.parametrize("instant", ["continuous", "samples"])
def test_the_wheelbase_filter_holds_for_sensor_laws(instant):
    """a = b, equal axles: no heave at V / (2 (a + b)), no pitch at V / (a + b), under a
    symmetric finite-state law and a sky-hook on the sensors: the filter is the road's."""
    car = HalfCar(ms=620.0, iy=950.0, a=1.35, b=1.35, mu=38.0, ks=29000.0, cs=1300.0)
    speed, dt = 20.0, 1e-3
    f_heave, f_pitch = speed / (2 * car.wheelbase), speed / car.wheelbase
    grid = [f_heave, f_pitch, 1.3 * f_heave]
    for law in (_sensor_law(car, dt), body_skyhook_law(car, 1700.0, dt)):
        r = frequency_response(car, law, speed, grid, dt=dt, instant=instant)
        assert abs(r["acc"][0]) <= 1e-10 * abs(r["acc"][2])
        assert abs(r["pitch_acc"][1]) <= 1e-10 * abs(r["pitch_acc"][2])
        assert abs(r["acc"][1]) > 0.1 and abs(r["pitch_acc"][0]) > 0.1


def test_identical_tracks_never_roll():
    """The full car on one road under both sides, a law on its sensors: no roll."""
    K = body_lqr_design(FULL, WEIGHTS).gain
    for law in (state_law(FULL, K, 1e-3), body_skyhook_law(FULL, 1600.0, 1e-3)):
        r = frequency_response(FULL, law, 25.0, GRID, tracks="identical")
        assert np.max(np.abs(r["roll_acc"])) <= 1e-9 * np.max(np.abs(r["pitch_acc"]))
        one = frequency_response(FULL, law, 25.0, GRID)
        assert np.max(np.abs(one["roll_acc"])) > 1.0


def test_refusals():
    law = state_law(HALF, body_lqr_design(HALF, WEIGHTS).gain, 1e-3)
    with pytest.raises(SuspensionError, match="coherent pair") as e:
        frequency_response(FULL, None, 20.0, [1.0], tracks="coherent")
    assert e.value.argument == "tracks"
    with pytest.raises(SuspensionError, match="Nyquist frequency 500 Hz") as e:
        frequency_response(HALF, law, 20.0, [1.0, 600.0])
    assert e.value.argument == "frequency_hz"
    with pytest.raises(SuspensionError, match="positive finite") as e:
        frequency_response(HALF, law, 20.0, [0.0])
    assert e.value.argument == "frequency_hz"
    with pytest.raises(SuspensionError, match="instant") as e:
        frequency_response(HALF, law, 20.0, [1.0], instant="midpoint")
    assert e.value.argument == "instant"
    with pytest.raises(SuspensionError, match="runs at dt") as e:
        frequency_response(HALF, law, 20.0, [1.0], dt=2e-3)
    assert e.value.argument == "dt"
    with pytest.raises(SuspensionError, match="commands 2 forces; the full car has 4") as e:
        frequency_response(FULL, law, 20.0, [1.0])
    assert e.value.argument == "law"
    with pytest.raises(SuspensionError, match="speed") as e:
        frequency_response(HALF, law, -3.0, [1.0])
    assert e.value.argument == "speed"
    # the finite-state law estimates the body's velocity from the commanded force: a slow
    # lag breaks that estimate, and this one diverges
    with pytest.raises(UnstableDesignError, match="spectral radius") as e:
        frequency_response(HALF, _sensor_law(HALF, 1e-3), 20.0, [1.0],
                           actuator=Actuator(bandwidth_hz=25.0))
    assert e.value.argument == "law"
    with pytest.raises(SuspensionError, match="no force limit") as e:
        frequency_response(HALF, law, 20.0, [1.0], actuator=Actuator(force_limit=1000.0))


def _write_full(tmp_path):
    path = tmp_path / "full.toml"
    path.write_text('model = "full"\nms = 1350.0\niy = 2100.0\nix = 480.0\na = 1.25\n'
                    'b = 1.6\ntrack = 1.6\nmu = [38, 38, 45, 45]\nks = 30000.0\n'
                    'cs = 1300.0\nkt = 210000.0\n')
    return str(path)


def test_cli_keys_magnitudes_by_signal_name_for_the_sampled_law(tmp_path, capsys):
    path = _write_full(tmp_path)
    argv = ["frequency", "--vehicle", path, "--controller", "passive", "--controller",
            "lqr", "--speed-kmh", "80", "--points", "6", "--fmax", "30"]
    cont = cli_json(argv, capsys)
    samples = cli_json(argv + ["--instant", "samples"], capsys)
    assert cont["instant"] == "continuous" and samples["instant"] == "samples"
    assert cont["dt"] == 1e-3 and cont["speed_kmh"] == 80.0
    for key in ("swsc_fl", "dtlc_rr", "acc", "pitch_acc", "roll_acc", "acc_fl", "force_rl"):
        assert len(cont["magnitude"]["lqr"][key]) == 6
    assert not any(k.startswith("road_height") for k in cont["magnitude"]["lqr"])
    # passive: the samples are the continuous car's samples; the law's force steps
    assert np.allclose(cont["magnitude"]["passive"]["acc"],
                       samples["magnitude"]["passive"]["acc"], rtol=1e-9)
    assert not np.allclose(cont["magnitude"]["lqr"]["acc"], samples["magnitude"]["lqr"]["acc"],
                           rtol=1e-4)
    code, _, err = run_cli(argv + ["--instant", "middle"], capsys)
    assert code == 2 and "--instant" in err


@pytest.mark.slow
def test_cli_h2_on_a_half_car(tmp_path, capsys):
    """``h2`` is the finite-state law of the model given (on the half car: the full car's
    design takes minutes)."""
    if "h2" not in BODY_CONTROLLERS:
        pytest.skip("bodysim.body_law does not dispatch h2 yet (the integrator wires it)")
    path = tmp_path / "half.toml"
    path.write_text('model = "half"\nms = 600.0\niy = 900.0\na = 1.2\nb = 1.5\n'
                    'mu = [35, 40]\nks = 30000.0\ncs = 1200.0\nkt = 200000.0\n')
    payload = cli_json(["frequency", "--vehicle", str(path), "--controller", "h2",
                        "--speed-kmh", "80", "--points", "5"], capsys)
    assert set(payload["magnitude"]["h2"]) >= {"swsc_f", "swsc_r", "acc", "pitch_acc",
                                               "travel_measured_r", "acc_measured_f"}



def test_cli_instant_on_the_quarter_car(capsys):
    """``--instant samples`` is the quarter car's samples too (frequency.frequency_response)."""
    from suspensim.controllers import make_controller
    from suspensim.frequency import frequency_grid
    from suspensim.frequency import frequency_response as quarter_response
    from suspensim.vehicle import PAPER_VEHICLE

    payload = cli_json(["frequency", "--controller", "lqr", "--points", "4", "--instant",
                        "samples"], capsys)
    assert payload["instant"] == "samples"
    ref = quarter_response(make_controller("lqr", PAPER_VEHICLE), frequency_grid(0.1, 50.0, 4),
                           instant="samples")
    assert np.allclose(payload["magnitude"]["lqr"]["acc"], ref.magnitude("acc"), rtol=1e-12)


def test_the_summary_runs_the_law_body_law_gives(monkeypatch):
    """``body_frequency_summary`` is the response of ``bodysim.body_law``'s law for each
    controller: here the half car's H2 finite-state law on its sensors, given through the
    dispatch as the integrator wires it."""
    from suspensim import summaries
    from suspensim.bodysim import body_law
    from suspensim.controllers import FSLQR, make_controller
    from suspensim.controllers.body_fs import body_finite_state
    from suspensim.vehicle import PAPER_VEHICLE

    def dispatch(controller, car, dt):
        if isinstance(controller, FSLQR):
            return body_finite_state(controller, car, dt)
        return body_law(controller, car, dt)

    monkeypatch.setattr(summaries, "body_law", dispatch)
    car, f = HalfCar(), np.logspace(-1, np.log10(40.0), 12)
    h2 = make_controller("h2", PAPER_VEHICLE)
    payload = summaries.body_frequency_summary({"h2": h2}, f, car=car, speed_kmh=72.0,
                                               dt=2e-3, instant="samples")
    law = body_finite_state(h2, car, 2e-3)
    assert law.measures == "sensors"
    ref = frequency_response(car, law, 20.0, f, dt=2e-3, instant="samples")
    for k in ("swsc_f", "dtlc_r", "acc", "pitch_acc", "acc_measured_r"):
        assert np.allclose(payload["magnitude"]["h2"][k], np.abs(ref[k]), rtol=1e-12)
    assert payload["dt"] == 2e-3 and payload["instant"] == "samples"


def test_the_summary_names_the_controller_that_does_not_stabilise(monkeypatch):
    from suspensim import summaries
    from suspensim.controllers import make_controller
    from suspensim.vehicle import PAPER_VEHICLE

    monkeypatch.setattr(summaries, "body_law", lambda c, car, dt: _sensor_law(car, dt))
    with pytest.raises(UnstableDesignError, match="controller 'mine': the law does not "
                                                  "stabilise the half car") as e:
        summaries.body_frequency_summary({"mine": make_controller("lqr", PAPER_VEHICLE)},
                                         [1.0], car=HALF, speed_kmh=50.0,
                                         actuator=Actuator(bandwidth_hz=25.0))
    assert e.value.argument == "controller"
