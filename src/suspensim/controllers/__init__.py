"""Controller families: each a design step and the discrete law that runs in the car."""

from .base import Controller, DiscreteLaw
from .fslqr import (
    DEFAULT_LOWER,
    DEFAULT_UPPER,
    FSLQR,
    PAPER_FSLQR_WEIGHTS,
    FSLQRDesign,
    fslqr_design,
    fslqr_objective,
)
from .lqr import PAPER_LQR_WEIGHTS, FullStateLQR, LQRDesign, lqr_design, lqr_weights
from .passive import Passive
from .pid import PAPER_PID_GAINS, PID
from .registry import CONTROLLER_NAMES, make_controller

__all__ = [
    "Controller",
    "DiscreteLaw",
    "Passive",
    "FullStateLQR",
    "LQRDesign",
    "lqr_design",
    "lqr_weights",
    "FSLQR",
    "FSLQRDesign",
    "fslqr_design",
    "fslqr_objective",
    "PID",
    "PAPER_LQR_WEIGHTS",
    "PAPER_FSLQR_WEIGHTS",
    "PAPER_PID_GAINS",
    "DEFAULT_LOWER",
    "DEFAULT_UPPER",
    "CONTROLLER_NAMES",
    "make_controller",
]
