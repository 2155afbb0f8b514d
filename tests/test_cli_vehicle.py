"""``analyze`` and ``simulate`` of a half and a full car from a vehicle file."""

from pathlib import Path

import numpy as np
import pytest

from conftest import cli_json, run_cli
from suspensim import RandomRoad
from suspensim.bodies import load_vehicle
from suspensim.sensors import DEFAULT_NOISE
from suspensim.bodyloop import body_closed_loop, stationary_rms
from suspensim.bodysim import body_lqr_weights
from suspensim.controllers.body_lqr import body_lqr_design

VEHICLES = Path(__file__).parents[1] / "examples" / "vehicles"
FULL, HALF = str(VEHICLES / "full.toml"), str(VEHICLES / "half.toml")


def test_analyze_full_car_keys_rms_by_signal_name(capsys):
    p = cli_json(["analyze", "--controller", "lqr", "--vehicle", FULL, "--speed-kmh", "100"],
                 capsys)
    car = load_vehicle(FULL)
    gain = body_lqr_design(car, body_lqr_weights((2.0, 1.0, 5.0, 0.0))).gain
    # the command's loop: the sensors' noise on (LQR reads none of them)
    exact = stationary_rms(body_closed_loop(car, RandomRoad("C", 100.0), gain=gain,
                                            noise=DEFAULT_NOISE))
    assert p["model"] == "full" and p["rms_instant"] == "continuous"
    for k in ("swsc_fl", "dtlc_rr", "acc", "pitch_acc", "roll_acc", "acc_fl", "force_fl"):
        assert p["rms"][k] == pytest.approx(exact[k], rel=1e-12)
    assert "road_height_fl" not in p["rms"] and "force_fl" not in p["improvement_over_passive"]
    assert p["improvement_over_passive"]["acc"] > 50
    # 2.7 m at 100 km/h and 1 ms: 97.2 steps
    assert p["wheelbase_delay"] == {"steps": 97, "fraction": pytest.approx(0.2)}


def test_speed_sets_the_wheelbase_delay(capsys):
    slow = cli_json(["analyze", "--controller", "passive", "--vehicle", HALF,
                     "--speed-kmh", "50"], capsys)
    fast = cli_json(["analyze", "--controller", "passive", "--vehicle", HALF,
                     "--speed-kmh", "120"], capsys)
    car = load_vehicle(HALF)
    for p, v in ((slow, 50 / 3.6), (fast, 120 / 3.6)):
        d = p["wheelbase_delay"]
        assert d["steps"] + d["fraction"] == pytest.approx(car.wheelbase / v / 1e-3)
    assert slow["rms"]["pitch_acc"] != fast["rms"]["pitch_acc"]


def test_simulate_half_car_monte_carlo_beside_the_exact_rms(capsys):
    p = cli_json(["simulate", "--controller", "passive", "--vehicle", HALF, "--speed-kmh",
                  "80", "--samples", "6", "--duration", "15", "--seed", "3"], capsys)
    assert p["model"] == "half" and p["samples"] == 6 and p["start"] == "stationary"
    for k in ("swsc_f", "dtlc_r", "acc", "pitch_acc", "acc_f"):
        # 6 cars x 15 s at 80 km/h: the RMS's sampling error is a few per cent
        assert abs(p["relative_error"][k]) < 0.08, (k, p["relative_error"][k])
    assert p["rms"]["force_f"] == 0.0


def test_simulate_full_car_lqr_identical_tracks_does_not_roll(capsys):
    p = cli_json(["simulate", "--controller", "lqr", "--vehicle", FULL, "--tracks",
                  "identical", "--duration", "2", "--samples", "2", "--start", "rest"], capsys)
    assert p["tracks"] == "identical"
    assert p["rms_at_samples"]["roll_acc"] < 1e-9 * p["rms_at_samples"]["acc"]
    # over all time, the round-off of the step integral of the summed s s'
    assert p["rms"]["roll_acc"] < 1e-5 * p["rms"]["acc"]
    assert np.isclose(p["rms"]["swsc_fl"], p["rms"]["swsc_fr"], rtol=1e-9)


