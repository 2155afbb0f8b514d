"""Sky-hook at every corner of a half or a full car, on the body's vertical velocity there."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .._checks import SuspensionError, check_choice, check_finite, check_positive
from ..bodies import FullCar, HalfCar
from ..law import DiscreteLaw
from ..signals import ACCELEROMETERS, BODY_MOTIONS, BODY_VELOCITY, corner_signal, model_states
from ..vehicle import QuarterCar
from .lqr import PAPER_LQR_WEIGHTS
from .skyhook import skyhook_design

__all__ = [
    "DEFAULT_ACCELEROMETERS",
    "body_skyhook_law",
    "check_accelerometers",
    "corner_quarter_cars",
    "corner_skyhook_c_sky",
    "rigid_body_interpolation",
]

#: The corners that carry a body accelerometer by default (:data:`~suspensim.signals.ACCELEROMETERS`).
DEFAULT_ACCELEROMETERS = ACCELEROMETERS


def _check_car(car) -> None:
    if not isinstance(car, (HalfCar, FullCar)):
        raise SuspensionError(f"vehicle must be a HalfCar or FullCar; got {car!r}",
                              argument="vehicle")


def check_accelerometers(car: HalfCar | FullCar, accelerometers=None) -> tuple[str, ...]:
    """The corners with a body accelerometer, in corner order (default
    :data:`DEFAULT_ACCELEROMETERS`); enough of them, and placed so, that the rigid body's
    accelerations follow from theirs.

    Raises
    ------
    SuspensionError
        An unknown or repeated corner, or too few, or three on one line (argument
        ``accelerometers``).
    """
    _check_car(car)
    corners = car.corners
    if accelerometers is None:
        return DEFAULT_ACCELEROMETERS[car.model]
    if isinstance(accelerometers, str):
        accelerometers = (accelerometers,)
    given = [str(c).lower() for c in accelerometers]
    unknown = [c for c in given if c not in corners]
    if unknown or len(set(given)) != len(given):
        raise SuspensionError(
            f"accelerometers must be distinct corners of the {car.model} car "
            f"({', '.join(corners)}); got {list(accelerometers)!r}", argument="accelerometers")
    chosen = tuple(c for c in corners if c in given)
    T = car.corner_geometry[[corners.index(c) for c in chosen]]
    nb = len(BODY_MOTIONS[car.model])
    if np.linalg.matrix_rank(T) < nb:
        raise SuspensionError(
            f"accelerometers at {', '.join(chosen) or 'no corner'} do not fix the body's "
            f"{', '.join(BODY_MOTIONS[car.model])}: the {car.model} car needs {nb} corners "
            "that are not on one line", argument="accelerometers")
    return chosen


def rigid_body_interpolation(car: HalfCar | FullCar, accelerometers=None) -> np.ndarray:
    """``P`` (corners, accelerometers): the body's vertical acceleration at every corner
    from the accelerometers', the body taken as rigid.

    With ``T`` the corner geometry (a row ``[1, x_i, y_i]`` per corner) and ``T_s`` its
    rows at the accelerometers, the body's accelerations are ``T_s^+ a_s`` (exact for
    three points not on one line; least squares for four) and the corners' ``T T_s^+
    a_s``. On a full car with one track width and accelerometers FL, FR, RL, the row of RR
    is ``[-1, 1, 1]``: ``a_RR = a_FR + a_RL - a_FL``, the four corners of a rigid
    rectangle.
    """
    chosen = check_accelerometers(car, accelerometers)
    T = car.corner_geometry
    rows = [car.corners.index(c) for c in chosen]
    Ts = T[rows]
    if Ts.shape[0] != Ts.shape[1]:
        return T @ np.linalg.pinv(Ts)
    P = np.linalg.solve(Ts.T, T.T).T
    # exactly determined: a corner with an accelerometer reads its own (not its roundoff)
    P[rows] = np.eye(len(rows))
    return P


def _per_corner(name: str, value, corners: tuple[str, ...]) -> np.ndarray:
    if isinstance(value, (list, tuple, np.ndarray)):
        items = list(np.ravel(value))
        if len(items) != len(corners):
            raise SuspensionError(
                f"{name} must be one number or {len(corners)} ({', '.join(c.upper() for c in corners)}); "
                f"got {len(items)} ({list(value)!r})", argument=name)
    else:
        items = [value] * len(corners)
    return np.array([check_finite(name, v) for v in items])


def body_skyhook_law(car: HalfCar | FullCar, c_sky, dt: float, *, leak_hz: float = 0.05,
                     measures: str = "sensors", accelerometers=None) -> DiscreteLaw:
    """Sky-hook at every corner, ``u_i = -c_sky_i v_i``, as the whole car's law.

    ``v_i`` is the body's vertical velocity at corner ``i`` (``T_i v_b``), what the
    quarter car's :class:`~suspensim.controllers.skyhook.Skyhook` reads at its one corner.
    With ``measures="state"`` the law reads the ideal state (every name of
    :func:`~suspensim.signals.model_states`, a static gain on the body's velocities). With
    ``measures="sensors"`` it reads the body accelerometers only (``acc_measured_<c>`` at
    ``accelerometers``, :data:`DEFAULT_ACCELEROMETERS` by default), takes each corner's
    acceleration from the rigid body (:func:`rigid_body_interpolation`: a corner without
    an accelerometer, RR on the full car, gets the one the other three imply), and
    integrates it with the quarter car's leak at every corner:
    ``v_i[k+1] = leak v_i[k] + dt a_i[k]``, ``u_i[k] = -c_sky_i v_i[k]`` (no
    feed-through, as the quarter car's).

    Parameters
    ----------
    car : HalfCar or FullCar
    c_sky : float or sequence
        Sky-hook damping, N s/m: one for every corner or one per corner in corner order
        (:func:`corner_skyhook_c_sky` designs them).
    dt : float
        Sample time, s.
    leak_hz : float
        Corner of each integrator's leak, Hz (the quarter car's default).
    measures : {"sensors", "state"}
    accelerometers : sequence of corner names, optional
        The corners with a body accelerometer (sensor law).

    Examples
    --------
    >>> law = body_skyhook_law(FullCar(), 2000.0, 1e-3)
    >>> law.reads
    ('acc_measured_fl', 'acc_measured_fr', 'acc_measured_rl')
    >>> law.n_forces, law.n_states
    (4, 4)
    """
    _check_car(car)
    check_choice("measures", measures, ("sensors", "state"))
    corners = car.corners
    c = _per_corner("c_sky", c_sky, corners)
    T = car.corner_geometry
    if measures == "state":
        states = model_states(car.model)
        vb = [states.index(BODY_VELOCITY[m]) for m in BODY_MOTIONS[car.model]]
        Dc = np.zeros((len(corners), len(states)))
        Dc[:, vb] = -c[:, None] * T
        return DiscreteLaw(np.zeros((0, 0)), np.zeros((0, len(states))),
                           np.zeros((len(corners), 0)), Dc, "state", dt, reads=states)
    leak_hz = check_positive("leak_hz", leak_hz)
    chosen = check_accelerometers(car, accelerometers)
    P = rigid_body_interpolation(car, chosen)
    # the same leak as the quarter car's: a pure integrator of a noisy accelerometer has
    # no stationary state
    leak = math.exp(-2.0 * math.pi * leak_hz * check_positive("dt", dt))
    n = len(corners)
    return DiscreteLaw(leak * np.eye(n), dt * P, -np.diag(c), np.zeros((n, len(chosen))),
                       "sensors", dt,
                       reads=tuple(corner_signal("acc_measured", k) for k in chosen))


def corner_quarter_cars(car: HalfCar | FullCar) -> list[QuarterCar]:
    """The quarter car of every corner: the body's static share there (the lever rule,
    :attr:`~suspensim.bodies.HalfCar.static_tyre_load` less the wheel), the corner's
    wheel, spring (without the anti-roll bar), damper, tyre and travel limit."""
    _check_car(car)
    share = car.static_tyre_load / car.g - np.array(car.mu)
    return [QuarterCar(ms=float(share[i]), mu=car.mu[i], ks=car.ks[i], cs=car.cs[i],
                       kt=car.kt[i], ct=car.ct[i], z_max=car.z_max[i], g=car.g)
            for i in range(len(car.corners))]


def corner_skyhook_c_sky(car: HalfCar | FullCar, *, weights: Sequence[float] = PAPER_LQR_WEIGHTS,
                         leak_hz: float = 0.05, measures: str = "sensors",
                         **options) -> tuple[float, ...]:
    """A sky-hook coefficient per corner: each the quarter car's H2 optimum
    (:func:`~suspensim.controllers.skyhook.skyhook_design`) on that corner's quarter car
    (:func:`corner_quarter_cars`), a design made for the car it runs on that ignores the
    coupling of the corners through the body's pitch and roll (exact for a half car whose
    pitch inertia is ``ms a b``, whose corners do not couple). Corners with the same
    quarter car share one design."""
    done: dict[QuarterCar, float] = {}
    out = []
    for quarter in corner_quarter_cars(car):
        if quarter not in done:
            d = skyhook_design(quarter, weights=weights, leak_hz=leak_hz, measures=measures,
                               **options)
            done[quarter] = float(d.gains[0])
        out.append(done[quarter])
    return tuple(out)
