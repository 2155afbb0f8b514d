"""Closed-loop frequency responses from the road to SWSc, DTLc and body acceleration."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ._checks import SuspensionError, check_choice, check_positive, check_shape, optional_import
from .closedloop import closed_loop
from .controllers.base import Controller
from .roads import Bump
from .sensors import NO_NOISE
from .signals import OUTPUTS, PERFORMANCE
from .vehicle import PAPER_VEHICLE, QuarterCar, VehicleBatch

__all__ = ["FrequencyResponse", "frequency_response", "continuous_response",
           "invariant_frequencies"]

#: What the frequency response is taken from: the road height or its rate zr'.
Input = Literal["height", "velocity"]


@dataclass(frozen=True, eq=False)
class FrequencyResponse:
    """Complex gains from the road (height in m, or velocity in m/s) to each output.

    Attributes
    ----------
    controller : str
    frequency_hz : ndarray, shape (n,)
    response : dict of str to complex ndarray, shape (n,)
        Keys as :data:`PERFORMANCE`: SWSc and DTLc per m (or per m/s) of road,
        acceleration in (m/s^2) per m (or per m/s).
    road_input : {"height", "velocity"}
    """

    controller: str
    frequency_hz: np.ndarray
    response: dict[str, np.ndarray]
    road_input: str

    def magnitude(self, output: str) -> np.ndarray:
        check_choice("output", output, PERFORMANCE)
        return np.abs(self.response[output])

    def to_pandas(self):
        """One row per frequency: magnitude and phase (deg) of each output (needs pandas)."""
        pd = optional_import("pandas", "data", "to_pandas")
        data = {"frequency_hz": self.frequency_hz}
        for k, v in self.response.items():
            data[f"{k}_magnitude"] = np.abs(v)
            data[f"{k}_phase_deg"] = np.degrees(np.angle(v))
        return pd.DataFrame(data)

    def plot(self, output: str = "acc", ax=None, **kwargs):
        """Magnitude against frequency on log axes; returns the axes."""
        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.gca()
        ax.loglog(self.frequency_hz, self.magnitude(output), label=self.controller, **kwargs)
        ax.set_xlabel("frequency, Hz")
        unit = "m" if self.road_input == "height" else "m/s"
        ax.set_ylabel(f"|{output}| per {unit} of road")
        return ax


def _frequencies(frequency_hz, dt):
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise SuspensionError(f"frequency_hz must be positive finite numbers; got {frequency_hz!r}",
                              argument="frequency_hz")
    if dt is not None and np.any(f >= 0.5 / dt):
        raise SuspensionError(
            f"frequency_hz must be below the Nyquist frequency {0.5 / dt:g} Hz of dt = {dt!r}; "
            f"got up to {f.max():g}",
            argument="frequency_hz",
        )
    return f


def frequency_response(
    controller: Controller,
    frequency_hz=None,
    *,
    car: QuarterCar = PAPER_VEHICLE,
    dt: float = 1e-3,
    road_input: Input = "height",
) -> FrequencyResponse:
    """The discrete closed loop's response ``H (zI - F)^-1 G + J`` at ``z = e^{j 2 pi f dt}``.

    The loop is the simulator's own (sampled law, delays, algebraic loop), driven by the
    road velocity held over each step (the road piecewise linear, as for a bump). The
    height response is the velocity response times ``(z - 1) / dt``.

    Parameters
    ----------
    frequency_hz : array_like, optional
        Default 200 points log-spaced from 0.1 to 50 Hz.
    road_input : {"height", "velocity"}

    Examples
    --------
    >>> from suspensim.controllers import Passive
    >>> r = frequency_response(Passive(), [1.0])
    >>> r.response["acc"].shape
    (1,)
    """
    dt = check_positive("dt", dt)
    check_choice("road_input", road_input, ("height", "velocity"))
    f = _frequencies(np.logspace(-1, np.log10(50.0), 200) if frequency_hz is None
                     else frequency_hz, dt)
    loop = closed_loop(VehicleBatch.repeat(car, 1), controller.law(dt), Bump(), NO_NOISE, dt)
    F, G, H, J = loop.F[0], loop.G[0][:, :1], loop.H[0], loop.J[0][:, :1]
    z = np.exp(2j * np.pi * f * dt)
    n = F.shape[0]
    out = {k: np.empty(f.size, dtype=complex) for k in PERFORMANCE}
    rows = [OUTPUTS.index(k) for k in PERFORMANCE]
    for i, zi in enumerate(z):
        T = H[rows] @ np.linalg.solve(zi * np.eye(n) - F, G) + J[rows]
        if road_input == "height":
            T = T * (zi - 1.0) / dt
        for k, r in zip(PERFORMANCE, range(len(rows))):
            out[k][i] = T[r, 0]
    return FrequencyResponse(controller.name, f, out, road_input)


def continuous_response(
    frequency_hz,
    *,
    gain=None,
    car: QuarterCar = PAPER_VEHICLE,
    road_input: Input = "height",
    name: str = "continuous",
) -> FrequencyResponse:
    """The continuous car under ``u = -K x`` (passive for ``gain=None``), eq. 2-5.

    ``(Cr - Dr K) (sI - A + B K)^-1 E``: the reference the sampled loop tends to as
    dt -> 0, and the check of :func:`frequency_response`.
    """
    check_choice("road_input", road_input, ("height", "velocity"))
    f = _frequencies(frequency_hz, None)
    K = np.zeros((1, 4)) if gain is None else check_shape("gain", np.reshape(gain, (1, -1)),
                                                          (1, 4))
    m = car.matrices()
    Acl, Ccl = m.A - m.B @ K, m.Cr - m.Dr @ K
    out = {k: np.empty(f.size, dtype=complex) for k in PERFORMANCE}
    for i, s in enumerate(2j * np.pi * f):
        T = Ccl @ np.linalg.solve(s * np.eye(4) - Acl, m.E)
        if road_input == "height":
            T = T * s
        for r, k in enumerate(PERFORMANCE):
            out[k][i] = T[r, 0]
    return FrequencyResponse(name, f, out, road_input)


def invariant_frequencies(car: QuarterCar = PAPER_VEHICLE) -> dict[str, float]:
    """The quarter car's invariant points, Hz (exact when ct = 0).

    From ``ms zs'' + mu zu'' = -kt (zu - zr)`` (eq. 1 summed), whatever the force: at
    ``sqrt(kt/mu)`` the body acceleration per m of road is ``kt/ms``; at
    ``sqrt(kt/(ms+mu))`` the suspension travel is ``kt / (mu w^2 - kt)`` per m. A sampled
    law keeps the second and breaks the first by O(dt) (the zero-order hold).
    """
    return {"acc": float(np.sqrt(car.kt / car.mu) / (2 * np.pi)),
            "swsc": float(np.sqrt(car.kt / (car.ms + car.mu)) / (2 * np.pi))}
