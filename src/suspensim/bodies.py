"""The half car and the full car: parameters, mass ranges, state space with named signals.

Conventions (docs/vehicle.md): corners FL, FR, RL, RR (half car F, R); x forward, y left;
heave z at the centre of gravity, pitch theta front up, roll phi left up, so the body's
vertical displacement at corner i is ``z + x_i theta + y_i phi`` with ``x = +a`` at the
front axle, ``-b`` at the rear, ``y = +track/2`` on the left. One actuator per corner
between body and wheel, its force positive pushing the body up and the wheel down, as in
the paper's eq. 1.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from ._checks import SuspensionError, check_finite, check_nonnegative, check_positive
from .signals import (CORNERS, model_forces, model_outputs, model_road_inputs,
                      model_states)
from .vehicle import PAPER_RANGES, QuarterCar, load_vehicle_toml, read_vehicle_table

__all__ = [
    "HalfCar",
    "FullCar",
    "Car",
    "NamedStateSpace",
    "BodyMassRanges",
    "state_space",
    "state_space_arrays",
    "mass_stiffness_damping",
    "load_vehicle",
    "body_from_table",
    "model_of",
]

#: Parameters given per corner (one number broadcasts to every corner).
CORNER_FIELDS = ("mu", "ks", "cs", "kt", "ct", "z_max")
_MAY_BE_ZERO = ("ct",)


def _per_corner(name: str, value, corners: tuple[str, ...]) -> tuple[float, ...]:
    """``value`` as one number per corner: a scalar broadcast, or a list in corner order."""
    order = ", ".join(c.upper() for c in corners)
    if isinstance(value, (list, tuple, np.ndarray)):
        items = list(value)
        if len(items) != len(corners):
            raise SuspensionError(f"{name} must be one number or {len(corners)} ({order}); "
                                  f"got {len(items)} ({items!r})", argument=name)
    else:
        items = [value] * len(corners)
    check = check_nonnegative if name in _MAY_BE_ZERO else check_positive
    out = []
    for corner, item in zip(corners, items):
        if isinstance(item, bool):
            raise SuspensionError(f"{name} must be a number; got {item!r}", argument=name)
        try:
            out.append(check(f"{name} {corner.upper()}", item))
        except SuspensionError as exc:
            raise SuspensionError(str(exc), argument=name) from None
    return tuple(out)


class _Body:
    """What the half and the full car share: corners, geometry, static loads."""

    model: ClassVar[str]

    def _check(self, scalars: tuple[str, ...]) -> None:
        for name in scalars:
            value = getattr(self, name)
            if isinstance(value, bool):
                raise SuspensionError(f"{name} must be a number; got {value!r}", argument=name)
            object.__setattr__(self, name, check_positive(name, value))
        for name in CORNER_FIELDS:
            object.__setattr__(self, name, _per_corner(name, getattr(self, name), self.corners))

    @property
    def corners(self) -> tuple[str, ...]:
        """The corner suffixes, in order (``("f", "r")`` or ``("fl", "fr", "rl", "rr")``)."""
        return CORNERS[self.model]

    @property
    def wheelbase(self) -> float:
        """a + b, m."""
        return self.a + self.b

    def replace(self, **changes):
        """A copy with some parameters changed (and checked)."""
        allowed = [f.name for f in dataclasses.fields(self)]
        unknown = sorted(set(changes) - set(allowed))
        if unknown:
            raise SuspensionError(f"unknown vehicle parameter(s) {unknown} of a {self.model} "
                                  f"car; allowed: {', '.join(allowed)}", argument=unknown[0])
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return {"model": self.model, **dataclasses.asdict(self)}

    @classmethod
    def _numbers(cls, cars) -> dict[str, np.ndarray]:
        """Each field of ``cars`` (of this model) as an array, a car per row: (n,) for a
        scalar, (n, corners) per corner, (n, 2) for the full car's track."""
        return {f.name: np.array([getattr(c, f.name) for c in cars], dtype=float)
                for f in dataclasses.fields(cls)}

    @classmethod
    def _loads(cls, v: dict[str, np.ndarray]) -> np.ndarray:
        """:attr:`static_tyre_load` of the cars ``v`` (:meth:`_numbers`), (n, corners)."""
        wheelbase = v["a"] + v["b"]
        front, rear = v["b"] / wheelbase, v["a"] / wheelbase
        per_side = 1 if cls.model == "half" else 2
        share = np.stack([front if c[0] == "f" else rear for c in CORNERS[cls.model]],
                         axis=1) / per_side
        return v["g"][:, None] * (v["ms"][:, None] * share + v["mu"])

    @classmethod
    def _masses(cls, v: dict[str, np.ndarray]) -> np.ndarray:
        """:attr:`body_mass` of the cars ``v``, (n, body, body)."""
        diagonal = np.stack([v["ms"]] + [v[name] for name in cls._INERTIAS], axis=1)
        return _diagonal(diagonal)

    @property
    def static_tyre_load(self) -> np.ndarray:
        """Static load of each tyre, N: the body's share by the lever rule plus the wheel,
        ``ms g b / (a + b) / 2 + mu_fl g`` at FL (no ``/ 2`` for the half car). DTLc at a
        corner is relative to it, as ``(ms + mu) g`` is for the quarter car (eq. 5)."""
        return self._loads(self._numbers([self]))[0]

    @property
    def body_mass(self) -> np.ndarray:
        """The body's mass matrix over :data:`~suspensim.signals.BODY_MOTIONS`."""
        return self._masses(self._numbers([self]))[0]

    @property
    def corner_geometry(self) -> np.ndarray:
        """Rows ``[1, x_i(, y_i)]``: the body's vertical displacement at each corner over
        (z, theta(, phi))."""
        return self._geometry(self._numbers([self]))[0]

    @property
    def suspension_stiffness(self) -> np.ndarray:
        """Stiffness over the corners' suspension travels, N/m (with the full car's
        anti-roll bars, each a spring between its axle's left and right travel)."""
        return self._stiffness(self._numbers([self]))[0]

    def scaled(self, ms: float, mu_factor: float = 1.0):
        """This car with sprung mass ``ms``, the inertias scaled with it (the same radii of
        gyration: the load spreads like the body), every unsprung mass times ``mu_factor``."""
        ms = check_positive("ms", ms)
        ratio = ms / self.ms
        try:
            mu = tuple(check_positive(f"mu {c.upper()}", m * mu_factor)
                       for c, m in zip(self.corners, self.mu))
        except SuspensionError as exc:
            raise SuspensionError(str(exc), argument="mu") from None
        # every other parameter is this car's, already checked: a Monte Carlo makes a car
        # per sample, and replace() checking each field of each took a fifth of a full
        # car's Python time (the same numbers: replace() stores float(value) as here)
        return self._rescaled(ms, mu, [check_positive(name, getattr(self, name) * ratio)
                                       for name in self._INERTIAS])

    def _rescaled(self, ms: float, mu: tuple[float, ...], inertias) -> _Body:
        """This car with ``ms``, ``mu`` and the :attr:`_INERTIAS` set, already checked."""
        out = copy.copy(self)
        object.__setattr__(out, "ms", ms)
        object.__setattr__(out, "mu", mu)
        for name, value in zip(self._INERTIAS, inertias, strict=True):
            object.__setattr__(out, name, value)
        return out

    def scaled_cars(self, ms, mu_factors) -> list:
        """:meth:`scaled` for each of ``ms`` and ``mu_factors`` (sequences of one length):
        the same cars, each field the same float, with one array operation per field for
        them all (a Monte Carlo's block); a value that is not positive and finite is
        refused as :meth:`scaled` refuses it."""
        try:
            ms = np.array(ms, dtype=float)
            mu = np.array(self.mu)[None] * np.array(mu_factors, dtype=float)[:, None]
            ratio = ms / self.ms
            inertias = [getattr(self, name) * ratio for name in self._INERTIAS]
            good = all(np.all(np.isfinite(x) & (x > 0)) for x in [ms, mu, *inertias])
        except (TypeError, ValueError):
            good = False
        if not good or ms.shape != mu.shape[:1]:
            return [self.scaled(m, f) for m, f in zip(ms, mu_factors, strict=True)]
        rows = zip(ms.tolist(), mu.tolist(), zip(*(x.tolist() for x in inertias)))
        return [self._rescaled(m, tuple(row), values) for m, row, values in rows]


