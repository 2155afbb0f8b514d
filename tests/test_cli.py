"""The command line, in-process and as the installed script: JSON outputs, files, errors."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from suspensim import Passive, RandomRoad, SensorNoise, fslqr_objective, lqr_design, simulate
from suspensim.analysis import stationary_stats
from suspensim.controllers import make_controller
from suspensim.vehicle import PAPER_RANGES

from conftest import run_cli

from conftest import CONTROLLERS, cli_json, run_cli

SCRIPT = Path(sys.executable).parent / "suspensim"
#: A box with q1 and q4 fixed at their optimal faces: the same optimum, found fast.
FAST_FSLQR = ["--lower", "1,1,1,0", "--upper", "1,1e4,1e4,0"]


def test_design_lqr_json(capsys, car):
    payload = cli_json(["design", "lqr", "--weights", "2,1,5,0"], capsys)
    assert set(payload) == {"controller", "weights", "gain", "closed_loop_poles"}
    assert payload["controller"] == "lqr" and payload["weights"] == [2, 1, 5, 0]
    np.testing.assert_allclose(payload["gain"], lqr_design(car, (2, 1, 5, 0)).gain,
                               rtol=1e-12)
    poles = np.array(payload["closed_loop_poles"])
    assert poles.shape == (4, 2) and np.all(poles[:, 0] < 0)


def test_design_lqr_uses_the_vehicle_options(capsys, car):
    payload = cli_json(["design", "lqr", "--ms", "900", "--ks", "40000"], capsys)
    want = lqr_design(car.replace(ms=900.0, ks=40000.0), (2, 1, 5, 0)).gain
    np.testing.assert_allclose(payload["gain"], want, rtol=1e-12)


def test_design_fslqr_json(capsys):
    payload = cli_json(["design", "fslqr", *FAST_FSLQR, "--seed", "0"], capsys)
    assert {"controller", "weights", "gain", "closed_loop_poles", "objective",
            "constraint_residual"} <= set(payload)
    k = np.array(payload["gain"])
    assert abs(payload["constraint_residual"]) <= 1e-6 * abs(k[2])
    assert payload["objective"] == pytest.approx(fslqr_objective(k), rel=1e-12)
    assert payload["lower"] == [1, 1, 1, 0] and payload["upper"] == [1, 1e4, 1e4, 0]


@pytest.mark.parametrize("name", CONTROLLERS)
def test_analyze_json(capsys, car, name):
    payload = cli_json(["analyze", "--controller", name, "--road-class", "C",
                        "--speed-kmh", "35"], capsys)
    assert set(payload["rms"]) == {"swsc", "dtlc", "acc", "force"}
    exact = stationary_stats(make_controller(name, car), RandomRoad("C", 35.0), car=car,
                             noise=SensorNoise()).mean_rms()
    for key, value in payload["rms"].items():
        assert value == pytest.approx(exact[key], rel=1e-12)
    assert payload["controller"] == name
    if name == "passive":
        assert payload["improvement_over_passive"] == {"swsc": 0, "dtlc": 0, "acc": 0}
    else:
        assert payload["improvement_over_passive"]["acc"] > 50  # the point of the paper


def test_simulate_json_equals_the_library(capsys, car):
    payload = cli_json(["simulate", "--controller", "pid", "--road", "random",
                        "--duration", "1", "--samples", "2", "--seed", "3"], capsys)
    assert set(payload["rms"]) == set(payload["peak"]) == {"swsc", "dtlc", "acc", "force"}
    res = simulate(make_controller("pid", car), RandomRoad("C", 35.0), car=car, duration=1.0,
                   samples=2, seed=3, ranges=PAPER_RANGES, record="stats")
    for key in payload["rms"]:
        assert payload["rms"][key] == pytest.approx(res.mean_rms()[key], rel=1e-12)
        assert payload["peak"][key] == pytest.approx(res.mean_peak()[key], rel=1e-12)
    assert payload["within_limits"] is True and payload["diverged"] == 0


def test_simulate_writes_csv(capsys, tmp_path):
    path = tmp_path / "bump.csv"
    code, out, err = run_cli(["simulate", "--controller", "lqr", "--road", "bump",
                          "--duration", "0.5", "--csv", str(path)], capsys)
    assert code == 0, err
    assert f"wrote {path}" in out
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table.shape == (500, 9)
    assert np.max(table[:, -1]) == pytest.approx(0.05, rel=1e-3)  # the bump's height


def test_simulate_writes_plot(capsys, tmp_path):
    path = tmp_path / "bump.png"
    code, out, err = run_cli(["simulate", "--controller", "fslqr", "--road", "bump",
                          "--duration", "0.5", "--plot", str(path)], capsys)
    assert code == 0, err
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_allow_unstable_runs_and_counts_diverged_cars(capsys):
    bad = ["simulate", "--controller", "pid", "--gains", "0,-80000,0", "--road", "bump",
           "--duration", "10", "--samples", "2"]
    code, out, err = run_cli(bad, capsys)
    assert code == 2 and "does not stabilise" in err and "--allow-unstable" in err
    payload = cli_json(bad + ["--allow-unstable"], capsys)
    assert payload["diverged"] == 2


def test_help_has_an_example(capsys):
    code, out, _ = run_cli(["analyze", "--help"], capsys)
    assert code == 0 and "Example" in out and "--road-class" in out


BAD = [
    (["design", "lqr", "--ms", "-962"], "ms must be within"),
    (["design", "lqr", "--ms", "0"], "ms must be within"),
    (["design", "lqr", "--mu", "-1"], "mu must be within"),
    (["design", "lqr", "--ks", "0"], "ks must be within"),
    (["design", "lqr", "--kt", "-100"], "kt must be within"),
    (["design", "lqr", "--cs", "-1095"], "cs must be within"),
    (["design", "lqr", "--ct", "-1"], "ct must be within"),
    (["design", "lqr", "--ms", "nan"], "ms must be finite; got nan"),
    (["design", "lqr", "--weights", "nan,1,1,1"], "'--weights': numbers must be finite"),
    (["design", "lqr", "--weights", "1,1,1"], "'--weights': expected 4 comma-separated"),
    (["design", "lqr", "--weights", "1,1,0,0"], "make the Riccati equation unsolvable"),
    (["design", "lqr", "--weights", "2,-1,5,0"], r"weights[1] must be >= 0"),
    (["design", "fslqr", "--lower", "10,1,1,0", "--upper", "1,1e4,1e4,1e4"],
     "lower <= upper; got lower[0] = 10 > upper[0] = 1"),
    (["design", "fslqr", "--upper", "1e4,nan,1e4,1e4"], "'--upper': numbers must be finite"),
    (["analyze", "--controller", "lqr", "--road-class", "Z"], "'--road-class'"),
    (["analyze", "--controller", "passive", "--speed-kmh", "-35"],
     "speed_kmh must be within"),
    (["analyze", "--controller", "passive", "--speed-kmh", "nan"], "speed_kmh must be finite"),
    (["analyze", "--controller", "fslqr", "--weights", "1,1,1,nan"], "'--weights'"),
    (["analyze", "--controller", "pid", "--gains", "0,-80000,0"],
     "controller 'pid' does not stabilise"),
    (["analyze", "--controller", "skyhook2"], "'--controller'"),
    (["analyze", "--controller", "passive", "--acc-noise", "-1"], "acc_noise must be within"),
    (["analyze", "--controller", "passive", "--dt", "nan"], "dt must be finite"),
    (["simulate", "--controller", "passive", "--duration", "1.0005"],
     "duration must be a whole number of time steps"),
    (["simulate", "--controller", "passive", "--samples", "0"],
     "samples must be an integer >= 1; got 0"),
    (["simulate", "--controller", "passive", "--seed", "-1"], "seed must be an integer >= 0"),
    (["simulate", "--controller", "passive", "--ms-range", "974,950"],
     "ms range must have low <= high"),
    (["simulate", "--controller", "passive", "--road", "bump", "--bump-length", "0"],
     "length must be within"),
    (["simulate", "--controller", "lqr", "--gains", "1,2,3"], "gains apply to pid, sh-continuous, groundhook, hybrid, not to 'lqr'"),
]


@pytest.mark.parametrize("argv, message", BAD, ids=[" ".join(a[:4]) for a, _ in BAD])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = run_cli(argv, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("suspensim: error: ")
    assert message in lines[0]
    assert "Traceback" not in err and out == ""


@pytest.mark.parametrize("text, message", [
    ("mass = 900\n", "unknown vehicle parameter(s) ['mass']"),
    ("[vehicle]\nks = -1\n", "ks must be within"),
])
def test_bad_vehicle_file(capsys, tmp_path, text, message):
    path = tmp_path / "car.toml"
    path.write_text(text)
    code, _, err = run_cli(["design", "lqr", "--vehicle", str(path)], capsys)
    assert code == 2 and err.count("\n") == 1 and message in err
    code, _, err = run_cli(["design", "lqr", "--vehicle", str(tmp_path / "none.toml")], capsys)
    assert code == 2 and "does not exist" in err


@pytest.mark.slow
def test_installed_script(car):
    assert SCRIPT.exists(), SCRIPT
    good = subprocess.run([str(SCRIPT), "design", "lqr", "--weights", "2,1,5,0", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert good.returncode == 0, good.stderr
    payload = json.loads(good.stdout)
    assert set(payload) == {"controller", "weights", "gain", "closed_loop_poles"}
    np.testing.assert_allclose(payload["gain"], lqr_design(car, (2, 1, 5, 0)).gain, rtol=1e-12)
    bad = subprocess.run([str(SCRIPT), "analyze", "--controller", "lqr", "--ms", "nan"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert bad.stderr == ("suspensim: error: ms must be finite; got nan (allowed: [10, 50000] "
                          "kg, the sprung mass on one wheel, motorbike to loaded truck)\n")
    assert bad.stdout == ""


def test_a_compile_is_announced_on_stderr_and_a_cached_kernel_is_not(capsys, monkeypatch):
    """A fresh install's first simulation compiles for 20-50 s: it says so, once, first."""
    import suspensim._kernel as kernel
    from suspensim.cli import _compile_notice

    kernel.set_compile_notice(_compile_notice)
    try:
        monkeypatch.setattr(kernel, "compiled_on_disk", lambda: True)
        kernel._notice_compile()  # loaded from the disk cache: nothing to say
        assert capsys.readouterr().err == ""
        monkeypatch.setattr(kernel, "compiled_on_disk", lambda: False)
        kernel._notice_compile()
        kernel._notice_compile()  # the second kernel's compile is the same wait
        err = capsys.readouterr().err
        assert err.count("compiling the simulation kernel") == 1
    finally:
        kernel.set_compile_notice(None)


def test_a_refusal_on_a_fresh_install_is_still_one_line(capsys, monkeypatch):
    """The notice comes when the kernel compiles, so input refused before it has none."""
    import suspensim._kernel as kernel

    monkeypatch.setattr(kernel, "compiled_on_disk", lambda: False)
    code, _, err = run_cli(["simulate", "--controller", "passive", "--speed-kmh", "-1"], capsys)
    kernel.set_compile_notice(None)
    assert code == 2
    assert err.count("\n") == 1 and "compiling" not in err


def test_the_kernel_knows_whether_its_code_is_cached():
    from suspensim._kernel import compiled_on_disk

    for cars in (8, 2):  # the lane kernel and the narrow one
        simulate(Passive(), RandomRoad("C", 35.0), duration=0.01, samples=cars, record="stats")
    assert compiled_on_disk() is True
