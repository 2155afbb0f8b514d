"""A half or a full car's exported C law, compiled with the system compiler, against the
simulator and the Python law; its header; the command."""

from __future__ import annotations

import ctypes
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from suspensim import (
    PAPER_VEHICLE,
    FullStateLQR,
    Passive,
    RandomRoad,
    SuspensionError,
    UnstableDesignError,
)
from suspensim.bodies import FullCar, HalfCar, load_vehicle, state_space
from suspensim.bodyloop import simulate_samples
from suspensim.controllers import PAPER_LQR_WEIGHTS, Skyhook
from suspensim.controllers.body_skyhook import body_skyhook_law, corner_skyhook_c_sky
from suspensim.export import c_sources, design_record, exportable_law, whole_car_law, write_c
from suspensim.law import DiscreteLaw
from suspensim.realtime import RealTimeController

CC = shutil.which("gcc") or shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler (gcc or cc) on PATH")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
DT = 1e-3
ROAD = RandomRoad("C", 72.0)
FULL = FullCar(track=(1.52, 1.58), mu=(36.0, 36.0, 42.0, 42.0), anti_roll_front=9000.0)
HALF = HalfCar(ms=750.0, iy=1100.0, a=1.1, b=1.6, mu=(45.0, 55.0), ks=(26000.0, 22000.0))
EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "vehicles"


class BodyCLaw:
    """A whole car's exported law, compiled into a shared library, called through ctypes."""

    def __init__(self, directory: Path, reads: int, forces: int, prefix: str = "controller",
                 float32: bool = False):
        lib_path = directory / f"lib{prefix}.so"
        subprocess.run([CC, *FLAGS, "-O2", "-shared", "-fPIC", str(directory / f"{prefix}.c"),
                        "-o", str(lib_path)], check=True, capture_output=True, text=True)
        self.lib = ctypes.CDLL(str(lib_path))
        self.real = ctypes.c_float if float32 else ctypes.c_double
        self.state = (self.real * 64)()
        self.m, self.u = (self.real * reads)(), (self.real * forces)()
        self._init = getattr(self.lib, f"{prefix}_init")
        self._output = getattr(self.lib, f"{prefix}_output")
        self._step = getattr(self.lib, f"{prefix}_step")
        for f in (self._init, self._output, self._step):
            f.restype = None
        self._init(self.state)

    def output(self) -> np.ndarray:
        self._output(self.state, self.u)
        return np.array(self.u[:])

    def step(self, m) -> np.ndarray:
        self.m[:] = [float(v) for v in m]
        self._step(self.state, self.m, self.u)
        return np.array(self.u[:])


def _rel(a, b):
    scale = np.max(np.abs(b))
    return float(np.max(np.abs(a - b)) / scale)


def _loop(car, law, step, w, x0):
    """The car as an ECU drives it (SciPy's zero-order hold, not the project's): read the
    law's signals just before the forces step (a travel is the state, an accelerometer
    carries the forces of the step before), apply ``step``'s forces over the step."""
    ss = state_space(car)
    nx, nu = ss.B.shape
    Phi, Gam, *_ = scipy.signal.cont2discrete(
        (ss.A, np.hstack([ss.B, ss.E]), np.eye(nx), np.zeros((nx, 2 * nu))), DT, method="zoh")
    rows = [(np.eye(nx)[ss.states.index(n)], np.zeros(nu)) if n in ss.states
            else ss.output(n) for n in law.reads]
    Cm, Dm = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
    x, before = x0.copy(), np.zeros(nu)
    reads, forces = np.empty((len(w), len(law.reads))), np.empty((len(w), nu))
    for k in range(len(w)):
        reads[k] = Cm @ x + Dm @ before
        forces[k] = step(reads[k])
        x = Phi @ x + Gam @ np.concatenate([forces[k], w[k]])
        before = forces[k]
    return reads, forces


def _python(law):
    rt = RealTimeController(law)
    return lambda m: np.array(list(rt.step(m).values()))