@dataclass(frozen=True)
class HalfCar(_Body):
    """A half car (4 DOF: heave, pitch, front and rear wheel), SI units.

    One side of a car seen from the left, or a car whose sides move together: ``ms`` and
    ``iy`` are what this model's body carries. Per-corner parameters are one number (for
    both corners) or two, front then rear.

    Parameters
    ----------
    ms : float
        Sprung mass, kg.
    iy : float
        Pitch inertia of the body about its centre of gravity, kg m^2.
    a, b : float
        Centre of gravity to the front and to the rear axle, m.
    mu, ks, cs, kt, ct, z_max : float or (front, rear)
        Unsprung mass (kg), suspension stiffness (N/m) and damping (N s/m), tyre stiffness
        (N/m) and damping (N s/m, may be 0), travel limit (m), per corner.
    g : float
        Gravity, m/s^2.

    Examples
    --------
    >>> car = HalfCar(mu=[35, 40])
    >>> car.mu, car.ks
    ((35.0, 40.0), (30000.0, 30000.0))
    >>> HalfCar(mu=[35, 40, 45])
    Traceback (most recent call last):
    ...
    suspensim._checks.SuspensionError: mu must be one number or 2 (F, R); got 3 ([35, 40, 45])
    """

    model: ClassVar[str] = "half"
    _INERTIAS: ClassVar[tuple[str, ...]] = ("iy",)

    ms: float = 600.0
    iy: float = 900.0
    a: float = 1.2
    b: float = 1.5
    mu: float | tuple[float, ...] = (35.0, 40.0)
    ks: float | tuple[float, ...] = 30_000.0
    cs: float | tuple[float, ...] = 1200.0
    kt: float | tuple[float, ...] = 200_000.0
    ct: float | tuple[float, ...] = 0.0
    z_max: float | tuple[float, ...] = 0.1
    g: float = 9.81

    def __post_init__(self):
        self._check(("ms", "iy", "a", "b", "g"))

    @staticmethod
    def _geometry(v: dict[str, np.ndarray]) -> np.ndarray:
        """Rows ``[1, x_i]`` of the cars ``v`` (:meth:`_numbers`): the body's vertical
        displacement at each corner over (z, theta), (n, 2, 2)."""
        one = np.ones_like(v["a"])
        return np.stack([np.stack([one, v["a"]], axis=1),
                         np.stack([one, -v["b"]], axis=1)], axis=1)

    @staticmethod
    def _stiffness(v: dict[str, np.ndarray]) -> np.ndarray:
        """The suspension stiffness over the corners' travels, N/m, (n, 2, 2)."""
        return _diagonal(v["ks"])


