"""Monte Carlo mass ranges follow the car that is given (issue 11, item 1)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from suspensim import Passive, QuarterCar, RandomRoad, simulate
from suspensim._checks import SuspensionError
from suspensim.analysis import stationary_stats
from suspensim.controllers import robust_design, vehicle_set
from suspensim.sampling import sample_batch
from suspensim.vehicle import (
    DEFAULT_RANGES,
    PAPER_RANGES,
    PAPER_VEHICLE,
    ParameterRanges,
    mass_ranges,
    resolve_ranges,
)

from conftest import run_cli

#: A car far from the paper's (the issue's example).
LIGHT = QuarterCar(ms=300.0, mu=60.0, cs=1000.0, ks=16000.0, kt=190000.0, ct=0.0)
LIGHT_OPTIONS = ["--ms", "300", "--mu", "60", "--cs", "1000", "--ks", "16000",
                 "--kt", "190000", "--ct", "0"]
#: Table 1's half-width over midpoint, from its printed ends (950-974 kg, 110-118 kg).
TABLE1_SPREAD = {"ms": 12.0 / 962.0, "mu": 4.0 / 114.0}


def test_the_default_is_table1_for_the_paper_car_exactly():
    assert DEFAULT_RANGES.about(PAPER_VEHICLE) == PAPER_RANGES
    assert resolve_ranges(DEFAULT_RANGES, PAPER_VEHICLE).ms == (950.0, 974.0)
    assert resolve_ranges(DEFAULT_RANGES, PAPER_VEHICLE).mu == (110.0, 118.0)


@pytest.mark.parametrize("car", [LIGHT, QuarterCar(ms=1500.0, mu=45.0)])
def test_the_default_is_table1s_spread_about_any_car(car):
    r = DEFAULT_RANGES.about(car)
    for name in ("ms", "mu"):
        low, high = getattr(r, name)
        nominal = getattr(car, name)
        assert (low + high) / 2 == pytest.approx(nominal, rel=1e-15)
        assert (high - low) / (2 * nominal) == pytest.approx(TABLE1_SPREAD[name], rel=1e-12)
    assert r.spread == pytest.approx(TABLE1_SPREAD)


def test_simulate_samples_the_masses_about_the_given_car():
    r = simulate(Passive(), RandomRoad(), car=LIGHT, duration=0.1, samples=200, seed=3,
                 record="stats")
    # uniform on 300 (1 +- 12/962) kg and 60 (1 +- 4/114) kg, not on Table 1's 950-974 kg
    assert 300 * (1 - 12 / 962) <= r.ms.min() and r.ms.max() <= 300 * (1 + 12 / 962)
    assert 60 * (1 - 4 / 114) <= r.mu.min() and r.mu.max() <= 60 * (1 + 4 / 114)
    assert r.ms.mean() == pytest.approx(300.0, abs=4 * 3.74 / np.sqrt(3 * 200))
    assert np.ptp(r.ms) > 0.9 * 2 * 300 * 12 / 962
    assert r.settings["ranges"] == DEFAULT_RANGES.about(LIGHT)


def test_explicit_ranges_are_kept_and_must_contain_the_nominal():
    given = ParameterRanges(ms=(280.0, 330.0), mu=(55.0, 70.0))
    assert resolve_ranges(given, LIGHT) is given
    batch = sample_batch(LIGHT, given, 0, range(100))
    assert batch.ms.min() >= 280 and batch.ms.max() <= 330 and batch.ms.max() > 320
    for call in (lambda: simulate(Passive(), RandomRoad(), car=LIGHT, duration=0.1,
                                  ranges=PAPER_RANGES),
                 lambda: vehicle_set(LIGHT, PAPER_RANGES),
                 lambda: robust_design(LIGHT, PAPER_RANGES, structure="output",
                                       outputs=["suspension_travel"])):
        with pytest.raises(SuspensionError, match=r"ms range \(950, 974\) kg must contain "
                           r"the nominal ms = 300 kg") as exc:
            call()
        assert exc.value.argument == "ranges.ms"
    with pytest.raises(SuspensionError, match=r"mu range \(61, 70\) kg must contain the "
                       r"nominal mu = 60 kg") as exc:
        mass_ranges(LIGHT, mu=(61.0, 70.0))
    assert exc.value.argument == "ranges.mu"
    with pytest.raises(SuspensionError, match="ranges must be ParameterRanges") as exc:
        resolve_ranges((950, 974), LIGHT)
    assert exc.value.argument == "ranges"


def test_a_range_not_given_follows_the_car():
    r = mass_ranges(LIGHT, ms=(290.0, 310.0))
    assert r.ms == (290.0, 310.0) and r.mu == DEFAULT_RANGES.about(LIGHT).mu


def test_robust_design_set_is_the_corners_about_the_car():
    cars = vehicle_set(LIGHT)
    low, high = DEFAULT_RANGES.about(LIGHT).ms
    assert sorted(set(cars.ms)) == [low, 300.0, high]


def test_cli_simulate_reports_and_uses_ranges_about_the_car(capsys):
    code, out, err = run_cli(["simulate", "--controller", "passive", *LIGHT_OPTIONS, "--samples",
                          "3", "--duration", "0.5", "--no-comfort", "--json"], capsys)
    assert code == 0, err
    ranges = json.loads(out)["ranges"]
    assert ranges["ms"] == pytest.approx([300 * 950 / 962, 300 * 974 / 962], rel=1e-15)
    assert ranges["mu"] == pytest.approx([60 * 110 / 114, 60 * 118 / 114], rel=1e-15)
    code, _, err = run_cli(["simulate", "--controller", "passive", *LIGHT_OPTIONS,
                        "--ms-range", "950,974"], capsys)
    assert code == 2 and "must contain the nominal ms = 300 kg" in err
    assert err.rstrip().endswith("(--ms-range)")


def test_cli_analyze_reports_the_corners_of_given_ranges(capsys):
    code, out, err = run_cli(["analyze", "--controller", "passive", *LIGHT_OPTIONS,
                          "--ms-range", "290,310", "--mu-range", "55,65", "--json"], capsys)
    assert code == 0, err
    payload = json.loads(out)
    assert payload["ranges"] == {"ms": [290.0, 310.0], "mu": [55.0, 65.0]}
    assert [(c["ms"], c["mu"]) for c in payload["corners"]] == [
        (290.0, 55.0), (290.0, 65.0), (310.0, 55.0), (310.0, 65.0)]
    road = RandomRoad()
    for corner in payload["corners"]:
        car = LIGHT.replace(ms=corner["ms"], mu=corner["mu"])
        exact = stationary_stats(Passive(), road, car=car).mean_rms()
        assert corner["rms"]["acc"] == pytest.approx(exact["acc"], rel=1e-12)
    worst = max(payload["corners"], key=lambda c: c["rms"]["acc"])
    assert payload["worst_corner"]["acc"] == {"rms": worst["rms"]["acc"], "ms": worst["ms"],
                                              "mu": worst["mu"]}
    # the nominal car's own numbers are unchanged by the ranges
    code, plain, _ = run_cli(["analyze", "--controller", "passive", *LIGHT_OPTIONS, "--json"],
                         capsys)
    assert json.loads(plain)["rms"] == payload["rms"] and "corners" not in json.loads(plain)


@pytest.mark.parametrize("argv", [
    ["frequency", "--points", "2"],
    ["design", "lqr"],
    ["design", "fslqr", "--lower", "1,1,1,0", "--upper", "1,1e4,1e4,0"],
])
def test_commands_on_the_nominal_car_refuse_ranges(capsys, argv):
    code, out, err = run_cli([*argv, "--mu-range", "110,118"], capsys)
    assert code == 2 and out == ""
    assert "--mu-range" in err and "takes no mass range" in err


def test_study_default_uncertainty_follows_the_study_car(tmp_path):
    from suspensim.studies import load_study

    path = tmp_path / "s.toml"
    path.write_text('schema_version = 1\nname = "light"\n[vehicle]\nms = 300.0\nmu = 60.0\n'
                    '[simulation]\nsamples = 2\n[[controllers]]\nname = "passive"\n'
                    '[[roads]]\nkind = "bump"\nspeed_kmh = 35.0\n')
    spec = load_study(path).spec
    assert spec.uncertainty[0].ranges == DEFAULT_RANGES.about(QuarterCar(ms=300.0, mu=60.0))
    path.write_text(path.read_text() + '[[uncertainty]]\nlabel = "t1"\nms = [950.0, 974.0]\n')
    with pytest.raises(SuspensionError, match=r"uncertainty\[0\]\.ms: ms range \(950, 974\)"):
        load_study(path)


def test_done_when_simulate_agrees_with_analyze_on_the_light_car(capsys):
    """The issue's check: the random-road RMS of the 300 kg car is that of the exact
    statistics on that car, within the sampling error of a 10 s run."""
    code, out, err = run_cli(["simulate", "--controller", "passive", *LIGHT_OPTIONS, "--road",
                          "random", "--json"], capsys)
    assert code == 0, err
    simulated = json.loads(out)["rms"]
    code, out, err = run_cli(["analyze", "--controller", "passive", *LIGHT_OPTIONS, "--json"],
                         capsys)
    assert code == 0, err
    exact = json.loads(out)["rms"]
    # the sampling error of one 10 s car, from 40 more cars of the same Monte Carlo
    batch = simulate(Passive(), RandomRoad(), car=LIGHT, samples=40, first_vehicle=1,
                     record="stats")
    for k in ("swsc", "dtlc", "acc"):
        ms = batch.rms[k] ** 2
        spread = ms.std(ddof=1)
        assert abs(simulated[k] ** 2 - exact[k] ** 2) < 4 * spread, k
        assert abs(ms.mean() - exact[k] ** 2) < 4 * spread / np.sqrt(ms.size), k
