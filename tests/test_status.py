"""Status that tells the truth: a diverged car is never within limits (issue 11, item 6)."""

from __future__ import annotations

import json

import pytest

from suspensim import RandomRoad, simulate
from suspensim._checks import UnstableDesignError
from suspensim.analysis import stationary_stats
from suspensim.controllers import make_controller
from suspensim.summaries import simulation_summary
from suspensim.vehicle import PAPER_VEHICLE

from conftest import run_cli

#: A PID that pushes with the body's velocity: every car diverges within 10 s.
UNSTABLE = ["--controller", "pid", "--gains", "0,-80000,0"]


def test_every_car_diverged_is_not_within_limits(capsys):
    code, out, err = run_cli(["simulate", *UNSTABLE, "--allow-unstable", "--samples", "3",
                          "--no-comfort", "--json"], capsys)
    assert code == 0, err
    payload = json.loads(out)
    assert payload["within_limits"] is False
    assert payload["diverged"] == 3 and payload["unstable"] == 3
    assert payload["cars_in_mean"] == 0 and payload["rms"]["acc"] is None
    code, out, _ = run_cli(["simulate", *UNSTABLE, "--allow-unstable", "--samples", "3",
                        "--no-comfort"], capsys)
    assert "SWSc and DTLc below 1: NO" in out and "3 car(s) diverged" in out


def test_a_stable_run_counts_every_car():
    ctrl = make_controller("passive", PAPER_VEHICLE)
    road = RandomRoad()
    r = simulate(ctrl, road, duration=0.5, samples=2, record="stats")
    s = simulation_summary("passive", ctrl, r, road=road, samples=2, seed=0, duration=0.5,
                           dt=1e-3, comfort=False)
    assert s["within_limits"] is True
    assert (s["diverged"], s["unstable"], s["cars_in_mean"]) == (0, 0, 2)


def test_only_a_simulation_suggests_allow_unstable(capsys):
    ctrl = make_controller("pid", PAPER_VEHICLE, gains=(0, -80000, 0))
    with pytest.raises(UnstableDesignError) as exc:
        stationary_stats(ctrl, RandomRoad())
    assert "allow_unstable" not in str(exc.value) and exc.value.argument == "controller"
    with pytest.raises(UnstableDesignError, match="allow_unstable=True") as exc:
        simulate(ctrl, RandomRoad(), duration=0.1)
    assert exc.value.argument == "allow_unstable"
    code, _, err = run_cli(["analyze", *UNSTABLE], capsys)
    assert code == 2 and "does not stabilise" in err and "allow" not in err
    code, _, err = run_cli(["simulate", *UNSTABLE, "--duration", "0.1"], capsys)
    assert code == 2 and err.rstrip().endswith("(--allow-unstable)")
    # the frequency and design commands take no such option, and suggest none
    for argv in (["frequency", "--controller", "pid", "--points", "2"],
                 ["design", "lqr", "--weights", "1,1,1,0"]):
        code, _, err = run_cli(argv, capsys)
        assert "allow" not in err