def test_simulate_full_car_bump_on_one_side_rolls_on_both_does_not(capsys):
    base = ["simulate", "--controller", "lqr", "--vehicle", FULL, "--road", "bump",
            "--speed-kmh", "60", "--duration", "1.5"]
    one = cli_json(base + ["--bump-side", "left"], capsys)
    both = cli_json(base, capsys)
    assert one["road"] == "bump" and one["bump_side"] == "left" and both["bump_side"] == "both"
    assert "exact_rms" not in one and "road_class" not in one
    assert one["rms"]["roll_acc"] > 0.1 * one["rms"]["pitch_acc"] > 0
    assert both["rms_at_samples"]["roll_acc"] < 1e-9 * both["rms_at_samples"]["pitch_acc"]
    # over all time, the round-off of the step integral of the summed s s' (the square
    # root of a cancellation: 2e-6 of pitch with numpy 2.4 / scipy 1.17, as the
    # identical-tracks test above allows)
    assert both["rms"]["roll_acc"] < 1e-5 * both["rms"]["pitch_acc"]
    assert one["peak"]["swsc_fr"] < 0.5 * one["peak"]["swsc_fl"]
    code, out, err = run_cli(base + ["--bump-side", "middle"], capsys)
    assert code == 2 and "--bump-side" in err and "middle" in err


@pytest.mark.parametrize("argv,flag", [
    (["analyze", "--controller", "lqg", "--vehicle", FULL], "--controller"),
    (["simulate", "--controller", "pid", "--vehicle", HALF], "--controller"),
    (["analyze", "--controller", "lqr", "--vehicle", HALF, "--ms", "300"], "--ms"),
    (["simulate", "--controller", "lqr", "--vehicle", HALF, "--ms-range", "900,950"],
     "--ms-range"),
    (["simulate", "--controller", "lqr", "--vehicle", HALF, "--road", "profile"], "--road"),
    (["simulate", "--controller", "lqr", "--vehicle", HALF, "--damper", "semi-active"],
     "--damper"),
    (["simulate", "--controller", "lqr", "--vehicle", FULL, "--bump-stops"], "--bump-stops"),
    (["simulate", "--controller", "lqr", "--vehicle", FULL, "--rate-limit", "1e5"],
     "--rate-limit"),
    (["analyze", "--controller", "lqr", "--vehicle", FULL, "--damper", "semi-active"],
     "--damper"),
    (["simulate", "--controller", "lqr", "--vehicle", FULL, "--force-limit", "900"],
     "--force-limit"),
])
def test_what_does_not_run_on_a_whole_car_is_refused_in_one_line(argv, flag, capsys):
    code, out, err = run_cli(argv, capsys)
    assert code == 2 and out == ""
    assert flag in err and len(err.strip().splitlines()) == 1, err


def test_frequency_half_car_has_the_wheelbase_filter_nulls(tmp_path, capsys):
    # a = b, equal axles: the rear wheel's road, (a+b)/V later, cancels the front's heave
    # at f = V / (2 (a+b)) and its pitch at f = V / (a+b) (a hand derivation: heave goes
    # with 1 + e^{-j w tau}, pitch with 1 - e^{-j w tau})
    path = tmp_path / "sym.toml"
    path.write_text('model = "half"\nms = 500.0\niy = 700.0\na = 1.3\nb = 1.3\nmu = 40.0\n'
                    'ks = 25000.0\ncs = 1500.0\nkt = 190000.0\n')
    v = 72.0 / 3.6
    p = cli_json(["frequency", "--controller", "passive", "--controller", "lqr", "--vehicle",
                  str(path), "--speed-kmh", "72", "--fmin", repr(v / 5.2), "--fmax",
                  repr(v / 2.6), "--points", "2"], capsys)
    assert p["model"] == "half" and p["road_input"] == "height"
    for name in ("passive", "lqr"):
        m = p["magnitude"][name]
        assert set(m) >= {"swsc_f", "acc", "pitch_acc", "acc_r"}
        assert m["acc"][0] < 1e-6 * m["acc"][1]
        assert m["pitch_acc"][1] < 1e-6 * m["pitch_acc"][0]


def test_frequency_refusals(capsys):
    for argv, flag in [(["frequency", "--speed-kmh", "80"], "--speed-kmh"),
                       (["frequency", "--controller", "pid", "--vehicle", FULL],
                        "--controller"),
                       (["frequency", "--vehicle", FULL, "--road-input", "velocity"],
                        "--road-input")]:
        code, _, err = run_cli(argv, capsys)
        assert code == 2 and flag in err, err


def test_design_lqr_of_a_whole_car_keys_the_gain_by_force_and_state(capsys):
    for name in ("half.toml", "full.toml"):
        path = VEHICLES / name
        out = cli_json(["design", "lqr", "--vehicle", str(path), "--weights", "3,1,4,0.001",
                        "--json"], capsys)
        car = load_vehicle(path)
        want = body_lqr_design(car, body_lqr_weights((3, 1, 4, 0.001)))
        assert out["model"] == car.model
        assert set(out["gain"]) == {f"force_{c}" for c in car.corners}
        for row, force in zip(want.gain, out["gain"]):
            assert list(out["gain"][force].values()) == pytest.approx(row.tolist(), rel=1e-12)
        assert out["weights"][f"force_{car.corners[0]}"] == 0.001
        assert all(re < 0 for re, _ in out["closed_loop_poles"])


