"""Controllers by name, built from the paper's Table 2 unless told otherwise."""

from __future__ import annotations

from .._checks import SuspensionError, check_choice, check_vector
from ..vehicle import QuarterCar
from .base import Controller
from .fslqr import FSLQR, PAPER_FSLQR_WEIGHTS
from .lqr import PAPER_LQR_WEIGHTS, FullStateLQR
from .passive import Passive
from .pid import PAPER_PID_GAINS, PID

__all__ = ["CONTROLLER_NAMES", "make_controller"]

#: The controller families reachable by name (CLI, studies, web app).
CONTROLLER_NAMES = ("passive", "lqr", "fslqr", "pid")


def make_controller(name: str, car: QuarterCar, *, weights=None, gains=None) -> Controller:
    """The named controller designed on ``car``.

    Parameters
    ----------
    name : {"passive", "lqr", "fslqr", "pid"}
    weights : sequence of 4 floats, optional
        LQR weights (q1..q4) for "lqr" and "fslqr"; default Table 2's for each.
    gains : sequence of 3 floats, optional
        (Kp, Ki, Kd) for "pid"; default Table 2's.
    """
    check_choice("controller", name, CONTROLLER_NAMES)
    if weights is not None and name not in ("lqr", "fslqr"):
        raise SuspensionError(f"weights apply to lqr and fslqr, not to {name!r}")
    if gains is not None and name != "pid":
        raise SuspensionError(f"gains apply to pid, not to {name!r}")
    if name == "passive":
        return Passive()
    if name == "lqr":
        return FullStateLQR.from_weights(car, PAPER_LQR_WEIGHTS if weights is None else weights)
    if name == "fslqr":
        return FSLQR.from_weights(car, PAPER_FSLQR_WEIGHTS if weights is None else weights)
    kp, ki, kd = check_vector("gains", PAPER_PID_GAINS if gains is None else gains, 3)
    return PID(kp=kp, ki=ki, kd=kd)
