"""Modes against an eigen-solution of M q'' + C q' + K q = 0 built here, decoupling, names."""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from suspensim import QuarterCar
from suspensim.bodies import FullCar, HalfCar, load_vehicle
from suspensim.modes import modes

from conftest import cli_json, run_cli
from test_bodies import OTHER, UNEVEN

EXAMPLES = Path(__file__).parent.parent / "examples" / "vehicles"


def _springs(car):
    """M, and (stiffness, damping, direction) of every spring: q = [body; wheels]."""
    if isinstance(car, QuarterCar):
        body, M = [[1.0]], [car.ms, car.mu]
        springs = [(car.ks, car.cs, np.array([1.0, -1.0])),
                   (car.kt, car.ct, np.array([0.0, 1.0]))]
        return np.diag(M), springs
    if isinstance(car, HalfCar):
        body, M = [[1.0, car.a], [1.0, -car.b]], [car.ms, car.iy]
    else:
        tf, tr = car.track
        body = [[1.0, car.a, tf / 2], [1.0, car.a, -tf / 2], [1.0, -car.b, tr / 2],
                [1.0, -car.b, -tr / 2]]
        M = [car.ms, car.iy, car.ix]
    nb, nc = len(M), len(body)
    M = np.diag(M + list(car.mu))
    springs = []
    travel = []
    for i in range(nc):
        # the suspension at corner i stretches with z + x_i theta (+ y_i phi) - z_wheel_i
        g = np.zeros(nb + nc)
        g[:nb] = body[i]
        g[nb + i] = -1.0
        travel.append(g)
        springs.append((car.ks[i], car.cs[i], g))
        tyre = np.zeros(nb + nc)
        tyre[nb + i] = 1.0
        springs.append((car.kt[i], car.ct[i], tyre))
    if isinstance(car, FullCar):
        for bar, width, (left, right) in ((car.anti_roll_front, car.track[0], (0, 1)),
                                          (car.anti_roll_rear, car.track[1], (2, 3))):
            springs.append((bar / width**2, 0.0, travel[left] - travel[right]))
    return M, springs


def _reference(car):
    """(frequency Hz, damping ratio) per pole pair, and undamped frequencies, sorted."""
    M, springs = _springs(car)
    K = sum(k * np.outer(g, g) for k, _, g in springs)
    C = sum(c * np.outer(g, g) for _, c, g in springs)
    n = len(M)
    # the pencil [[0, I], [-K, -C]] v = s [[I, 0], [0, M]] v, no inverse of M
    s = scipy.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]]),
                             np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]]))
    s = s[s.imag > 0]
    order = np.argsort(np.abs(s))
    damped = [(abs(p) / (2 * np.pi), -p.real / abs(p)) for p in s[order]]
    undamped = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * np.pi)
    return damped, undamped


CARS = [QuarterCar(), OTHER, HalfCar(), HalfCar(ms=450, iy=700, a=1.0, b=1.6, mu=(30, 45),
        ks=(25000, 21000), cs=(1500, 1000), kt=(180000, 220000), ct=(10, 30)),
        FullCar(), UNEVEN, load_vehicle(EXAMPLES / "full.toml")]


@pytest.mark.parametrize("car", CARS, ids=["paper", "other", "half", "half-uneven", "full",
                                           "full-uneven", "full.toml"])
def test_modes_are_the_eigen_solution_of_m_c_k(car):
    got = modes(car)
    damped, undamped = _reference(car)
    assert len(got) == len(damped)
    np.testing.assert_allclose([m.frequency_hz for m in got], [f for f, _ in damped],
                               rtol=1e-9)
    np.testing.assert_allclose([m.damping_ratio for m in got], [z for _, z in damped],
                               rtol=1e-8)
    np.testing.assert_allclose(sorted(m.undamped_frequency_hz for m in got), undamped,
                               rtol=1e-9)
    # each mode's undamped frequency is its own (damping moves it by a few per cent here)
    for m in got:
        assert m.undamped_frequency_hz == pytest.approx(m.frequency_hz, rel=0.05)