@dataclass(frozen=True)
class FullCar(_Body):
    """A full car (7 DOF: heave, pitch, roll, four wheels), SI units.

    Per-corner parameters are one number (for every corner) or four, FL, FR, RL, RR.
    ``track`` is one width or (front, rear). The centre of gravity is on the centreline.

    Parameters
    ----------
    ms : float
        Sprung mass, kg.
    iy, ix : float
        Pitch and roll inertia of the body about its centre of gravity, kg m^2.
    a, b : float
        Centre of gravity to the front and to the rear axle, m.
    track : float or (front, rear)
        Track width, m.
    mu, ks, cs, kt, ct, z_max : float or (FL, FR, RL, RR)
        As for :class:`HalfCar`, per corner.
    anti_roll_front, anti_roll_rear : float
        Roll stiffness of each axle's anti-roll bar, N m/rad (0: none): the moment on the
        body per rad of roll with the wheels held. At the wheels it is a spring of
        ``anti_roll / track^2`` N/m between the two sides' suspension travels.
    g : float
        Gravity, m/s^2.

    Examples
    --------
    >>> car = FullCar()
    >>> car.mu
    (35.0, 35.0, 40.0, 40.0)
    >>> [round(float(x), 2) for x in car.static_tyre_load]
    [3613.35, 3613.35, 3008.4, 3008.4]
    """

    model: ClassVar[str] = "full"
    _INERTIAS: ClassVar[tuple[str, ...]] = ("iy", "ix")

    ms: float = 1200.0
    iy: float = 1800.0
    ix: float = 400.0
    a: float = 1.2
    b: float = 1.5
    track: float | tuple[float, float] = 1.55
    mu: float | tuple[float, ...] = (35.0, 35.0, 40.0, 40.0)
    ks: float | tuple[float, ...] = 30_000.0
    cs: float | tuple[float, ...] = 1200.0
    kt: float | tuple[float, ...] = 200_000.0
    ct: float | tuple[float, ...] = 0.0
    z_max: float | tuple[float, ...] = 0.1
    anti_roll_front: float = 0.0
    anti_roll_rear: float = 0.0
    g: float = 9.81

    def __post_init__(self):
        self._check(("ms", "iy", "ix", "a", "b", "g"))
        object.__setattr__(self, "track", _per_corner("track", self.track, ("front", "rear")))
        for name in ("anti_roll_front", "anti_roll_rear"):
            object.__setattr__(self, name, check_nonnegative(name, getattr(self, name)))

    @property
    def warp(self) -> np.ndarray:
        """The road's warp as a unit row ``l`` over the states of :func:`state_space`,
        with ``l A = 0`` and ``l B = 0``: the travel plus tyre deflection of each corner
        weighted by ``+-1/track`` of its axle (FL and RR plus, FR and RL minus), so that
        ``l x' = -(weights) . zr'``, whatever the masses, springs, dampers and forces
        (``d' + e' = T v_b - zr'`` at every corner, and the weights make ``T`` vanish:
        heave, pitch and roll move no warp). Its sign is arbitrary, as a null vector's.
        """
        tf, tr = self.track
        w = np.array([1.0 / tf, -1.0 / tf, -1.0 / tr, 1.0 / tr])
        row = np.concatenate([w, w, np.zeros(3 + 4)])
        return row / np.linalg.norm(row)

    @staticmethod
    def _geometry(v: dict[str, np.ndarray]) -> np.ndarray:
        """Rows ``[1, x_i, y_i]`` of the cars ``v`` (:meth:`_numbers`): the body's
        vertical displacement at each corner over (z, theta, phi), (n, 4, 3)."""
        a, b, tf, tr = v["a"], v["b"], v["track"][:, 0], v["track"][:, 1]
        one = np.ones_like(a)
        rows = [(a, tf / 2), (a, -tf / 2), (-b, tr / 2), (-b, -tr / 2)]
        return np.stack([np.stack([one, x, y], axis=1) for x, y in rows], axis=1)

    @staticmethod
    def _stiffness(v: dict[str, np.ndarray]) -> np.ndarray:
        """The suspension stiffness over the corners' travels, N/m, (n, 4, 4): the
        springs, and each anti-roll bar as a spring between its axle's left and right
        travel."""
        K = _diagonal(v["ks"])
        for axle, bar in enumerate((v["anti_roll_front"], v["anti_roll_rear"])):
            k = (bar / v["track"][:, axle] ** 2)[:, None, None]
            i = 2 * axle
            K[:, i:i + 2, i:i + 2] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
        return K