def _simulated(car, law, steps=1500, seed=11):
    """The simulator's run of a state law ``u = -gain x`` and the road it drove on."""
    out = simulate_samples(car, ROAD, steps=steps, seed=seed, dt=DT, gain=-law.Dc)
    zr = np.column_stack([out[f"road_height_{c}"] for c in car.corners])
    forces = np.column_stack([out[f"force_{c}"] for c in car.corners])
    ss = state_space(car)
    x0 = np.zeros(ss.A.shape[0])
    warp = scipy.linalg.null_space(np.hstack([ss.A, ss.B]).T)
    if warp.shape[1]:
        # the simulator starts with the road's warp in the tyres (bodyloop.simulate_samples)
        x0 = warp[:, 0] * (warp[:, 0] @ ss.E @ zr[0])
    return np.diff(zr, axis=0) / DT, forces[:-1], x0


STATE_LAWS = {
    "half_lqr": lambda: (HALF, whole_car_law(FullStateLQR.designed(PAPER_VEHICLE), HALF, DT)),
    "full_skyhook_state": lambda: (FULL, body_skyhook_law(FULL, (2500.0, 2500.0, 1800.0, 1800.0),
                                                          DT, measures="state")),
    "full_lqr": lambda: (FULL, whole_car_law(FullStateLQR.designed(PAPER_VEHICLE), FULL, DT)),
}


@needs_cc
@pytest.mark.parametrize("name", sorted(STATE_LAWS))
def test_a_state_law_in_c_drives_the_car_as_the_simulator_does(name, tmp_path):
    car, law = STATE_LAWS[name]()
    write_c(law, tmp_path, car=car, measures=("sensors", "state"), date="2024-01-01")
    claw = BodyCLaw(tmp_path, len(law.reads), law.n_forces)
    w, simulated, x0 = _simulated(car, law)
    _reads, forces_c = _loop(car, law, claw.step, w, x0)
    assert np.max(np.abs(simulated)) > 50.0
    assert _rel(forces_c, simulated) <= 1e-12  # two exact discretisations: roundoff apart
    _, forces_py = _loop(car, law, _python(law), w, x0)
    assert _rel(forces_c, forces_py) <= 1e-12


SENSOR_LAWS = {
    "full_skyhook": lambda: (FULL, body_skyhook_law(FULL, corner_skyhook_c_sky(FULL), DT)),
    "half_skyhook_leak": lambda: (HALF, body_skyhook_law(HALF, [9000.0, 7000.0], DT,
                                                         leak_hz=0.2)),
    "full_skyhook_four": lambda: (FULL, body_skyhook_law(FULL, 3000.0, DT,
                                                         accelerometers=FULL.corners)),
}


def _feedthrough_law(car):
    """A stable law with feed-through and a state, on every travel and accelerometer."""
    reads = tuple(f"travel_measured_{c}" for c in car.corners) + tuple(
        f"acc_measured_{c}" for c in car.corners)
    rng = np.random.default_rng(8)
    n, m = len(car.corners), len(reads)
    Dc = np.hstack([-20000.0 * np.eye(n), -50.0 * np.eye(n)])
    return DiscreteLaw(0.9 * np.eye(2), 0.01 * rng.standard_normal((2, m)),
                       10.0 * rng.standard_normal((n, 2)), Dc, "sensors", DT, reads=reads)


SENSOR_LAWS["half_feedthrough"] = lambda: (HALF, _feedthrough_law(HALF))


@needs_cc
@pytest.mark.parametrize("name", sorted(SENSOR_LAWS))
def test_a_sensor_law_in_c_gives_the_python_force_on_the_recorded_samples(name, tmp_path):
    car, law = SENSOR_LAWS[name]()
    write_c(law, tmp_path, car=car, date="2024-01-01")
    w = np.random.default_rng(5).standard_normal((1500, len(car.corners))) * 0.08
    x0 = np.zeros(state_space(car).A.shape[0])
    reads, forces_py = _loop(car, law, _python(law), w, x0)
    assert np.max(np.abs(forces_py)) > 5.0
    claw = BodyCLaw(tmp_path, len(law.reads), law.n_forces)
    forces_c = np.array([claw.step(m) for m in reads])
    assert _rel(forces_c, forces_py) <= 1e-12
    # and in the loop: the C law drives the car as the Python law does
    claw = BodyCLaw(tmp_path, len(law.reads), law.n_forces)
    feedthrough = bool(np.any(law.Dc != 0))

    def ecu(m):
        promised = None if feedthrough else claw.output()
        u = claw.step(m)
        assert promised is None or np.array_equal(promised, u)
        return u

    _, forces_loop = _loop(car, law, ecu, w, x0)
    assert _rel(forces_loop, forces_py) <= 1e-12


