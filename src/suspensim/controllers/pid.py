"""PID on the sprung-mass acceleration (Table 2), with set-point 0."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._checks import check_finite, check_nonnegative, check_positive, check_vector
from ..law import DiscreteLaw
from ..vehicle import PAPER_VEHICLE, QuarterCar
from .base import Controller
from .parameters import Parameter

__all__ = ["PID", "PAPER_PID_GAINS", "PID_GAIN_UNITS"]

#: Table 2: Kp, Ki, Kd.
PAPER_PID_GAINS = (0.0, 80_000.0, 0.0)

#: Units of Kp, Ki, Kd. The error is the body acceleration (m/s^2), so Kp is a force per
#: acceleration, Ki per velocity (the integral of acceleration) and Kd per jerk; Table 2
#: labels all three N s/m, which holds for Ki only.
PID_GAIN_UNITS = ("N/(m/s^2)", "N s/m", "N s^3/m")


@dataclass(frozen=True)
class PID(Controller):
    """``u = Kp e + Ki int(e) + Kd de/dt`` with ``e = 0 - acc``, read from the accelerometer.

    With Table 2's gains (Kp = Kd = 0) this is ``u = -Ki zs'``: a sky-hook damper of
    Ki N s/m on the body's absolute velocity.

    Parameters
    ----------
    kp, ki, kd : float
        Gains; units :data:`PID_GAIN_UNITS`: N/(m/s^2), N s/m (Ki acts on the integral
        of acceleration, a velocity) and N s^3/m (Kd acts on its derivative, a jerk).
    leak_hz : float
        Corner frequency of the integrator's leak, Hz. A pure integrator of a measured
        acceleration has a mode at z = 1 that no feedback moves: any sensor noise or bias
        makes it drift without bound, and the closed loop has no stationary statistics.
        The default 0.05 Hz (below the road's 0.0628 Hz cut-off and the 1 Hz body mode)
        keeps it bounded while acting as an integrator over the band that matters.
        0 gives the pure integrator, for simulation only.
    derivative_filter_hz : float
        Corner of the first-order filter on the derivative term, Hz.
    """

    kp: float = 0.0
    ki: float = 80_000.0
    kd: float = 0.0
    leak_hz: float = 0.05
    derivative_filter_hz: float = 50.0
    name = "pid"

    @classmethod
    def parameters(cls) -> tuple[Parameter, ...]:
        # Kp on acc, Ki on its integral (a velocity), Kd on its derivative (a jerk)
        return (Parameter("gains", ("Kp", "Ki", "Kd"), PID_GAIN_UNITS,
                          PAPER_PID_GAINS, -1e9, 1e9,
                          "Gains on the sprung-mass acceleration, set-point 0 (Table 2)."),)

    def __post_init__(self):
        for key in ("kp", "ki", "kd"):
            object.__setattr__(self, key, check_finite(key, getattr(self, key)))
        object.__setattr__(self, "leak_hz", check_nonnegative("leak_hz", self.leak_hz))
        object.__setattr__(self, "derivative_filter_hz",
                           check_positive("derivative_filter_hz", self.derivative_filter_hz))

    @classmethod
    def designed(cls, car: QuarterCar = PAPER_VEHICLE, *, gains=PAPER_PID_GAINS) -> PID:
        """The PID of ``gains`` (Kp, Ki, Kd): chosen, not designed, so ``car`` is not read."""
        kp, ki, kd = check_vector("gains", gains, 3)
        return cls(kp=kp, ki=ki, kd=kd)

    @property
    def gains(self) -> tuple[float, float, float]:
        return (self.kp, self.ki, self.kd)

    def law(self, dt: float) -> DiscreteLaw:
        # measurement m = [travel, acc]; error e = -acc.
        # states: integral I[k] (sum of e over past steps, leaky), then for the derivative
        # the filtered derivative d[k-1] and the last error e[k-1].
        leak = math.exp(-2.0 * math.pi * self.leak_hz * dt)
        Bc, Cc = [], []
        Dc = np.array([[0.0, -self.kp]])
        if self.ki != 0.0:
            Bc.append([0.0, -dt])
            Cc.append(self.ki)
        if self.kd != 0.0:
            alpha = math.exp(-2.0 * math.pi * self.derivative_filter_hz * dt)
            beta = (1.0 - alpha) / dt
            # d[k] = alpha d[k-1] + beta (e[k] - e[k-1])
            Bc += [[0.0, -beta], [0.0, -1.0]]
            Cc += [self.kd * alpha, -self.kd * beta]
            Dc = Dc + np.array([[0.0, -self.kd * beta]])
        n = len(Cc)
        A = np.zeros((n, n))
        if self.ki != 0.0:
            A[0, 0] = leak
        if self.kd != 0.0:
            i = 1 if self.ki != 0.0 else 0
            A[i:i + 2, i:i + 2] = [[alpha, -beta], [0.0, 0.0]]
        return DiscreteLaw(A, np.array(Bc).reshape(n, 2), np.array(Cc).reshape(1, n),
                           Dc, "sensors", dt)

    def describe(self) -> dict:
        return {"controller": self.name, "gains": list(self.gains), "leak_hz": self.leak_hz}