#: Any model of the car.
Car = QuarterCar | HalfCar | FullCar


def model_of(car) -> str:
    """The model of ``car``: "quarter", "half" or "full"."""
    if isinstance(car, QuarterCar):
        return "quarter"
    if isinstance(car, (HalfCar, FullCar)):
        return car.model
    raise SuspensionError(f"vehicle must be a QuarterCar, HalfCar or FullCar; got {car!r}",
                          argument="vehicle")


def _diagonal(d: np.ndarray) -> np.ndarray:
    """Each row of ``d`` (n, k) as a diagonal matrix, (n, k, k)."""
    n, k = d.shape
    out = np.zeros((n, k, k))
    out[:, np.arange(k), np.arange(k)] = d
    return out


def _parts(cars) -> dict[str, np.ndarray]:
    """Every model as body, corner geometry and per-corner diagonal matrices, for cars of
    one model, stacked (a car per leading row): each part one array operation over the
    cars (a Monte Carlo's block: a part per car took a fifth of a full car's loop)."""
    cars = list(cars)
    first = cars[0]
    if isinstance(first, QuarterCar):
        one = {k: np.array([[getattr(c, k)] for c in cars])[:, :, None]
               for k in ("ms", "mu", "ks", "cs", "kt", "ct")}
        return {"Mb": one["ms"], "T": np.ones((len(cars), 1, 1)), "Mu": one["mu"],
                "Ks": one["ks"], "Cs": one["cs"], "Kt": one["kt"], "Ct": one["ct"],
                "z_max": np.array([[c.z_max] for c in cars]),
                "load": np.array([[c.static_tyre_load] for c in cars])}
    v = type(first)._numbers(cars)
    return {"Mb": first._masses(v), "T": first._geometry(v), "Mu": _diagonal(v["mu"]),
            "Ks": first._stiffness(v), "Cs": _diagonal(v["cs"]), "Kt": _diagonal(v["kt"]),
            "Ct": _diagonal(v["ct"]), "z_max": v["z_max"], "load": first._loads(v)}