@needs_cc
def test_float32_whole_car_law_is_single_precision(tmp_path):
    car, law = SENSOR_LAWS["full_skyhook"]()
    write_c(law, tmp_path, car=car, precision="float32")
    assert "typedef float controller_real;" in (tmp_path / "controller.h").read_text()
    w = np.random.default_rng(5).standard_normal((800, 4)) * 0.08
    reads, forces_py = _loop(car, law, _python(law), w, np.zeros(15))
    claw = BodyCLaw(tmp_path, 3, 4, float32=True)
    err = _rel(np.array([claw.step(m) for m in reads]), forces_py)
    assert 1e-9 < err < 1e-4


def test_the_header_names_every_read_and_every_corner_in_order():
    law = body_skyhook_law(FULL, 2000.0, DT)
    src = c_sources(law, car=FULL, name="skyhook", date="2024-01-01")
    header, body = src["controller.h"], src["controller.c"]
    assert "m[] (CONTROLLER_READS): acc_measured_fl, acc_measured_fr, acc_measured_rl." in header
    assert "u[] (CONTROLLER_FORCES): force_fl, force_fr, force_rl, force_rr" in header
    assert re.findall(r"#define CONTROLLER_READ_(\w+) (\d+)", header) == [
        ("ACC_MEASURED_FL", "0"), ("ACC_MEASURED_FR", "1"), ("ACC_MEASURED_RL", "2")]
    assert re.findall(r"#define CONTROLLER_FORCE_(\w+) (\d+)", header) == [
        ("FL", "0"), ("FR", "1"), ("RL", "2"), ("RR", "3")]
    assert "#define CONTROLLER_READS 3" in header and "#define CONTROLLER_FORCES 4" in header
    assert ("void controller_step(controller_state *state, const controller_real "
            "m[CONTROLLER_READS], controller_real u[CONTROLLER_FORCES]);") in header
    assert "Controller: skyhook" in header and "model = full" in header
    assert not re.search(r"\b(malloc|calloc|realloc|free)\s*\(", header + body)
    assert re.findall(r"#include\s+(\S+)", header + body) == ['"controller.h"']
    # the coefficients round-trip exactly; Bc's row of RR is the rigid body's times dt: the
    # roll from the front pair (over the front track) carried to the rear track, plus RL
    block = body.split("controller_Bc[CONTROLLER_STATES][CONTROLLER_READS] = ")[1].split(";")[0]
    Bc = np.array([[float(v) for v in row.split(",")]
                   for row in re.findall(r"\{([^{}]+)\}", block)])
    assert np.array_equal(Bc, law.Bc)
    ratio = FULL.track[1] / FULL.track[0]
    np.testing.assert_allclose(Bc[3], [-ratio * DT, ratio * DT, DT], rtol=1e-14)


def test_whole_car_lqr_names_the_states_and_needs_state_laws_accepted():
    law = whole_car_law(FullStateLQR.designed(PAPER_VEHICLE), FULL, DT)
    assert law.reads == state_space(FULL).states and law.measures == "state"
    with pytest.raises(SuspensionError, match="'lqr' cannot be exported as the full car's "
                       r"step\(sensors\): it reads the full plant state \(15 states\)") as e:
        c_sources(FullStateLQR.designed(PAPER_VEHICLE), car=FULL)
    assert e.value.argument == "measures"
    header = c_sources(FullStateLQR.designed(PAPER_VEHICLE), car=FULL,
                       measures=("sensors", "state"))["controller.h"]
    assert "#define CONTROLLER_READ_ROLL_RATE 10 /* rad/s" in header
    assert "m[k] is the plant state x[k]" in header


