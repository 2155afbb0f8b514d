"""H2-optimal laws: the design against the LQR floor and FSLQR, output feedback, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from suspensim import QuarterCar
from suspensim.cli import main
from suspensim.controllers import FSLQR
from suspensim.controllers.h2 import (
    H2FSLQR,
    StaticOutputFeedback,
    cached_h2,
    h2_cost,
    h2_design,
    output_family,
)
from suspensim._checks import SuspensimDeprecationWarning, SuspensionError

CAR = QuarterCar()


@pytest.fixture(scope="module")
def design():
    return h2_design(CAR)


def test_h2_design_sits_between_the_lqr_floor_and_fslqr(design):
    # gains ~ 4e4 N/m: a gradient of 5e-5 per N/m moves the cost by 1e-9 per 0.02 % step;
    # the moves below check the minimum itself
    assert design.converged and design.gradient_norm < 5e-5
    assert design.baselines["lqr"] < design.cost < design.baselines["fslqr"]
    ctrl = H2FSLQR(design.gain, CAR, design)
    assert h2_cost(ctrl)[0] == pytest.approx(design.cost, rel=1e-9)
    # a local minimum: every small move of the gains costs more
    for dk in ([200.0, 0.0], [-200.0, 0.0], [0.0, 20.0], [0.0, -20.0]):
        k1, k3 = design.gains + dk
        assert h2_cost(FSLQR(np.array([k1, 0.0, k3, -k3]), CAR))[0] > design.cost


def test_continuous_design_cancels_the_spring_and_is_fragile_when_sampled(design):
    # in continuous time the optimum of this structure is on the stability boundary:
    # K1 -> -ks removes the spring (the cost stays finite because the road of eq. 24
    # has no power below f0). The discrete design, with the delay of eq. 22, stays inside.
    cont = h2_design(CAR, model="continuous")
    assert cont.cost == pytest.approx(design.cost, rel=0.05)
    assert abs(cont.gains[0] + CAR.ks) < 1e-3 * CAR.ks
    assert abs(design.gains[0] + CAR.ks) > 1e-4 * CAR.ks
    assert h2_cost(FSLQR(cont.gain, CAR))[0] > 10 * design.cost


def test_output_feedback_on_travel_and_sprung_velocity():
    d = h2_design(CAR, structure="output", outputs=("suspension_travel", "sprung_velocity"))
    sof = StaticOutputFeedback(d.gains, d.gain_names, d)
    assert h2_cost(sof)[0] == pytest.approx(d.cost, rel=1e-9)
    assert d.baselines["lqr"] <= d.cost < d.baselines["passive"]


def test_errors_name_the_cause():
    with pytest.raises(SuspensionError, match="at least one signal"):
        output_family(())
    with pytest.raises(SuspensionError, match="output must be one of"):
        output_family(("wheel_speed",))
    with pytest.raises(SuspensionError, match="linearly dependent"):
        output_family(("travel_rate", "sprung_velocity", "unsprung_velocity"))
    with pytest.raises(SuspensionError, match="structure must be one of"):
        h2_design(CAR, structure="pid")


def _cli(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_cli_design_h2_prints_the_keys_of_design_lqr_plus_the_cost(capsys):
    code, out, _ = _cli(["design", "lqr", "--json"], capsys)
    lqr_keys = set(json.loads(out))
    code, out, _ = _cli(["design", "h2", "--json"], capsys)
    assert code == 0
    payload = json.loads(out)
    assert lqr_keys | {"cost", "baselines"} <= set(payload)
    assert payload["controller"] == "h2"
    assert payload["cost"] < payload["baselines"]["fslqr"]


def test_cli_infeasible_damping_is_one_line_exit_2(capsys):
    code, out, err = _cli(["design", "h2", "--structure", "output", "--outputs",
                           "suspension_travel", "--min-damping", "0.5"], capsys)
    assert code == 2 and err.startswith("suspensim: error: min_damping = 0.5 is infeasible")
    assert err.count("\n") == 1


def test_designed_shares_the_default_design_and_cached_h2_is_deprecated():
    first = H2FSLQR.designed(CAR)
    assert H2FSLQR.designed(CAR, weights=[2, 1, 5, 0]) is first
    with pytest.warns(SuspensimDeprecationWarning, match="'cached_h2.*H2FSLQR.designed"):
        old = cached_h2(CAR, (2.0, 1.0, 5.0, 0.0))
    assert old is first
    # with options the design is made afresh: here the default max_iter, so the same gains
    fresh = H2FSLQR.designed(CAR, max_iter=200)
    assert fresh is not first and fresh.gain.tobytes() == first.gain.tobytes()


def test_static_output_feedback_designed_is_the_output_structure(design):
    outputs = ("suspension_travel", "sprung_velocity")
    sof = StaticOutputFeedback.designed(CAR, outputs=outputs)
    d = h2_design(CAR, structure="output", outputs=outputs)
    assert sof.outputs == outputs and sof.gains.tobytes() == d.gains.tobytes()