def test_symmetric_half_car_decouples_into_two_quarter_cars():
    """a = b and equal axles: heave is a quarter car of ms/2, pitch one of iy / (2 a^2)."""
    a = 1.35
    car = HalfCar(ms=640.0, iy=980.0, a=a, b=a, mu=40.0, ks=28000.0, cs=1300.0, kt=210000.0,
                  ct=12.0)
    by_name = {}
    for m in modes(car):
        by_name.setdefault(m.name, []).append(m)
    heave, pitch = by_name["heave"][0], by_name["pitch"][0]
    assert abs(heave.shape["pitch"]) < 1e-9 and abs(pitch.shape["heave"]) < 1e-9
    for mode, ms in ((heave, car.ms / 2), (pitch, car.iy / (2 * a**2))):
        quarter = QuarterCar(ms=ms, mu=40.0, ks=28000.0, cs=1300.0, kt=210000.0, ct=12.0)
        body = modes(quarter)[0]
        assert body.name == "heave"
        assert mode.frequency_hz == pytest.approx(body.frequency_hz, rel=1e-10)
        assert mode.damping_ratio == pytest.approx(body.damping_ratio, rel=1e-10)
        assert mode.undamped_frequency_hz == pytest.approx(body.undamped_frequency_hz,
                                                           rel=1e-10)
    assert [m.name for m in modes(car)].count("wheel hop") == 2


@pytest.mark.parametrize("car", [FullCar(), FullCar(a=1.0, b=1.7, track=(1.6, 1.5),
                                                    anti_roll_front=15000.0)],
                         ids=["example", "bars"])
def test_full_car_with_equal_sides_rolls_without_heave_or_pitch(car):
    """Left and right alike: the roll and tramp modes move no heave or pitch, and the
    heave, pitch and hop modes no roll."""
    named = modes(car)
    for m in named:
        if m.name == "roll" or m.name.endswith("tramp"):
            assert abs(m.shape["heave"]) < 1e-9 and abs(m.shape["pitch"]) < 1e-9, m
            assert abs(m.shape["wheel_fl"] + m.shape["wheel_fr"]) < 1e-9
        else:
            assert abs(m.shape["roll"]) < 1e-9, m
            assert abs(m.shape["wheel_fl"] - m.shape["wheel_fr"]) < 1e-9
    assert sorted(m.name for m in named) == sorted(
        ["heave", "pitch", "roll", "front axle hop", "front axle tramp", "rear axle hop",
         "rear axle tramp"])


def test_names_follow_the_shapes():
    assert [m.name for m in modes(QuarterCar())] == ["heave", "wheel hop"]
    half = modes(load_vehicle(EXAMPLES / "half.toml"))
    assert [m.name for m in half] == ["heave", "pitch", "wheel hop R", "wheel hop F"]
    # the heavier rear wheel (40 kg against 35, the same tyre) hops slower
    # a wheel alone on a soft tyre is a wheel hop of that wheel
    car = FullCar(kt=(200000.0, 200000.0, 200000.0, 60000.0))
    assert "wheel hop RR" in [m.name for m in modes(car)]
    # a body with equal ends and a heavy pitch inertia: heave and pitch stay apart
    names = [m.name for m in modes(HalfCar(a=1.2, b=1.5, iy=3000.0))]
    assert sorted(names[:2]) == ["heave", "pitch"]


def test_modes_command(capsys, tmp_path):
    payload = cli_json(["modes", "--vehicle", str(EXAMPLES / "full.toml")], capsys)
    assert payload["model"] == "full"
    assert [set(m) for m in payload["modes"]] == [
        {"name", "frequency_hz", "damping_ratio", "undamped_frequency_hz"}] * 7
    frequencies = [m["frequency_hz"] for m in payload["modes"]]
    assert frequencies == sorted(frequencies)
    assert [m["name"] for m in payload["modes"]][:3] == ["heave", "pitch", "roll"]
    quarter = cli_json(["modes"], capsys)
    assert [m["name"] for m in quarter["modes"]] == ["heave", "wheel hop"]
    code, out, _ = run_cli(["modes"], capsys)
    assert code == 0 and "wheel hop" in out
    bad = tmp_path / "car.toml"
    bad.write_text('model = "full"\nmu = [1, 2]\n')
    code, out, err = run_cli(["modes", "--vehicle", str(bad)], capsys)
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "mu must be one number or 4 (FL, FR, RL, RR); got 2" in err
    # a command that runs the quarter car only says so, in one line
    code, _, err = run_cli(["design", "robust", "--vehicle", str(EXAMPLES / "half.toml")], capsys)
    assert code == 2 and err.count("\n") == 1 and "is a half car" in err