def test_whole_car_laws_that_do_not_fit_are_refused():
    with pytest.raises(SuspensionError, match="controller 'pid' does not run on a half car "
                       "yet; give one of passive, lqr, fslqr, h2, skyhook") as e:
        c_sources(__import__("suspensim").PID(), car=HALF)
    assert e.value.argument == "controller"
    with pytest.raises(SuspensionError, match="a full car's law reads named signals and "
                       "commands 4 forces"):
        c_sources(body_skyhook_law(HALF, 1000.0, DT), car=FULL)
    with pytest.raises(SuspensionError, match="dt must equal the law's sample time"):
        c_sources(body_skyhook_law(HALF, 1000.0, DT), car=HALF, dt=2e-3)
    unstable = body_skyhook_law(HALF, -40000.0, DT, measures="state")
    with pytest.raises(UnstableDesignError, match=r"'law' does not stabilise the nominal half "
                       r"car \(ms = 600 kg, mu = 35, 40 kg\) at dt = 0.001 s"):
        c_sources(unstable, car=HalfCar(), measures=("sensors", "state"))


def test_passive_and_skyhook_of_a_whole_car_are_stable_and_read_the_cars_sensors():
    law, rho = exportable_law(Passive(), car=FULL)
    assert law.reads == ("travel_measured_fl", "travel_measured_fr", "travel_measured_rl",
                         "travel_measured_rr", "acc_measured_fl", "acc_measured_fr",
                         "acc_measured_rl")
    assert not np.any(law.Dc) and 0.99 < rho < 1.0
    # the radius of the loop equals the slowest of the passive car's discrete poles
    ss = state_space(FULL)
    warp = scipy.linalg.null_space(np.hstack([ss.A, ss.B]).T)
    V = scipy.linalg.null_space(warp.T)
    poles = np.exp(np.linalg.eigvals(V.T @ ss.A @ V) * DT)
    assert rho == pytest.approx(np.max(np.abs(poles)), rel=1e-12)
    law, rho = exportable_law(Skyhook(3000.0), car=HALF)
    assert law.reads == ("acc_measured_f", "acc_measured_r") and rho < 1.0


def _cli(argv, capsys):
    from suspensim.cli import main

    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


@needs_cc
def test_cli_export_c_of_the_full_car_skyhook_runs_the_corner_design(tmp_path, capsys):
    vehicle = EXAMPLES / "full.toml"
    code, out, _ = _cli(["export", "c", "--vehicle", str(vehicle), "--controller", "skyhook",
                         "--out", str(tmp_path), "--date", "2024-01-01", "--json"], capsys)
    assert code == 0
    payload = json.loads(out)
    car = load_vehicle(vehicle)
    c_sky = corner_skyhook_c_sky(car, weights=PAPER_LQR_WEIGHTS)
    assert payload["c_sky"] == pytest.approx(list(c_sky), rel=1e-12)
    assert payload["model"] == "full" and payload["reads"] == [
        "acc_measured_fl", "acc_measured_fr", "acc_measured_rl"]
    assert payload["forces"] == ["force_fl", "force_fr", "force_rl", "force_rr"]
    assert payload["spectral_radius"] < 1.0
    law = body_skyhook_law(car, c_sky, DT)
    w = np.random.default_rng(2).standard_normal((600, 4)) * 0.08
    reads, forces_py = _loop(car, law, _python(law), w, np.zeros(15))
    claw = BodyCLaw(tmp_path, 3, 4)
    assert _rel(np.array([claw.step(m) for m in reads]), forces_py) <= 1e-12


def test_cli_export_c_of_a_whole_car_lqr_and_passive(tmp_path, capsys):
    vehicle = str(EXAMPLES / "half.toml")
    code, out, _ = _cli(["export", "c", "--vehicle", vehicle, "--controller", "lqr",
                         "--full-state", "--out", str(tmp_path / "lqr"), "--json"], capsys)
    assert code == 0 and json.loads(out)["reads"][:2] == ["suspension_travel_f",
                                                          "suspension_travel_r"]
    code, out, _ = _cli(["export", "c", "--vehicle", vehicle, "--controller", "passive",
                         "--out", str(tmp_path / "p")], capsys)
    assert code == 0 and "passive law of the half car" in out


