"""Controllers by name: each family's own design, with Table 2's defaults."""

from __future__ import annotations

import numpy as np
import pytest

from suspensim import QuarterCar
from suspensim.controllers import (
    CONTROLLER_NAMES,
    FSLQR,
    LQG,
    PAPER_FSLQR_WEIGHTS,
    PAPER_LQR_WEIGHTS,
    PID,
    FullStateLQR,
    H2FSLQR,
    Passive,
    RobustFSLQR,
    Skyhook,
    make_controller,
)
from suspensim._checks import SuspensionError

CAR = QuarterCar(ms=300.0, mu=40.0)
FAMILIES = {"passive": Passive, "lqr": FullStateLQR, "fslqr": FSLQR, "pid": PID,
            "h2": H2FSLQR, "robust": RobustFSLQR, "skyhook": Skyhook, "lqg": LQG}


def _law(ctrl):
    law = ctrl.law(1e-3)
    return [law.Ac.tobytes(), law.Bc.tobytes(), law.Cc.tobytes(), law.Dc.tobytes()]


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_a_name_gives_its_family_designed_on_the_car(name):
    ctrl = make_controller(name, CAR)
    assert type(ctrl) is FAMILIES[name] and ctrl.name == name
    # Table 2's FSLQR weights hold eq. 17 on the paper's car only: other cars get their own
    own = FSLQR.optimised(CAR) if name == "fslqr" else FAMILIES[name].designed(CAR)
    assert _law(ctrl) == _law(own)


def test_weights_and_gains_reach_the_design():
    q = (3.0, 1.0, 4.0, 1e-6)
    assert make_controller("lqr", CAR, weights=q).design.weights == q
    assert make_controller("fslqr", QuarterCar()).design.weights == PAPER_FSLQR_WEIGHTS
    assert make_controller("fslqr", CAR, weights=PAPER_FSLQR_WEIGHTS).design.weights == \
        PAPER_FSLQR_WEIGHTS
    assert make_controller("lqg", CAR).design.weights == PAPER_LQR_WEIGHTS
    np.testing.assert_array_equal(make_controller("pid", CAR, gains=(1, 2, 3)).gains, (1, 2, 3))
    with pytest.raises(SuspensionError, match="weights apply to"):
        make_controller("pid", CAR, weights=q)
    with pytest.raises(SuspensionError, match="gains apply to pid"):
        make_controller("lqr", CAR, gains=(1, 2, 3))
    with pytest.raises(SuspensionError, match=r"weights must be 4 numbers"):
        make_controller("h2", CAR, weights=(1, 2))
