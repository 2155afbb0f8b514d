"""The passive suspension: no actuator force."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..law import DiscreteLaw
from .base import Controller

__all__ = ["Passive"]


@dataclass(frozen=True)
class Passive(Controller):
    """``u = 0``: the spring and damper alone (the baseline of Table 4)."""

    name = "passive"

    def law(self, dt: float) -> DiscreteLaw:
        return DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)),
                           np.zeros((1, 2)), "sensors", dt)