@pytest.mark.parametrize("argv, match", [
    (["--controller", "lqr"], (r"'lqr' cannot be exported as the half car's step\(sensors\).*"
     r"\(--full-state\)$")),
    (["--controller", "pid"], ("Invalid value for --controller: 'pid' is not exported for "
     "a half car yet; give one of passive, lqr, fslqr, h2, skyhook")),
    (["--controller", "skyhook", "--ms", "900"], ("--ms: a half car takes its parameters from "
     "its vehicle file only")),
    (["--controller", "lqr", "--full-state", "--optimise"], ("--optimise: applies to fslqr on a "
     "quarter car")),
])
def test_cli_whole_car_errors_are_one_line(argv, match, tmp_path, capsys):
    code, _, err = _cli(["export", "c", "--vehicle", str(EXAMPLES / "half.toml"), *argv,
                         "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and err.count("\n") == 1 and err.startswith("suspensim: error: ")
    assert re.search(match, err.strip()), err


def test_cli_quarter_car_full_state_lqr_writes_the_state_law(tmp_path, capsys):
    code, out, _ = _cli(["export", "c", "--controller", "lqr", "--full-state", "--out",
                         str(tmp_path), "--json"], capsys)
    assert code == 0 and json.loads(out)["controller"] == "lqr"
    assert "tyre_deflection" in (tmp_path / "controller.h").read_text()


@pytest.mark.parametrize("command", ["fmu", "plant-fmu"])
def test_the_fmu_exports_refuse_a_whole_car_in_one_line(command, tmp_path, capsys):
    extra = [] if command == "plant-fmu" else ["--controller", "passive"]
    code, _, err = _cli(["export", command, "--vehicle", str(EXAMPLES / "full.toml"), *extra,
                         "--out", str(tmp_path / "x.fmu")], capsys)
    assert code == 2 and err.count("\n") == 1
    assert "is a full car (model = 'full'); this works on a quarter car only" in err


def test_fmu_files_refuse_a_whole_car():
    from suspensim.fmu import fmu_files

    with pytest.raises(SuspensionError, match="the FMU export takes a quarter car's law") as e:
        fmu_files(Passive(), car=FULL)
    assert e.value.argument == "vehicle"


def test_the_json_record_of_a_whole_car_rebuilds_its_law(capsys, tmp_path):
    code, out, _ = _cli(["export", "json", "--vehicle", str(EXAMPLES / "full.toml"),
                         "--controller", "skyhook", "--date", "2024-01-01"], capsys)
    assert code == 0
    rec = json.loads(out)
    car = load_vehicle(EXAMPLES / "full.toml")
    assert rec["vehicle"]["model"] == "full" and rec["vehicle"]["mu"] == [35, 35, 40, 40]
    assert rec["law"]["measurements"] == ["acc_measured_fl", "acc_measured_fr",
                                          "acc_measured_rl"]
    assert rec["law"]["forces"] == ["force_fl", "force_fr", "force_rl", "force_rr"]
    assert rec["design"]["c_sky"] == pytest.approx(list(corner_skyhook_c_sky(car)), rel=1e-12)
    law = rec["law"]
    rebuilt = DiscreteLaw(*(np.array(law[k]) for k in ("Ac", "Bc", "Cc", "Dc")),
                          law["measures"], rec["dt"], reads=tuple(law["measurements"]))
    original = body_skyhook_law(car, rec["design"]["c_sky"], DT)
    for k in ("Ac", "Bc", "Cc", "Dc"):
        assert np.array_equal(getattr(rebuilt, k), getattr(original, k)), k
    rec = design_record(FullStateLQR.designed(PAPER_VEHICLE), car=HALF)
    assert rec["law"]["measures"] == "state" and "plant state" in rec["timing"]
    assert rec["design"]["weights"]["acc_corners"] == 5.0