def mass_stiffness_damping(car: Car) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``M``, ``K``, ``C`` of ``M q'' + C q' + K q = f`` for ``q = [body; wheels]``.

    The body coordinates are :data:`~suspensim.signals.BODY_MOTIONS` of the model (z,
    theta, phi), the wheels' their vertical displacements in corner order; the road held
    at zero. The suspension acts on the travel ``d = T q_body - z_wheel``, the tyre on the
    wheel's displacement.
    """
    model_of(car)
    p = {k: v[0] for k, v in _parts([car]).items()}
    nb, nc = p["Mb"].shape[0], p["Mu"].shape[0]
    M = np.zeros((nb + nc, nb + nc))
    M[:nb, :nb], M[nb:, nb:] = p["Mb"], p["Mu"]
    travel = np.hstack([p["T"], -np.eye(nc)])
    K = travel.T @ p["Ks"] @ travel
    C = travel.T @ p["Cs"] @ travel
    K[nb:, nb:] += p["Kt"]
    C[nb:, nb:] += p["Ct"]
    return M, K, C


@dataclass(frozen=True, eq=False)
class NamedStateSpace:
    """``x' = A x + B u + E w``, ``y = C x + D u``, every row and column named.

    ``u`` is the actuator force at every corner (``inputs``), ``w`` the road velocity under
    every wheel (``disturbances``), ``x`` as ``states``, ``y`` as ``outputs``
    (:func:`~suspensim.signals.model_states`, :func:`~suspensim.signals.model_outputs`).
    """

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    disturbances: tuple[str, ...]
    outputs: tuple[str, ...]

    def output(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """The rows of ``C`` and ``D`` of output ``name``."""
        if name not in self.outputs:
            raise SuspensionError(f"output must be one of {', '.join(self.outputs)}; got "
                                  f"{name!r}", argument="output")
        i = self.outputs.index(name)
        return self.C[i], self.D[i]


def state_space(car: Car) -> NamedStateSpace:
    """The state space of any model, with named states, inputs and outputs.

    ``x = [d (travel per corner), e (tyre deflection per corner), body velocities, wheel
    velocities]``; with ``T`` the corner geometry (:attr:`FullCar.corner_geometry`),
    ``d' = T v_b - v_u``, ``e' = v_u - w``, and eq. 1 at every corner:
    ``M_b v_b' = T' (u - K_s d - C_s d')``, ``M_u v_u' = K_s d + C_s d' - u - K_t e - C_t e'``.
    For a :class:`~suspensim.vehicle.QuarterCar` it is eq. 3, 5 and 7 (its
    :meth:`~suspensim.vehicle.QuarterCar.matrices`) with the paper's names.

    The full car has one state more than its 14 absolute ones: the warp of ``d + e``
    (FL - FR - RL + RR) is minus the road's warp, an integrator of the road's warp
    velocity that no force moves (a pole at 0 that is no vibration mode).
    """
    model = model_of(car)
    A, B, E, C, D = state_space_arrays([car])
    return NamedStateSpace(A[0], B[0], E[0], C[0], D[0], model_states(model),
                           model_forces(model), model_road_inputs(model),
                           model_outputs(model))


def state_space_arrays(cars) -> tuple[np.ndarray, ...]:
    """``A``, ``B``, ``E``, ``C``, ``D`` of :func:`state_space` for cars of one model,
    stacked (a car per leading row): one batched product per block instead of one small
    product per car (a Monte Carlo's cars, :func:`~suspensim.bodyloop.body_closed_loops`).
    :func:`state_space` is this for one car, so a car's matrices are the same bits alone
    and in a batch."""
    cars = list(cars)
    model = model_of(cars[0])
    if any(model_of(c) != model for c in cars):
        raise SuspensionError("the cars of one state space share a model", argument="cars")
    p = _parts(cars)
    Mb, T, Mu = p["Mb"], p["T"], p["Mu"]
    Ks, Cs, Kt, Ct = p["Ks"], p["Cs"], p["Kt"], p["Ct"]
    m, nb, nc = len(cars), Mb.shape[1], Mu.shape[1]
    n = 3 * nc + nb
    d, e = slice(0, nc), slice(nc, 2 * nc)
    vb, vu = slice(2 * nc, 2 * nc + nb), slice(2 * nc + nb, n)
    eye = np.eye(nc)
    Tt = np.swapaxes(T, 1, 2)
    # the suspension force at each corner, f = Ks d + Cs d', as a row block over x
    spring = np.zeros((m, nc, n))
    spring[:, :, d] = Ks
    spring[:, :, vb] = Cs @ T
    spring[:, :, vu] = -Cs
    tyre = np.zeros((m, nc, n))
    tyre[:, :, e] = Kt
    tyre[:, :, vu] = Ct
    A = np.zeros((m, n, n))
    A[:, d, vb], A[:, d, vu] = T, -eye
    A[:, e, vu] = eye
    Mb_inv, Mu_inv = np.linalg.inv(Mb), np.linalg.inv(Mu)
    A[:, vb] = -Mb_inv @ Tt @ spring
    A[:, vu] = Mu_inv @ (spring - tyre)
    B = np.zeros((m, n, nc))
    B[:, vb] = Mb_inv @ Tt
    B[:, vu] = -Mu_inv
    E = np.zeros((m, n, nc))
    E[:, e] = -eye
    E[:, vu] = Mu_inv @ Ct

    body_acc, body_acc_u = A[:, vb], B[:, vb]
    unit = np.broadcast_to(np.eye(n), (m, n, n))
    none = np.zeros((m, nc, nc))
    rows = {
        "swsc": (unit[:, d] / p["z_max"][:, :, None], none),
        "dtlc": (unit[:, e] * (np.diagonal(Kt, axis1=1, axis2=2) / p["load"])[:, :, None],
                 none),
        "body": (body_acc, body_acc_u),
        "corner_acc": (T @ body_acc, T @ body_acc_u),
        "force": (np.zeros((m, nc, n)), np.broadcast_to(eye, (m, nc, nc))),
        "travel": (unit[:, d], none),
        "acc_measured": (T @ body_acc, T @ body_acc_u),
    }
    order = ("swsc", "dtlc", "body", "corner_acc", "force", "travel", "acc_measured")
    if model == "quarter":
        order = tuple(k for k in order if k != "corner_acc")
    C = np.concatenate([rows[k][0] for k in order], axis=1)
    D = np.concatenate([rows[k][1] for k in order], axis=1)
    return A, B, E, C, D


@dataclass(frozen=True)
class BodyMassRanges:
    """Uniform uncertainty of a whole car's masses, relative to the nominal car.

    The sprung mass ranges over ``ms (1 +- ms_spread)`` with the inertias scaled with it
    (:meth:`HalfCar.scaled`: the same radii of gyration); every unsprung mass over
    ``mu (1 +- mu_spread)``, together. The default is Table 1's relative spread (ms
    +-1.25 %, mu +-3.51 %), as the quarter car's default ranges; 0 fixes a mass.

    Examples
    --------
    >>> r = BodyMassRanges()
    >>> round(r.ms_spread, 5), round(r.mu_spread, 5)
    (0.01247, 0.03509)
    >>> cars = r.cars(FullCar(), [[0.0, 1.0]])
    >>> round(cars[0].ms, 3), round(cars[0].iy / cars[0].ms, 6), cars[0].mu[0] > 35
    (1185.031, 1.5, True)
    """

    ms_spread: float = PAPER_RANGES.spread["ms"]
    mu_spread: float = PAPER_RANGES.spread["mu"]

    def __post_init__(self):
        for name in ("ms_spread", "mu_spread"):
            value = check_nonnegative(name, getattr(self, name))
            if value >= 1:
                raise SuspensionError(f"{name} must be < 1 (a fraction of the nominal "
                                      f"mass); got {value!r}", argument=name)
            object.__setattr__(self, name, value)

    def cars(self, car: HalfCar | FullCar, uniforms) -> list:
        """One car per row of ``uniforms`` (shape (n, 2), in [0, 1)): ms, then mu."""
        u = np.atleast_2d(np.asarray(uniforms, dtype=float))
        if u.ndim != 2 or u.shape[1] != 2:
            raise SuspensionError(f"uniforms must have shape (n, 2); got {u.shape}",
                                  argument="uniforms")
        return car.scaled_cars(car.ms * (1 + self.ms_spread * (2 * u[:, 0] - 1)),
                               1 + self.mu_spread * (2 * u[:, 1] - 1))

    def corners(self, car: HalfCar | FullCar) -> list:
        """The cars at the corners of the ranges."""
        return self.cars(car, [[a, b] for a in (0.0, 1.0) for b in (0.0, 1.0)])


def _body_from_table(model: str, table: dict, where: str) -> HalfCar | FullCar:
    cls = HalfCar if model == "half" else FullCar
    allowed = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise SuspensionError(f"{where}: unknown vehicle parameter(s) {unknown} of a {model} "
                              f"car; allowed: model, {', '.join(allowed)}", argument=unknown[0])
    values = {}
    for key, value in table.items():
        items = value if isinstance(value, list) else [value]
        for item in items:
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise SuspensionError(f"vehicle.{key}: must be a number or a list of numbers, "
                                      f"got {value!r}", argument=key)
            check_finite(f"vehicle.{key}", item)
        values[key] = tuple(value) if isinstance(value, list) else value
    return cls(**values)


def body_from_table(table, where: str = "vehicle") -> HalfCar | FullCar:
    """The half or full car of a vehicle file's keys given as a mapping (``model`` among
    them), as :func:`load_vehicle` reads them from a file: per-corner keys one number or
    a list in corner order, keys left out at the class's defaults (the example car).

    Raises
    ------
    SuspensionError
        A model other than "half" or "full" (argument ``model``), or one line naming the
        key as :func:`load_vehicle` does.

    Examples
    --------
    >>> body_from_table({"model": "half", "mu": [30, 45]}).mu
    (30.0, 45.0)
    """
    table = dict(table)
    model = table.pop("model", "quarter")
    if model not in ("half", "full"):
        raise SuspensionError(f"{where}.model must be 'half' or 'full' for a whole car; got "
                              f"{model!r}", argument="model")
    return _body_from_table(model, table, where)


def load_vehicle(path: str | Path) -> Car:
    """The car of a vehicle file, whichever model it names (``model = "quarter"`` by default).

    A quarter-car file reads as :func:`~suspensim.vehicle.load_vehicle_toml`; a half or
    full car takes the fields of :class:`HalfCar` or :class:`FullCar`, per-corner ones as
    one number or a list in corner order, and keeps the class's defaults for the rest.

    Raises
    ------
    SuspensionError
        One line naming the key: unknown, not a number, a list of the wrong length, or a
        value out of range.
    """
    model, table = read_vehicle_table(path)
    if model == "quarter":
        return load_vehicle_toml(path)
    return _body_from_table(model, table, f"vehicle file {str(path)!r}")
