"""The designed law as it runs in the car: reset(), then one step(measurements) per sample."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from ._checks import (
    SuspensionError,
    check_choice,
    check_int,
    check_positive,
    check_shape,
    check_time_step,
)
from .closedloop import discretise_plant
from .controllers.base import Controller
from .law import DiscreteLaw
from .roads import RandomRoad
from .sampling import sample_batch, vehicle_streams
from .sensors import DEFAULT_NOISE, SensorNoise
from .signals import CORNERS, MEASUREMENTS, OUTPUTS, model_forces, model_outputs, model_states
from .vehicle import DEFAULT_RANGES, PAPER_VEHICLE, ParameterRanges, QuarterCar, RelativeRanges

__all__ = ["RealTimeController", "drive"]

class RealTimeController:
    """One controller running sample by sample, exactly as the simulator runs it.

    At sample ``k`` the law reads ``m[k]`` and returns ``u[k] = Cc c[k] + Dc m[k]``, then
    moves its own state to ``c[k+1] = Ac c[k] + Bc m[k]``. For a sensor law ``m[k]`` is
    ``[travel[k], acceleration[k]]``, read at kT-, just before the force steps:
    ``acceleration[k]`` is the body acceleration while ``u[k-1]`` still acts (eq. 7:
    ``ys = Cs x + Ds u``, eq. 20), the sample that the simulator records as
    ``acc_measured``. Fed the simulator's ``travel_measured`` and ``acc_measured``,
    ``step`` returns its ``force`` sample by sample.

    Laws with no feed-through (:attr:`feedthrough` False: FSLQR, passive, Table 2's PID)
    fix ``u[k]`` before the samples of step ``k`` arrive; :meth:`output` gives it, so an
    ECU samples the sensors at the tick, applies ``output()``, then calls ``step``. For
    FSLQR the state is the last force and ``step`` is eq. 22.

    A full-state law (``measures="state"``, full-state LQR) reads the four states
    ``[zs - zu, zu - zr, zs', zu']`` instead, which a car's sensors do not measure.

    A half or a full car's law (a :class:`DiscreteLaw` with ``reads``, one force per
    corner) runs the same way on every signal it reads at once: ``step`` takes a mapping
    from each name of :attr:`measurement_names` to its sample, or the samples in that
    order, and returns the force at every corner by name (``{"force_fl": ..., ...}``,
    :attr:`force_names`); :meth:`output` and :meth:`run` name them too.

    Parameters
    ----------
    controller : Controller or DiscreteLaw
        The designed controller (its law is taken at ``dt``), or a law itself.
    dt : float
        Sample time, s; must equal the law's when a :class:`DiscreteLaw` is given.

    Examples
    --------
    >>> from suspensim import FSLQR, PAPER_VEHICLE
    >>> rt = RealTimeController(FSLQR.designed(PAPER_VEHICLE), dt=1e-3)
    >>> rt.step([0.01, 0.0])
    0.0
    >>> round(rt.step([0.0, 0.0]), 3)
    245.642
    """

    def __init__(self, controller: Controller | DiscreteLaw, dt: float = 1e-3):
        dt = check_time_step(dt)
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
        self._c = np.zeros(law.n_states)
        if law.reads is None:
            self._Cc, self._Dc = law.Cc[0], law.Dc[0]
            self.force_names = ("force",)
        else:
            self._Cc, self._Dc = law.Cc, law.Dc
            self.force_names = _force_names(law)

    @property
    def whole_car(self) -> bool:
        """Whether the law is a half or a full car's (it names its reads)."""
        return self.law.reads is not None

    @property
    def measures(self) -> str:
        """``"sensors"`` (travel, acceleration) or ``"state"`` (the four plant states)."""
        return self.law.measures

    @property
    def measurement_names(self) -> tuple[str, ...]:
        """What :meth:`step` reads, in order: the law's ``reads`` for a whole car."""
        return MEASUREMENTS[self.law.measures] if self.law.reads is None else self.law.reads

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

    def output(self) -> float | dict[str, float]:
        """``u[k]`` before the samples of step ``k`` arrive, N (a whole car's: by corner).

        Raises
        ------
        SuspensionError
            For a law with feed-through, whose force needs the current samples.
        """
        if self.feedthrough:
            raise SuspensionError(
                f"controller {self.name!r} has feed-through (Dc = {self._Dc.tolist()}): its "
                "force needs the current samples; call step(measurements)")
        return self._named(self._Cc @ self._c)

    def step(self, measurements) -> float | dict[str, float]:
        """Read ``m[k]``, return ``u[k]`` in N, and advance to sample ``k + 1``.

        Parameters
        ----------
        measurements : sequence of float, or mapping of str to float (whole car)
            ``[travel (m), acceleration (m/s^2)]`` for a sensor law, the four plant
            states for a full-state law; see :attr:`measurement_names`. A whole car's
            law takes its reads in that order, or a mapping with every name it reads
            (and no other).

        Returns
        -------
        float, or dict of str to float
            The force, N; a whole car's by corner (:attr:`force_names`).
        """
        m = self._measurements(measurements)
        u = self._Cc @ self._c + self._Dc @ m
        self._c = self._Ac @ self._c + self._Bc @ m
        return self._named(u)

    def run(self, trace) -> np.ndarray | dict[str, np.ndarray]:
        """Step through a recorded trace, one row per sample; the forces, shape (T,).

        A whole car's trace is an array (T, len(reads)) in :attr:`measurement_names`'
        order or a mapping from every name it reads to its (T,) samples; the forces are
        then a dict by corner of (T,) arrays. Continues from the current state (call
        :meth:`reset` first to start afresh).
        """
        names = self.measurement_names
        nm = len(names)
        if self.whole_car and isinstance(trace, Mapping):
            self._check_names(trace, "trace")
            trace = np.column_stack([np.asarray(trace[n], dtype=float).reshape(-1)
                                     for n in names])
        arr = np.asarray(trace, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != nm:
            raise SuspensionError(
                f"Incompatible dimensions of trace; expected (T, {nm}), found {arr.shape}",
                argument="trace")
        if not self.whole_car:
            return np.array([self.step(row) for row in arr])
        forces = np.empty((arr.shape[0], len(self.force_names)))
        for k, row in enumerate(arr):
            m = check_shape("trace", row, (nm,))
            forces[k] = self._Cc @ self._c + self._Dc @ m
            self._c = self._Ac @ self._c + self._Bc @ m
        return dict(zip(self.force_names, forces.T))

    def _named(self, u: np.ndarray):
        if not self.whole_car:
            return float(u)
        return dict(zip(self.force_names, u.tolist()))

    def _check_names(self, given: Mapping, what: str) -> None:
        names = self.measurement_names
        missing = [n for n in names if n not in given]
        unknown = sorted(str(n) for n in given if n not in names)
        if missing or unknown:
            parts = ([f"missing {', '.join(missing)}"] if missing else []) + (
                [f"unknown {', '.join(unknown)}"] if unknown else [])
            raise SuspensionError(
                f"{what} must name every signal the law reads ({', '.join(names)}); "
                f"{'; '.join(parts)}", argument=what)

    def _measurements(self, measurements) -> np.ndarray:
        names = self.measurement_names
        nm = len(names)
        if self.whole_car and isinstance(measurements, Mapping):
            self._check_names(measurements, "measurements")
            measurements = [measurements[n] for n in names]
        try:
            arr = np.asarray(measurements, dtype=float)
        except (TypeError, ValueError):
            raise SuspensionError(
                f"measurements must be {nm} numbers {names}; "
                f"got {measurements!r}", argument="measurements") from None
        return check_shape("measurements", arr, (nm,))

    def __repr__(self) -> str:
        forces = f", forces={len(self.force_names)}" if self.whole_car else ""
        return (f"RealTimeController({self.name!r}, dt={self.dt!r}, "
                f"measures={self.measures!r}, states={self.law.n_states}{forces})")


def _force_names(law: DiscreteLaw) -> tuple[str, ...]:
    """The forces of a whole car's law, by corner; and its reads checked against the car
    those corners make (a state law reads every state, in order; a sensor law signals of
    that car)."""
    models = [m for m, corners in CORNERS.items() if m != "quarter" and len(corners) == law.n_forces]
    if not models:
        raise SuspensionError(
            f"a whole car's law commands one force per corner (2: half car, 4: full car); "
            f"this one commands {law.n_forces}", argument="law")
    model = models[0]
    if law.measures == "state":
        if law.reads != model_states(model):
            raise SuspensionError(
                f"a {model} car's state law must read every state in order "
                f"({', '.join(model_states(model))}); got {', '.join(law.reads)}",
                argument="law")
    else:
        known = set(model_outputs(model)) | set(model_states(model))
        unknown = [n for n in law.reads if n not in known]
        if unknown:
            raise SuspensionError(
                f"the law reads {', '.join(unknown)}, no signal of the {model} car",
                argument="law")
    return model_forces(model)


def drive(
    step: Callable[[np.ndarray], float],
    road,
    *,
    output: Callable[[], float] | None = None,
    measures: str = "sensors",
    car: QuarterCar = PAPER_VEHICLE,
    duration: float = 1.0,
    dt: float = 1e-3,
    seed: int = 0,
    vehicle: int = 0,
    noise: SensorNoise = DEFAULT_NOISE,
    ranges: ParameterRanges | RelativeRanges | None = DEFAULT_RANGES,
) -> dict[str, np.ndarray]:
    """Software in the loop: an outside law drives one simulated car, sample by sample.

    The car, its road and its sensor noise are those that :func:`~suspensim.simulate`
    gives car ``vehicle`` of ``seed`` started at rest (``start="rest"``), so the signals
    equal the simulator's when the law is the same. At each sample the plant is stepped
    in the order of a real ECU: the sensors are read at kT-, just before the force steps
    (the force of step k-1 still acting), ``u[k] = step(m[k])`` is computed and held over
    the step. A law with feed-through runs as well as one without. A full-state law
    (``measures="state"``) is given the plant state instead.

    Parameters
    ----------
    step : callable
        ``step(m) -> force``; ``m`` is ``[travel, acceleration]`` or the four states,
        e.g. :meth:`RealTimeController.step` or exported C code called through ctypes.
    road : Bump, RandomRoad or Profile
    output : callable, optional
        ``output() -> force`` before the samples, for a law without feed-through: it is
        called before ``step`` at every sample and must give the force ``step`` returns
        (a check of an ECU that applies ``output()`` at the tick, after sampling).
    measures : {"sensors", "state"}
    car, duration, dt, seed, vehicle, noise, ranges
        As in :func:`~suspensim.simulate` (no warm-up; ``vehicle`` is the car's index).

    Returns
    -------
    dict of str to ndarray, shape (T,)
        Every output of :data:`~suspensim.signals.OUTPUTS`.

    Raises
    ------
    SuspensionError
        Bad settings, or a ``step`` whose force differs from ``output()``'s.
    """
    check_choice("measures", measures, ("sensors", "state"))
    dt = check_time_step(dt)
    steps = int(round(check_positive("duration", duration) / dt))
    if steps < 1 or abs(steps * dt - duration) > 1e-9 * max(duration, 1.0):
        raise SuspensionError(
            f"duration must be a whole number of time steps dt = {dt!r}; got {duration!r}")
    seed, vehicle = check_int("seed", seed), check_int("vehicle", vehicle)
    batch = sample_batch(car, ranges, seed, [vehicle])
    m = batch.matrices()
    Phi, Gu, Gw = (a[0] for a in discretise_plant(batch, dt))
    Cs, Ds, acc_row, acc_u = m.Cs[0], m.Ds[0, :, 0], m.Cr[0, 2], m.Dr[0, 2, 0]
    dtlc = car.kt / ((batch.ms[0] + batch.mu[0]) * car.g)
    _, road_rng, noise_rng = vehicle_streams(seed, vehicle)
    if isinstance(road, RandomRoad):
        # zr[k+1] = phi zr[k] + sigma e[k+1], started stationary: the simulator's streams
        phi, sigma = road.ar1(dt)
        e = road_rng.standard_normal(steps + 1)
        zr = np.empty(steps + 1)
        zr[0] = road.height_std * e[0]
        for k in range(steps):
            zr[k + 1] = phi * zr[k] + sigma * e[k + 1]
        w = (zr[1:] - zr[:-1]) / dt
    else:
        w = road.velocity_input(dt, steps)
        zr = road.profile(np.array([0.0]))[0] + dt * np.concatenate([[0.0], np.cumsum(w)])
    # each sensor's noise through its low-pass, from rest: n[k+1] = a n[k] + b e[k]
    v = np.zeros((steps, 2))
    if noise.active:
        a, b = noise.sampled(dt)
        e = noise_rng.standard_normal((steps, 2))
        for k in range(steps - 1):
            v[k + 1] = a * v[k] + b * e[k]

    out = {name: np.empty(steps) for name in OUTPUTS}
    x = np.zeros(4)
    before = 0.0  # the force acting when the sensors are read: the step before's
    for k in range(steps):
        # the ECU reads its sensors at kT-, just before the force steps (eq. 7 with the
        # force still acting), then applies the law's new force for the step
        ys = Cs @ x + Ds * before + v[k]
        if measures == "state":
            u = float(step(x.copy()))
        else:
            promised = None if output is None else float(output())
            u = float(step(ys))
            if promised is not None and not abs(u - promised) <= 1e-12 * max(abs(u), 1.0):
                raise SuspensionError(
                    f"step returned {u!r} N at sample {k} where output() gave {promised!r} "
                    "N: output() must be the force that step() then returns (a law without "
                    "feed-through)")
        out["swsc"][k] = x[0] / car.z_max
        out["dtlc"][k] = dtlc * x[1]
        out["acc"][k] = acc_row @ x + acc_u * u
        out["force"][k] = u
        out["travel_measured"][k], out["acc_measured"][k] = ys
        out["road_height"][k] = zr[k]
        x = Phi @ x + Gu[:, 0] * u + Gw[:, 0] * w[k]
        before = u
    return out