def test_design_lqr_of_a_whole_car_refuses_the_quarter_car_options(capsys):
    code, _, err = run_cli(["design", "lqr", "--vehicle", str(VEHICLES / "full.toml"),
                            "--ms", "300"], capsys)
    assert code == 2 and "--ms" in err and "Traceback" not in err


def test_whole_car_commands_take_noise_lag_and_comfort(capsys):
    """analyze and simulate of a whole car: RMS over all time beside the samples, noise on
    every sensor (the measured signals' RMS grows by the noise's own), a lag, ISO 2631."""
    base = ["--controller", "lqr", "--vehicle", HALF, "--speed-kmh", "80"]
    quiet = cli_json(["analyze", *base, "--no-noise"], capsys)
    noisy = cli_json(["analyze", *base, "--acc-noise", "0.05"], capsys)
    assert quiet["rms_instant"] == "continuous" and quiet["noise"] is False
    assert noisy["rms"]["acc_measured_f"] ** 2 == pytest.approx(
        quiet["rms"]["acc_measured_f"] ** 2 + 0.05**2, rel=1e-9)
    assert noisy["rms"]["acc"] == pytest.approx(quiet["rms"]["acc"], rel=1e-12)
    assert quiet["rms"]["acc"] != quiet["rms_at_samples"]["acc"]
    lagged = cli_json(["analyze", *base, "--actuator-bandwidth", "8"], capsys)
    assert lagged["actuator"]["bandwidth_hz"] == 8.0 and lagged["rms"] != quiet["rms"]
    p = cli_json(["simulate", *base, "--samples", "2", "--duration", "2", "--seed", "1",
                  "--actuator-bandwidth", "30"], capsys)
    assert p["rms_instant"] == "continuous" and "acc_weighted" in p["rms"]
    assert p["comfort"]["aw"] > 0 and p["actuator"]["bandwidth_hz"] == 30.0
    assert set(p["exact_rms"]) == set(p["rms"])


@pytest.mark.parametrize("name", ["fslqr", "h2"])
def test_design_of_the_finite_state_law_of_a_whole_car_is_what_analyze_runs(name, capsys):
    from suspensim.bodysim import body_description
    from suspensim.controllers import make_controller
    from suspensim.vehicle import PAPER_VEHICLE

    out = cli_json(["design", name, "--vehicle", HALF, "--json"], capsys)
    want = body_description(make_controller(name, PAPER_VEHICLE), load_vehicle(HALF), 1e-3)
    assert out["model"] == "half" and out["method"] == name
    assert out["reads"] == ["travel_measured_f", "travel_measured_r", "acc_measured_f",
                            "acc_measured_r"]
    assert out["cost"] == pytest.approx(want["cost"], rel=1e-12)
    assert out["lqr_cost"] <= out["cost"] * 1.2 and out["cost"] < out["passive_cost"]
    analyzed = cli_json(["analyze", "--controller", name, "--vehicle", HALF, "--json"], capsys)
    assert analyzed["gains"] == out["gains"]


@pytest.mark.parametrize("argv, flag", [
    (["design", "fslqr", "--vehicle", HALF, "--seed", "3"], "--seed"),
    (["design", "h2", "--vehicle", HALF, "--structure", "output"], "--structure"),
    (["design", "h2", "--vehicle", HALF, "--speed-kmh", "60"], "--speed-kmh"),
])
def test_design_of_a_whole_car_refuses_the_quarter_cars_design_options(argv, flag, capsys):
    code, out, err = run_cli(argv, capsys)
    assert code == 2 and out == "" and flag in err and len(err.strip().splitlines()) == 1


#: The full car's loop outputs in order, written out here rather than read from the code:
#: SWSc and DTLc at every corner, the body's accelerations, the body at every corner, the
#: forces, the travel sensors, the three accelerometers (FL, FR, RL) and the road heights.
FULL_COLUMNS = tuple(
    [f"{k}_{c}" for k in ("swsc", "dtlc") for c in ("fl", "fr", "rl", "rr")]
    + ["acc", "pitch_acc", "roll_acc"]
    + [f"{k}_{c}" for k in ("acc", "force", "travel_measured") for c in ("fl", "fr", "rl", "rr")]
    + ["acc_measured_fl", "acc_measured_fr", "acc_measured_rl"]
    + [f"road_height_{c}" for c in ("fl", "fr", "rl", "rr")])

