"""The designed law as it runs in the car: ``reset()`` then one ``step(measurements)`` per sample."""

from __future__ import annotations

import numpy as np

from ._checks import SuspensionError, check_positive, check_shape
from .controllers.base import Controller, DiscreteLaw

__all__ = ["RealTimeController", "MEASUREMENT_NAMES"]

#: What ``step`` reads, in order, for each kind of law.
MEASUREMENT_NAMES = {
    "sensors": ("suspension_travel", "sprung_acceleration"),
    "state": ("suspension_travel", "tyre_deflection", "sprung_velocity", "unsprung_velocity"),
}


class RealTimeController:
    """One controller running sample by sample, exactly as the simulator runs it.

    At sample ``k`` the law reads ``m[k]`` and returns ``u[k] = Cc c[k] + Dc m[k]``, then
    moves its own state to ``c[k+1] = Ac c[k] + Bc m[k]``. For a sensor law ``m[k]`` is
    ``[travel[k], acceleration[k]]``, where ``acceleration[k]`` is the body acceleration
    while ``u[k]`` acts (eq. 7: ``ys = Cs x + Ds u``, eq. 20): the sample that the
    simulator records as ``acc_measured``. Fed the simulator's ``travel_measured`` and
    ``acc_measured``, ``step`` returns its ``force`` sample by sample.

    Laws with no feed-through (:attr:`feedthrough` False: FSLQR, passive, Table 2's PID)
    fix ``u[k]`` before the samples of step ``k`` arrive; :meth:`output` gives it, so an
    ECU applies ``output()`` at the tick, samples the sensors, then calls ``step``. For
    FSLQR the state is the last force and ``step`` is eq. 22.

    A full-state law (``measures="state"``, full-state LQR) reads the four states
    ``[zs - zu, zu - zr, zs', zu']`` instead, which a car's sensors do not measure.

    Parameters
    ----------
    controller : Controller or DiscreteLaw
        The designed controller (its law is taken at ``dt``), or a law itself.
    dt : float
        Sample time, s; must equal the law's when a :class:`DiscreteLaw` is given.

    Examples
    --------
    >>> from suspensim import FSLQR, PAPER_VEHICLE
    >>> rt = RealTimeController(FSLQR.from_weights(PAPER_VEHICLE), dt=1e-3)
    >>> rt.step([0.01, 0.0])
    0.0
    >>> round(rt.step([0.0, 0.0]), 3)
    245.642
    """

    def __init__(self, controller: Controller | DiscreteLaw, dt: float = 1e-3):
        dt = check_positive("dt", dt)
        if isinstance(controller, DiscreteLaw):
            if abs(controller.dt - dt) > 1e-15 * dt:
                raise SuspensionError(
                    f"dt must equal the law's sample time {controller.dt!r}; got {dt!r}")
            law, name = controller, "law"
        elif isinstance(controller, Controller):
            law, name = controller.law(dt), controller.name
        else:
            raise SuspensionError(
                f"controller must be a Controller or a DiscreteLaw; got {controller!r}")
        self.name = name
        self.law = law
        self.dt = law.dt
        self._Ac, self._Bc = law.Ac, law.Bc
        self._Cc, self._Dc = law.Cc[0], law.Dc[0]
        self._c = np.zeros(law.n_states)

    @property
    def measures(self) -> str:
        """``"sensors"`` (travel, acceleration) or ``"state"`` (the four plant states)."""
        return self.law.measures

    @property
    def measurement_names(self) -> tuple[str, ...]:
        return MEASUREMENT_NAMES[self.law.measures]

    @property
    def feedthrough(self) -> bool:
        """Whether ``u[k]`` depends on the samples of step ``k`` (``Dc != 0``)."""
        return bool(np.any(self._Dc != 0.0))

    @property
    def state(self) -> np.ndarray:
        """The law's own state ``c[k]`` (a copy); for FSLQR the last force, N."""
        return self._c.copy()

    def reset(self) -> None:
        """Back to ``c = 0``, the state the simulator starts from."""
        self._c[:] = 0.0

    def output(self) -> float:
        """``u[k]`` before the samples of step ``k`` arrive, N.

        Raises
        ------
        SuspensionError
            For a law with feed-through, whose force needs the current samples.
        """
        if self.feedthrough:
            raise SuspensionError(
                f"controller {self.name!r} has feed-through (Dc = {self._Dc.tolist()}): its "
                "force needs the current samples; call step(measurements)")
        return float(self._Cc @ self._c)

    def step(self, measurements) -> float:
        """Read ``m[k]``, return ``u[k]`` in N, and advance to sample ``k + 1``.

        Parameters
        ----------
        measurements : sequence of float
            ``[travel (m), acceleration (m/s^2)]`` for a sensor law, the four plant
            states for a full-state law; see :attr:`measurement_names`.
        """
        m = self._measurements(measurements)
        u = float(self._Cc @ self._c + self._Dc @ m)
        self._c = self._Ac @ self._c + self._Bc @ m
        return u

    def run(self, trace) -> np.ndarray:
        """Step through a recorded trace, one row per sample; the forces, shape (T,).

        Continues from the current state (call :meth:`reset` first to start afresh).
        """
        nm = len(self.measurement_names)
        arr = np.asarray(trace, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != nm:
            raise SuspensionError(
                f"Incompatible dimensions of trace; expected (T, {nm}), found {arr.shape}")
        return np.array([self.step(row) for row in arr])

    def _measurements(self, measurements) -> np.ndarray:
        nm = len(self.measurement_names)
        try:
            arr = np.asarray(measurements, dtype=float)
        except (TypeError, ValueError):
            raise SuspensionError(
                f"measurements must be {nm} numbers {self.measurement_names}; "
                f"got {measurements!r}") from None
        return check_shape("measurements", arr, (nm,))

    def __repr__(self) -> str:
        return (f"RealTimeController({self.name!r}, dt={self.dt!r}, "
                f"measures={self.measures!r}, states={self.law.n_states})")
