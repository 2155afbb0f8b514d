"""The passive suspension: no actuator force."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..law import DiscreteLaw
from ..vehicle import PAPER_VEHICLE, QuarterCar
from .base import Controller

__all__ = ["Passive"]


@dataclass(frozen=True)
class Passive(Controller):
    """``u = 0``: the spring and damper alone (the baseline of Table 4)."""

    name = "passive"

    @classmethod
    def designed(cls, car: QuarterCar = PAPER_VEHICLE) -> Passive:
        """The passive car: nothing to design (``car`` is taken as every family takes it)."""
        return cls()

    def law(self, dt: float) -> DiscreteLaw:
        return DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)),
                           np.zeros((1, 2)), "sensors", dt)