BUMP = ["simulate", "--controller", "lqr", "--vehicle", FULL, "--road", "bump",
        "--speed-kmh", "60", "--duration", "1", "--samples", "2", "--seed", "5"]


def _read_csv(path):
    header = path.read_text().splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


def test_full_car_csv_on_a_one_side_bump_is_the_librarys_series(tmp_path, capsys):
    from suspensim import Bump, simulate
    from suspensim.bodies import BodyMassRanges
    from suspensim.controllers import make_controller
    from suspensim.vehicle import PAPER_VEHICLE

    path = tmp_path / "full.csv"
    code, out, err = run_cli(BUMP + ["--bump-side", "left", "--csv", str(path)], capsys)
    assert code == 0, err
    assert out.splitlines()[-1] == f"  wrote {path}"
    header, table = _read_csv(path)
    assert tuple(header) == ("vehicle", "time") + FULL_COLUMNS
    # the command's run, called directly: the LQR designed on the whole car, Table 1's
    # relative spread of the masses, the default noise and comfort
    result = simulate(make_controller("lqr", PAPER_VEHICLE), Bump(speed_kmh=60, side="left"),
                      car=load_vehicle(FULL), duration=1.0, samples=2, seed=5,
                      ranges=BodyMassRanges(), record="series", noise=DEFAULT_NOISE)
    steps = result.time.shape[0]
    assert table.shape == (2 * steps, 2 + len(FULL_COLUMNS))
    np.testing.assert_array_equal(table[:, 0], np.repeat([0, 1], steps))
    np.testing.assert_allclose(table[:, 1], np.tile(result.time, 2), atol=5e-7)
    for j, k in enumerate(FULL_COLUMNS):
        # ten significant digits in the file
        np.testing.assert_allclose(table[:, 2 + j], result.signals[k].ravel(), rtol=1e-9,
                                   atol=1e-12 * np.abs(result.signals[k]).max(), err_msg=k)
    # the file does not change the statistics: the same JSON with and without it
    with_csv = cli_json(BUMP + ["--bump-side", "left", "--csv", str(tmp_path / "b.csv")],
                        capsys)
    assert with_csv == cli_json(BUMP + ["--bump-side", "left"], capsys)


def test_a_left_side_bump_rolls_a_symmetric_full_car_both_sides_do_not(tmp_path, capsys):
    car = load_vehicle(FULL)
    # the example car is symmetric left to right: the same wheels, one track width
    assert car.mu[0] == car.mu[1] and car.mu[2] == car.mu[3]
    series = {}
    for side in ("left", "both"):
        path = tmp_path / f"{side}.csv"
        code, _, err = run_cli(BUMP + ["--bump-side", side, "--csv", str(path)], capsys)
        assert code == 0, err
        header, table = _read_csv(path)
        series[side] = {k: table[:, j] for j, k in enumerate(header)}
    left, both = series["left"], series["both"]
    # the road: the bump (50 mm) under the left wheels only, or under all four
    assert left["road_height_fl"].max() == pytest.approx(0.05, rel=1e-3)
    assert not left["road_height_fr"].any() and not left["road_height_rr"].any()
    np.testing.assert_array_equal(both["road_height_fr"], both["road_height_fl"])
    roll = np.abs(left["roll_acc"]).max()
    assert roll > 0.1 * np.abs(left["pitch_acc"]).max() > 0
    assert np.abs(both["roll_acc"]).max() < 1e-9 * roll


@pytest.mark.parametrize("vehicle, panels", [(FULL, 5), (HALF, 5)])
def test_whole_car_plot_is_a_png_of_its_panels(tmp_path, capsys, vehicle, panels):
    path = tmp_path / "car.png"
    code, out, err = run_cli(["simulate", "--controller", "passive", "--vehicle", vehicle,
                              "--road", "bump", "--duration", "0.5", "--plot", str(path)],
                             capsys)
    assert code == 0, err
    assert f"wrote {path}" in out
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    height = int.from_bytes(data[20:24], "big")
    assert height == round(120 * (panels * 1.9 + 0.6))  # the panels at 1.9 in, 120 dpi


def test_whole_car_files_are_refused_as_the_quarter_cars(tmp_path, capsys):
    code, out, err = run_cli(BUMP + ["--csv", "/dev/full"], capsys)
    assert code == 2 and out == ""
    assert "cannot write '/dev/full'" in err and len(err.strip().splitlines()) == 1
    path = tmp_path / "x.csv"
    code, out, err = run_cli(BUMP + ["--csv", str(path), "--force-limit", "900"], capsys)
    assert code == 2 and out == "" and not path.exists()
    assert "--force-limit" in err and "not on a full car yet" in err
