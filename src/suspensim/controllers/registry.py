"""Controllers by name, designed for the given car from Table 2 unless told otherwise."""

from __future__ import annotations

import dataclasses

from .._checks import SuspensionError, check_choice, check_vector
from ..vehicle import PAPER_VEHICLE, QuarterCar
from .base import Controller
from .fslqr import FSLQR, GIVEN_WEIGHTS, PAPER_FSLQR_WEIGHTS, PAPER_WEIGHTS
from .h2 import H2FSLQR
from .lqg import LQG
from .lqr import PAPER_LQR_WEIGHTS, FullStateLQR
from .passive import Passive
from .pid import PAPER_PID_GAINS, PID
from .robust import RobustFSLQR
from .skyhook import Skyhook

__all__ = ["CONTROLLER_NAMES", "check_settings", "make_controller"]

#: The family of each name; every family designs itself on a car with ``designed``.
_FAMILIES = {"passive": Passive, "lqr": FullStateLQR, "fslqr": FSLQR, "pid": PID,
             "h2": H2FSLQR, "robust": RobustFSLQR, "skyhook": Skyhook, "lqg": LQG}
#: The controller families reachable by name (CLI, studies, web app).
CONTROLLER_NAMES = tuple(_FAMILIES)
#: Those whose ``weights`` are LQR weights: of the gain (lqr, fslqr, lqg) or of the cost.
_WEIGHTED = ("lqr", "fslqr", "h2", "robust", "skyhook", "lqg")


def check_settings(name: str, *, weights=None, gains=None):
    """Check a controller's name and settings without designing it.

    Returns
    -------
    weights, gains : tuple of float or None
        As given, checked: 4 weights for the weighted families, 3 gains for "pid".

    Raises
    ------
    SuspensionError
        An unknown name, a setting the family does not take, or one of the wrong length.

    Examples
    --------
    >>> check_settings("pid", gains=[0, 8e4, 0])
    (None, (0.0, 80000.0, 0.0))
    """
    check_choice("controller", name, CONTROLLER_NAMES)
    if weights is not None:
        if name not in _WEIGHTED:
            raise SuspensionError(f"weights apply to {', '.join(_WEIGHTED)}, not to {name!r}",
                                  argument="weights")
        weights = check_vector("weights", weights, 4)
    if gains is not None:
        if name != "pid":
            raise SuspensionError(f"gains apply to pid, not to {name!r}", argument="gains")
        gains = check_vector("gains", gains, 3)
    return weights, gains


def make_controller(name: str, car: QuarterCar, *, weights=None, gains=None) -> Controller:
    """The named controller designed on ``car``.

    Parameters
    ----------
    name : {"passive", "lqr", "fslqr", "pid", "h2", "robust", "skyhook", "lqg"}
    weights : sequence of 4 floats, optional
        LQR weights (q1..q4): of the gain for "lqr", "fslqr", "lqg"; of the H2 cost that
        "h2", "robust" (worst case over the corners of Table 1's relative spread about
        ``car``) and "skyhook" are tuned to, on the class-C road at 35 km/h. Default Table
        2's LQR weights, a cost that every family designs its gain on ``car`` for; for
        "fslqr", Table 2's FSLQR weights on the paper's car and weights optimised for
        ``car`` (eq. 15-18, :meth:`FSLQR.optimised`, cached per car) on any other, because
        Table 2's meet K3 + K4 = 0 (eq. 17) only on the paper's car.
    gains : sequence of 3 floats, optional
        (Kp, Ki, Kd) for "pid"; default Table 2's, whatever the car.

    The FSLQR-family laws ("fslqr", "h2", "robust") say where their weights come from in
    ``describe()["weights_source"]``: ``PAPER_WEIGHTS``, ``OPTIMISED_WEIGHTS``,
    ``PAPER_FALLBACK`` or ``GIVEN_WEIGHTS`` of :mod:`suspensim.controllers.fslqr`.
    """
    weights, gains = check_settings(name, weights=weights, gains=gains)
    family = _FAMILIES[name]
    if name == "passive":
        return family.designed(car)
    if name == "pid":
        return family.designed(car, gains=PAPER_PID_GAINS if gains is None else gains)
    if name == "fslqr" and weights is None and car != PAPER_VEHICLE:
        return FSLQR.optimised(car)
    default = PAPER_FSLQR_WEIGHTS if name == "fslqr" else PAPER_LQR_WEIGHTS
    weights = default if weights is None else weights
    controller = family.designed(car, weights=weights)
    if isinstance(controller, FSLQR):
        # Table 2's weights are Table 2's, whoever passed them (the paper's case does)
        controller = dataclasses.replace(
            controller, source=PAPER_WEIGHTS if weights == default else GIVEN_WEIGHTS)
    return controller
