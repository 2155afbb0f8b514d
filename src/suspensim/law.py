"""The discrete linear law that every controller runs in the car, and what it reads."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ._checks import SuspensionError, check_shape, check_time_step

__all__ = ["DiscreteLaw", "Measured"]

#: What a law reads: the ideal plant state ``x`` (4), or the sensors ``ys`` (2) plus noise.
Measured = Literal["state", "sensors"]


@dataclass(frozen=True, eq=False)
class DiscreteLaw:
    """``u[k] = Cc c[k] + Dc m[k]``, ``c[k+1] = Ac c[k] + Bc m[k]``, run every ``dt`` s.

    ``m`` is the plant state (``measures="state"``) or the noisy sensor outputs
    ``[travel, acceleration]`` (``measures="sensors"``), read just before the force
    steps: the acceleration sample carries the force of the step before (eq. 7, ``Ds``),
    so a nonzero ``Dc`` on it is a feed-through, not an algebraic loop.

    A half or a full car's law names what it reads: ``reads`` is a tuple of signal names
    (``measures="state"``: the car's state names, :func:`~suspensim.signals.model_states`,
    all of them in order; ``"sensors"``: the measured signals it reads, such as
    ``travel_measured_fl`` and ``acc_measured_fl``), and it commands one force per corner,
    ``u`` (corners,) in corner order: ``Dc`` is (corners, len(reads)), ``Cc`` (corners,
    nc). ``reads=None`` is the quarter car's law: one force, ``m`` of size 4 or 2.
    """

    Ac: np.ndarray
    Bc: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    measures: Measured
    dt: float
    reads: tuple[str, ...] | None = None

    def __post_init__(self):
        if self.reads is None:
            nu, nm = 1, 4 if self.measures == "state" else 2
        else:
            reads = tuple(str(name) for name in self.reads)
            if not reads:
                raise SuspensionError("reads must name at least one signal", argument="reads")
            object.__setattr__(self, "reads", reads)
            nm = len(reads)
            nu = np.atleast_2d(np.asarray(self.Dc, dtype=float)).shape[0]
        Dc = check_shape("Dc", self.Dc, (nu, nm))
        Ac = np.asarray(self.Ac, dtype=float)
        nc = Ac.shape[0] if Ac.ndim == 2 else 0
        object.__setattr__(self, "Ac", check_shape("Ac", Ac.reshape(nc, nc), (nc, nc)))
        object.__setattr__(self, "Bc", check_shape("Bc", np.reshape(self.Bc, (nc, nm)), (nc, nm)))
        object.__setattr__(self, "Cc", check_shape("Cc", np.reshape(self.Cc, (nu, nc)), (nu, nc)))
        object.__setattr__(self, "Dc", Dc)
        object.__setattr__(self, "dt", check_time_step(self.dt))

    @property
    def n_forces(self) -> int:
        """How many forces the law commands (1 for the quarter car, one per corner)."""
        return self.Dc.shape[0]

    @property
    def n_states(self) -> int:
        return self.Ac.shape[0]
