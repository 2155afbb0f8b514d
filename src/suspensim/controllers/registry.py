"""Controllers by name, built from the paper's Table 2 unless told otherwise."""

from __future__ import annotations

from .._checks import SuspensionError, check_choice, check_vector
from ..vehicle import QuarterCar
from .base import Controller
from .fslqr import FSLQR, PAPER_FSLQR_WEIGHTS
from .h2 import H2FSLQR
from .lqg import LQG
from .lqr import PAPER_LQR_WEIGHTS, FullStateLQR
from .passive import Passive
from .pid import PAPER_PID_GAINS, PID
from .robust import RobustFSLQR
from .skyhook import Skyhook

__all__ = ["CONTROLLER_NAMES", "make_controller"]

#: The family of each name; every family designs itself on a car with ``designed``.
_FAMILIES = {"passive": Passive, "lqr": FullStateLQR, "fslqr": FSLQR, "pid": PID,
             "h2": H2FSLQR, "robust": RobustFSLQR, "skyhook": Skyhook, "lqg": LQG}
#: The controller families reachable by name (CLI, studies, web app).
CONTROLLER_NAMES = tuple(_FAMILIES)
#: Those whose ``weights`` are LQR weights: of the gain (lqr, fslqr, lqg) or of the cost.
_WEIGHTED = ("lqr", "fslqr", "h2", "robust", "skyhook", "lqg")


def make_controller(name: str, car: QuarterCar, *, weights=None, gains=None) -> Controller:
    """The named controller designed on ``car``.

    Parameters
    ----------
    name : {"passive", "lqr", "fslqr", "pid", "h2", "robust", "skyhook", "lqg"}
    weights : sequence of 4 floats, optional
        LQR weights (q1..q4): of the gain for "lqr", "fslqr", "lqg"; of the H2 cost that
        "h2", "robust" (worst case over the corners of Table 1) and "skyhook" are tuned
        to, on the class-C road at 35 km/h. Default Table 2's LQR weights (FSLQR's for
        "fslqr").
    gains : sequence of 3 floats, optional
        (Kp, Ki, Kd) for "pid"; default Table 2's.
    """
    check_choice("controller", name, CONTROLLER_NAMES)
    if weights is not None and name not in _WEIGHTED:
        raise SuspensionError(f"weights apply to {', '.join(_WEIGHTED)}, not to {name!r}",
                              argument="weights")
    if gains is not None and name != "pid":
        raise SuspensionError(f"gains apply to pid, not to {name!r}", argument="gains")
    family = _FAMILIES[name]
    if name == "passive":
        return family.designed(car)
    if name == "pid":
        return family.designed(car, gains=PAPER_PID_GAINS if gains is None else gains)
    default = PAPER_FSLQR_WEIGHTS if name == "fslqr" else PAPER_LQR_WEIGHTS
    q = tuple(check_vector("weights", default if weights is None else weights, 4))
    return family.designed(car, weights=q)
