"""The finite-state law of the half and the full car: its sensors, its structure, two designs.

The law reads what a car carries (docs/vehicle.md, "The finite-state law for the
vehicle"): the suspension travel ``d`` at every corner, body accelerometers at some
corners (:data:`DEFAULT_ACCELEROMETERS`: three on the full car, which fix heave, pitch and
roll; two on the half car) and its own last forces ``u[k-1]``, which with the physical
timing of docs/conventions.md are the forces acting when the sensors are read at kT-.
From the body's equation ``M_b q_b'' = T' (u - K_s d - C_s d')`` (eq. 1 at every
corner) it knows the dampers' force on the body, ``p = T' C_s d'`` (eq. 19-21 for the
vehicle), and commands ``u = -K_d d - K_v p`` (eq. 22 for the vehicle). Noise-free that
is the state feedback ``u = -K_fs x`` with ``K_fs = [K_d, K_v] C_y``
(:func:`structure_rows`): no gain on the tyre deflections, the velocity gains in
relative-velocity form and in the row space the body sees. Two designs:
:func:`body_fslqr_design` (eq. 15-18 generalised: the projection of the LQR gain of
weights that cost least once projected, its missed share bounded; or, ``objective=
"structure"``, of the weights whose gain the structure reproduces best) and
:func:`body_h2_design` (the structured gains that minimise the stationary cost on the
discrete loop, exact gradients).
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal, get_args

import numpy as np
import scipy.linalg
import scipy.optimize

from .._blas import one_blas_thread
from .._checks import SuspensionError, check_int, check_positive, check_time_step
from ..bodies import FullCar, HalfCar, state_space
from ..bodyloop import block_stationary_covariance, body_closed_loop
from ..closedloop import balancing, continuous_poles, solve_stein
from ..law import DiscreteLaw
from ..roads import WHITE_NOISE_INTENSITY, RandomRoad
from ..sensors import DEFAULT_NOISE, SensorNoise
from ..signals import ACCELEROMETERS, BODY_MOTIONS, CORNERS, corner_signal, corner_signals
from ._optimise import _bfgs, smallest_damping
from .base import Controller
from .body_lqr import DEFAULT_BODY_WEIGHTS, body_lqr_design
from .fslqr import FSLQR
from .h2 import H2FSLQR

__all__ = [
    "DEFAULT_ACCELEROMETERS",
    "DEFAULT_EPSILON",
    "DEFAULT_LOWER",
    "DEFAULT_UPPER",
    "DESIGN_ROAD",
    "FREE_WEIGHTS",
    "FiniteStateDesign",
    "OBJECTIVES",
    "Objective",
    "body_finite_state",
    "body_finite_state_design",
    "body_fslqr_design",
    "body_h2_design",
    "design_cost",
    "finite_state_law",
    "missed_force_share",
    "projected_gains",
    "structure_rows",
    "velocity_estimator",
]

#: The corners that carry a body accelerometer by default (:data:`~suspensim.signals.ACCELEROMETERS`).
DEFAULT_ACCELEROMETERS = ACCELEROMETERS

#: The road the designs are made for: class C at 100 km/h (the middle of the full car's
#: study, 50-130 km/h; the wheelbase delay line is 97 steps per track at 1 ms).
DESIGN_ROAD = RandomRoad("C", 100.0)
#: The weights the generalised FSLQR search moves (the same at every corner, by the base
#: names of :func:`~suspensim.controllers.body_lqr.body_lqr_design`), and their box.
FREE_WEIGHTS = ("swsc", "dtlc", "acc_corners", "force")
DEFAULT_LOWER = (1.0, 1.0, 1.0, 1e-8)
DEFAULT_UPPER = (1e4, 1e4, 1e4, 1e-4)
#: The weight searches of :func:`body_fslqr_design`.
Objective = Literal["cost", "structure"]
OBJECTIVES = get_args(Objective)
#: The missed share the cost search allows: the least round value that admits the
#: projected LQR of Table 2's weights on the full car (0.090 on full.toml, its warp
#: mode, which no body sensor sees; 1.3e-4 on half.toml); at 0.01 the full car's best
#: law costs twice as much, above 0.1 it gains less than 0.1 % (docs/vehicle.md).
DEFAULT_EPSILON = 0.1


def _check_car(car, road=None):
    if not isinstance(car, (HalfCar, FullCar)):
        raise SuspensionError(f"vehicle must be a HalfCar or FullCar; got {car!r}",
                              argument="vehicle")
    if road is not None and not isinstance(road, RandomRoad):
        raise SuspensionError(f"the finite-state designs need a RandomRoad; got "
                              f"{type(road).__name__}", argument="road")


def _sensor_corners(car, accelerometers) -> tuple[str, ...]:
    """The accelerometers' corners, checked: known corners that fix every body motion."""
    corners = CORNERS[car.model]
    motions = BODY_MOTIONS[car.model]
    chosen = DEFAULT_ACCELEROMETERS[car.model] if accelerometers is None else accelerometers
    chosen = (chosen,) if isinstance(chosen, str) else tuple(chosen)
    for c in chosen:
        if c not in corners:
            raise SuspensionError(f"accelerometers must be corners of the {car.model} car "
                                  f"({', '.join(corners)}); got {c!r}",
                                  argument="accelerometers")
    rows = car.corner_geometry[[corners.index(c) for c in chosen]]
    if len(chosen) < len(motions) or np.linalg.matrix_rank(rows) < len(motions):
        raise SuspensionError(
            f"accelerometers at {list(chosen)} do not fix the body's "
            f"{', '.join(motions)} accelerations: a {car.model} car needs "
            f"{len(motions)} at distinct corners{' not on one line' if len(motions) > 2 else ''}"
            f", e.g. {list(DEFAULT_ACCELEROMETERS[car.model])}", argument="accelerometers")
    return chosen


def structure_rows(car: HalfCar | FullCar) -> np.ndarray:
    """``C_y``, rows over the state of :func:`~suspensim.bodies.state_space`: the travel at
    every corner, then the dampers' force on each body motion, ``p = T' C_s d'`` with
    ``d' = T v_b - v_u``. A finite-state gain is ``K_fs = Theta C_y``."""
    _check_car(car)
    nc, nb = len(car.corners), len(BODY_MOTIONS[car.model])
    T, Cs = car.corner_geometry, np.diag(car.cs)
    rows = np.zeros((nc + nb, 3 * nc + nb))
    rows[:nc, :nc] = np.eye(nc)
    rows[nc:, 2 * nc:2 * nc + nb] = T.T @ Cs @ T
    rows[nc:, 2 * nc + nb:] = -T.T @ Cs
    return rows


def velocity_estimator(car: HalfCar | FullCar, accelerometers=None):
    """``(E_d, E_a, E_u)`` of the estimate ``p = E_d d + E_a a + E_u u[k-1]``.

    The body's accelerations from the accelerometers, ``q_b'' = T_s^+ a`` (exact for as
    many as the body has motions, least squares for more), then the body's equation:
    ``T' C_s d' = T' (u - K_s d) - M_b q_b''`` with the nominal car's ``M_b``, ``K_s``
    (anti-roll bars included) and ``T``. ``a`` is in the order of ``accelerometers``.
    """
    _check_car(car)
    chosen = _sensor_corners(car, accelerometers)
    T = car.corner_geometry
    Ts = T[[car.corners.index(c) for c in chosen]]
    return -T.T @ car.suspension_stiffness, -car.body_mass @ np.linalg.pinv(Ts), T.T.copy()


def _theta(car, travel_gain, velocity_gain):
    nc, nb = len(car.corners), len(BODY_MOTIONS[car.model])
    Kd = np.asarray(travel_gain, dtype=float)
    Kv = np.asarray(velocity_gain, dtype=float)
    if Kd.shape != (nc, nc) or Kv.shape != (nc, nb):
        raise SuspensionError(f"Incompatible dimensions of the finite-state gains; expected "
                              f"travel ({nc}, {nc}) and body velocity ({nc}, {nb}), found "
                              f"{Kd.shape} and {Kv.shape}", argument="gain")
    return Kd, Kv


def _structured(car, gain):
    """``(K_d, K_v)`` of a state feedback that has the finite-state structure."""
    Cy = structure_rows(car)
    nc = len(car.corners)
    if gain.shape != (nc, Cy.shape[1]):
        raise SuspensionError(f"Incompatible dimensions of gain; expected ({nc}, "
                              f"{Cy.shape[1]}), found {gain.shape}", argument="gain")
    theta = np.linalg.lstsq(Cy.T, gain.T, rcond=None)[0].T
    outside = np.max(np.abs(gain - theta @ Cy))
    if outside > 1e-9 * max(np.max(np.abs(gain)), 1e-300):
        raise SuspensionError(f"gain is not finite-state: {outside:.3g} of it is on "
                              "states the law does not know (tyre deflections, absolute "
                              "velocities, the warp's travel rate); give "
                              "projected_gains(car, gain)", argument="gain")
    return theta[:, :nc], theta[:, nc:]


@dataclass(frozen=True, eq=False)
class FiniteStateDesign:
    """A finite-state law of a whole car, ``u = -K_d d - K_v p``, and what it costs.

    Attributes
    ----------
    method : {"fslqr", "h2"}
        How the gains were made.
    car : HalfCar or FullCar
        The nominal car the law's estimate uses.
    travel_gain : ndarray (corners, corners)
        ``K_d``, N/m: the force at each corner per m of travel at each corner.
    velocity_gain : ndarray (corners, body motions)
        ``K_v``: the force at each corner per N (N m) of the dampers' force (moment) on
        each body motion, ``p = T' C_s d'``.
    accelerometers : tuple of str
        The accelerometers' corners.
    weights : dict
        The cost's weight of every output (by full name); for "fslqr", the cost the law
        is judged by, not the weights its LQR gain came from (``lqr_weights``).
    cost, lqr_cost, passive_cost : float
        The stationary cost ``E[y' W y]`` at the samples on the design loop, of this law,
        of full-state LQR (:func:`~suspensim.controllers.body_lqr.body_lqr_design` for
        the same weights) and of the passive car.
    spectral_radius, damping : float
        The loop's largest |pole| (car and law) and smallest damping ratio.
    road, dt, tracks
        The design loop.
    details : dict
        What the design found: "fslqr" its ``objective`` ("cost" or "structure"),
        ``lqr_weights``, ``missed_share`` (the LQR force's share that the structure
        misses), ``within_limits``, ``starts``, ``seed``, and for "cost" ``epsilon``,
        ``missed_share_bound``, ``start_cost``, ``start_missed_share``,
        ``evaluations``; "h2" its ``iterations``, ``converged``, ``gradient_norm``,
        ``start``.
    """

    method: str
    car: HalfCar | FullCar
    travel_gain: np.ndarray
    velocity_gain: np.ndarray
    accelerometers: tuple[str, ...]
    weights: dict[str, float]
    cost: float
    lqr_cost: float
    passive_cost: float
    spectral_radius: float
    damping: float
    road: RandomRoad
    dt: float
    tracks: str
    details: dict = field(default_factory=dict)

    @property
    def gain(self) -> np.ndarray:
        """As a state feedback ``u = -gain x`` over the car's state (noise-free)."""
        return np.hstack([self.travel_gain, self.velocity_gain]) @ structure_rows(self.car)

    @property
    def relative_cost(self) -> float:
        """``cost / lqr_cost``: 1 is full-state LQR's."""
        return self.cost / self.lqr_cost

    def law(self, dt: float | None = None) -> DiscreteLaw:
        """The law that runs in the car (:func:`finite_state_law`), at ``dt`` (the design's)."""
        return finite_state_law(self.car, self, self.dt if dt is None else dt,
                                self.accelerometers)

    def named_gains(self) -> dict:
        """``{"travel": {force_c: {suspension_travel_c: N/m}}, "body_velocity": {force_c:
        {heave|pitch|roll: ...}}}``."""
        model = self.car.model
        forces = corner_signals("force", model)
        travels = corner_signals("suspension_travel", model)
        motions = BODY_MOTIONS[model]
        return {"travel": {f: dict(zip(travels, map(float, row)))
                           for f, row in zip(forces, self.travel_gain)},
                "body_velocity": {f: dict(zip(motions, map(float, row)))
                                  for f, row in zip(forces, self.velocity_gain)}}

    def to_dict(self) -> dict:
        return {"method": self.method, "model": self.car.model,
                "sensors": {"travel": list(corner_signals("travel_measured", self.car.model)),
                            "accelerometers": [corner_signal("acc_measured", c)
                                               for c in self.accelerometers],
                            "last_forces": list(corner_signals("force", self.car.model))},
                "gains": self.named_gains(), "cost": self.cost, "lqr_cost": self.lqr_cost,
                "passive_cost": self.passive_cost, "relative_cost": self.relative_cost,
                "spectral_radius": self.spectral_radius, "damping": self.damping,
                "weights": dict(self.weights),
                **{k: (list(v) if isinstance(v, tuple) else v) for k, v in self.details.items()}}


def finite_state_law(car: HalfCar | FullCar, design_or_gain, dt: float,
                     accelerometers=None) -> DiscreteLaw:
    """The finite-state law that runs in the car, on its sensors and its last forces.

    ``u[k] = -K_d d[k] - K_v p[k]`` with ``p = E_d d + E_a a + E_u u[k-1]``
    (:func:`velocity_estimator`): ``reads`` the travel at every corner and the
    accelerometers (``travel_measured_fl``, ..., ``acc_measured_fl``, ...), state its last
    forces (``c[k] = u[k-1]``, so ``Ac = Cc``, ``Bc = Dc``). Noise-free, with the sensors
    read at kT-, its force is ``-K_fs x[k]`` exactly (the vehicle's eq. 22).

    Parameters
    ----------
    design_or_gain : FiniteStateDesign, (travel_gain, velocity_gain) or ndarray
        The gains ``K_d`` (corners, corners) and ``K_v`` (corners, body motions), or a
        state feedback ``K_fs`` (corners, states) of the finite-state structure (one
        that is not is refused: :func:`projected_gains` gives its nearest).
    accelerometers : sequence of corner names, optional
        Default the design's, or :data:`DEFAULT_ACCELEROMETERS`.

    Examples
    --------
    >>> car = FullCar()
    >>> law = finite_state_law(car, (np.zeros((4, 4)), np.eye(4, 3)), 1e-3)
    >>> law.reads[3:]
    ('travel_measured_rr', 'acc_measured_fl', 'acc_measured_fr', 'acc_measured_rl')
    >>> law.Dc.shape, law.n_states
    ((4, 7), 4)
    >>> finite_state_law(car, (np.zeros((4, 4)), np.eye(4, 3)), 1e-3, ["fl", "fr"])
    Traceback (most recent call last):
    ...
    suspensim._checks.SuspensionError: accelerometers at ['fl', 'fr'] do not fix the body's heave, pitch, roll accelerations: a full car needs 3 at distinct corners not on one line, e.g. ['fl', 'fr', 'rl']
    """
    _check_car(car)
    dt = check_time_step(dt)
    if isinstance(design_or_gain, FiniteStateDesign):
        Kd, Kv = design_or_gain.travel_gain, design_or_gain.velocity_gain
        if accelerometers is None:
            accelerometers = design_or_gain.accelerometers
    elif isinstance(design_or_gain, np.ndarray) and design_or_gain.ndim == 2:
        Kd, Kv = _structured(car, design_or_gain)
    else:
        try:
            Kd, Kv = design_or_gain
        except (TypeError, ValueError):
            raise SuspensionError("the finite-state law takes a FiniteStateDesign, "
                                  "(travel_gain, velocity_gain) or a finite-state gain "
                                  "over the state", argument="gain") from None
        Kd, Kv = _theta(car, Kd, Kv)
    chosen = _sensor_corners(car, accelerometers)
    Ed, Ea, Eu = velocity_estimator(car, chosen)
    Dc = np.hstack([-(Kd + Kv @ Ed), -Kv @ Ea])
    Cc = -Kv @ Eu
    reads = (corner_signals("travel_measured", car.model)
             + tuple(corner_signal("acc_measured", c) for c in chosen))
    return DiscreteLaw(Cc, Dc, Cc, Dc, "sensors", dt, reads=reads)


def _state_covariance(car, gain, road: RandomRoad) -> np.ndarray | None:
    """The state covariance of the continuous car under ``u = -gain x``, every wheel on
    its own road of eq. 24 (no wheelbase correlation: a metric of the states' sizes).

    ``q = [x, zr]``; the full car's ``l'x - l'E zr`` (the road warp, constant) is left out.
    None if ``gain`` does not stabilise the car.
    """
    ss = state_space(car)
    nx, nc = ss.B.shape
    a, b = road.pole, road.gain
    A = np.zeros((nx + nc, nx + nc))
    A[:nx, :nx] = ss.A - ss.B @ gain
    A[:nx, nx:] = -a * ss.E
    A[nx:, nx:] = -a * np.eye(nc)
    G = b * math.sqrt(WHITE_NOISE_INTENSITY) * np.vstack([ss.E, np.eye(nc)])
    fixed = scipy.linalg.null_space(np.hstack([ss.A, ss.B]).T)
    V = np.eye(nx + nc)
    if fixed.size:
        warp = fixed[:, 0]
        V = scipy.linalg.null_space(np.concatenate([warp, -ss.E.T @ warp])[None, :])
    Az, Gz = V.T @ A @ V, V.T @ G
    if np.max(np.linalg.eigvals(Az).real) >= 0:
        return None
    S = scipy.linalg.solve_continuous_lyapunov(Az, -Gz @ Gz.T)
    return (V @ S @ V.T)[:nx, :nx]


def _excess(car, gain, road: RandomRoad, rms_limit: float) -> float:
    """How far the SWSc and DTLc RMS of every corner under ``u = -gain x`` on ``road``
    exceed ``rms_limit`` (sum of relative excesses; inf if the car is not stabilised)."""
    Sx = _state_covariance(car, gain, road)
    if Sx is None:
        return math.inf
    nc = len(car.corners)
    var = np.diag(Sx)
    swsc = np.sqrt(np.maximum(var[:nc], 0.0)) / np.array(car.z_max)
    dtlc = np.array(car.kt) * np.sqrt(np.maximum(var[nc:2 * nc], 0.0)) / car.static_tyre_load
    rms = np.concatenate([swsc, dtlc])
    return float(np.sum(np.maximum(rms / rms_limit - 1.0, 0.0)))


def projected_gains(car: HalfCar | FullCar, gain, road: RandomRoad = DESIGN_ROAD):
    """The finite-state gains nearest to the state feedback ``gain`` and the share missed.

    ``Theta = E[u y'] E[y y']^-1``, ``y = C_y x`` (:func:`structure_rows`): the best
    prediction of the force ``u = -gain x`` from what the law knows, with the states'
    covariance of the loop ``gain`` closes on ``road`` (:func:`missed_force_share`).

    Returns
    -------
    (travel_gain, velocity_gain, missed)
    """
    _check_car(car, road)
    Cy = structure_rows(car)
    Sx = _state_covariance(car, gain, road)
    if Sx is None:
        raise SuspensionError("gain does not stabilise the car: a projection needs the "
                              "states' stationary covariance", argument="gain")
    Suy, Syy = gain @ Sx @ Cy.T, Cy @ Sx @ Cy.T
    theta = np.linalg.solve(Syy, Suy.T).T
    total = float(np.trace(gain @ Sx @ gain.T))
    missed = max(total - float(np.trace(theta @ Suy.T)), 0.0) / total
    nc = len(car.corners)
    return theta[:, :nc], theta[:, nc:], missed


def missed_force_share(car: HalfCar | FullCar, gain, road: RandomRoad = DESIGN_ROAD) -> float:
    """The generalised eq. 16: of the force ``u = -gain x`` on ``road``, the share of its
    variance that no finite-state law reproduces,
    ``min_Theta E|u - (-Theta C_y x)|^2 / E|u|^2`` (0: the gain is finite-state)."""
    return projected_gains(car, gain, road)[2]


class _Loop:
    """The design loop, affine in the gains ``Theta`` (the structure's, scaled by
    ``scale``): ``F = F0 + sum_i phi_i F_i``, the weighted outputs likewise.

    The law's sensor noise enters through its gains: ``u = -Theta (y + M n)`` with ``n``
    the travel and accelerometer noise of one sample, ``M = [[I, 0], [E_d, E_a]]``
    (:func:`velocity_estimator`), so the loop's noise input ``-B_u Theta M sigma`` and its
    outputs' ``-D_u Theta M sigma`` are affine in ``Theta`` too.
    """

    def __init__(self, car, weights: Mapping[str, float], road, dt, tracks, basis, *,
                 noise: SensorNoise | None, accelerometers, rows=None):
        self.car, self.road, self.dt, self.tracks = car, road, dt, tracks
        loop0 = body_closed_loop(car, road, dt=dt, tracks=tracks)
        self.rows = [loop0.output_index(k) for k in weights]
        self.w = np.sqrt(np.array(list(weights.values())))
        # the states before the road block (the plant, the law's, the held forces, the
        # noise): the road block is the loop's last and nothing of them feeds it
        self.plant = slice(0, loop0.states["road"].start)
        self.G = loop0.G[0]
        self.GG = self.G @ self.G.T
        self._road = None
        self.F0, self.C0 = self._matrices(loop0)
        Cy = structure_rows(car) if rows is None else rows
        parts = [self._matrices(body_closed_loop(car, road, dt=dt, tracks=tracks,
                                                 gain=B @ Cy)) for B in basis]
        self.Fi = np.array([F - self.F0 for F, _ in parts]).reshape((-1,) + self.F0.shape)
        self.Ci = np.array([C - self.C0 for _, C in parts]).reshape((-1,) + self.C0.shape)
        # the loop's response to each corner's force, from u_i = -travel at the first
        # corner (whose row over the loop's state is its travel sensor's)
        nc = len(car.corners)
        r = loop0.H[0][loop0.output_index(corner_signals("travel_measured", car.model)[0])]
        Bu, Du = [], []
        for i in range(nc):
            e = np.zeros((nc, 1))
            e[i] = 1.0
            F, C = self._matrices(body_closed_loop(car, road, dt=dt, tracks=tracks,
                                                   gain=e @ Cy[:1]))
            Bu.append(-(F - self.F0) @ r / (r @ r))
            Du.append(-(C - self.C0) @ r / (r @ r))
        self.Bu, self.Du = np.array(Bu).T, np.array(Du).T
        if noise is None:  # a law on the ideal signals ``rows``
            self.Msigma = np.zeros((Cy.shape[0], 1))
            return
        Ed, Ea, _ = velocity_estimator(car, accelerometers)
        ns = Ea.shape[1]
        M = np.block([[np.eye(nc), np.zeros((nc, ns))], [Ed, Ea]])
        travel_std, acc_std = noise.std
        self.Msigma = M * np.concatenate([np.full(nc, travel_std), np.full(ns, acc_std)])

    def _matrices(self, loop):
        return loop.F[0], self.w[:, None] * loop.H[0][self.rows]

    def at(self, phi):
        return (self.F0 + np.tensordot(phi, self.Fi, axes=1),
                self.C0 + np.tensordot(phi, self.Ci, axes=1))

    def radius(self, F) -> float:
        """Of the car and the law (the road block, below them, does not move)."""
        return float(np.max(np.abs(np.linalg.eigvals(F[self.plant, self.plant]))))

    def _stationary(self, F, Cz, theta):
        """``S``, the cost and the noise's input and output matrices."""
        Gn = -self.Bu @ theta @ self.Msigma
        Jn = -self.Du @ theta @ self.Msigma
        # by blocks (the road last): the whole loop's solve is ill-conditioned by the
        # delay line's shift chain
        S, _ = block_stationary_covariance(F, np.hstack([self.G, Gn]),
                                           slice(self.plant.stop, F.shape[0]))
        return S, float(np.einsum("ij,jk,ik->", Cz, S, Cz) + np.sum(Jn * Jn)), Gn, Jn

    def _road_block(self):
        """What the gains never move: the road block ``R`` of ``F = [[A, B], [0, R]]``,
        its stationary covariance, its Schur forms (for the Stein equations)."""
        if self._road is None:
            n = self.plant.stop
            R = self.F0[n:, n:]
            Gr = self.G[n:]
            with one_blas_thread():
                Srr = scipy.linalg.solve_discrete_lyapunov(R, Gr @ Gr.T, method="bilinear")
                self._road = {"Rm": R, "Srr": 0.5 * (Srr + Srr.T), "RSrr": R @ Srr,
                              "Qxr": self.G[:n] @ Gr.T,
                              "R'": scipy.linalg.schur(R.T, output="complex"),
                              "R": scipy.linalg.schur(R, output="complex")}
        return self._road

    @staticmethod
    def _stein(A, schur_b, C):
        """``X`` of ``X = A X B + C`` (A small, B the road block, its Schur form given):
        Bartels and Stewart's recursion on the two triangular forms, ``A`` balanced by
        powers of two (``X = D Y``, ``Y = (D^-1 A D) Y B + D^-1 C``: the car's entries span
        thirteen orders of magnitude; :func:`~suspensim.closedloop.solve_stein`)."""
        d = balancing(A)
        A, C = A / d[:, None] * d, C / d[:, None]
        Ta, Ua = scipy.linalg.schur(A, output="complex")
        Tb, Ub = schur_b
        D = Ua.conj().T @ C @ Ub
        Y = np.zeros_like(D)
        eye = np.eye(Tb.shape[0])
        for i in range(A.shape[0] - 1, -1, -1):
            rhs = D[i] + (Ta[i, i + 1:] @ Y[i + 1:]) @ Tb
            Y[i] = scipy.linalg.solve_triangular(eye - Ta[i, i] * Tb, rhs, trans="T",
                                                 check_finite=False)
        return (Ua @ Y @ Ub.conj().T).real * d[:, None]

    def cost(self, phi, scale, *, gradient: bool = True):
        """``E[z'z]`` and its exact gradient in ``phi`` (Levine and Athans' adjoint
        equation): with ``S = F S F' + G G'`` and ``P = F' P F + Cz' Cz``, ``dJ =
        2 tr(P dF S F') + 2 tr(P dG G') + 2 tr(dCz S Cz') + 2 tr(dJ J')``; inf where the
        loop is not stable.

        The road block ``R`` (shift states of the delay line, most of the loop) is below
        the car and does not move with the gains: ``S_rr`` is solved once, ``S_xr`` and
        ``P_xr`` are Stein equations with it, ``S_xx`` and ``P_xx`` small Lyapunov
        equations, and ``P_rr`` is never needed (the gains move only the car's rows).
        """
        n = self.plant.stop
        top = self.F0[:n] + np.tensordot(phi, self.Fi[:, :n], axes=1)
        Cz = self.C0 + np.tensordot(phi, self.Ci, axes=1)
        A, B = top[:, :n], top[:, n:]
        if float(np.max(np.abs(np.linalg.eigvals(A)))) >= 1.0 - 1e-12:
            return math.inf, None
        road = self._road_block()
        Srr, RSrr = road["Srr"], road["RSrr"]
        theta = phi.reshape(self.Bu.shape[1], -1) * scale
        Gn = -self.Bu[:n] @ theta @ self.Msigma
        Jn = -self.Du @ theta @ self.Msigma
        Cx, Cr = Cz[:, :n], Cz[:, n:]
        with one_blas_thread(), warnings.catch_warnings():
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
            Sxr = self._stein(A, road["R'"], B @ RSrr.T + road["Qxr"])
            BSrx = B @ Sxr.T
            Qxx = A @ BSrx.T + BSrx @ A.T + B @ Srr @ B.T + self.G[:n] @ self.G[:n].T + Gn @ Gn.T
            Sxx = solve_stein(A, 0.5 * (Qxx + Qxx.T))
            Sxx = 0.5 * (Sxx + Sxx.T)
            CzS = np.hstack([Cx @ Sxx + Cr @ Sxr.T, Cx @ Sxr + Cr @ Srr])
            value = float(np.sum(CzS * Cz) + np.sum(Jn * Jn))
            if not gradient:
                return value, None
            Qz = Cz.T @ Cz
            Pxx = solve_stein(A.T, Qz[:n, :n])
            Pxx = 0.5 * (Pxx + Pxx.T)
            Pxr = self._stein(A.T, road["R"], A.T @ Pxx @ B + Qz[:n, n:])
            # rows of P F S that the gains' dF (the car's rows only) meet
            PFS = np.hstack([Pxx @ (A @ Sxx + BSrx) + Pxr @ road["Rm"] @ Sxr.T,
                             Pxx @ (A @ Sxr + B @ Srr) + Pxr @ RSrr])
            grad = 2.0 * (np.tensordot(self.Fi[:, :n], PFS, axes=([1, 2], [0, 1]))
                          + np.tensordot(self.Ci, CzS, axes=([1, 2], [0, 1])))
            noise = -(self.Bu[:n].T @ Pxx @ Gn + self.Du.T @ Jn) @ self.Msigma.T
            grad += 2.0 * (noise * scale).ravel()
        return value, grad

    def cost_of(self, gain, theta=None) -> float:
        """The cost of a state feedback (None: passive) on the same loop; ``theta``, the
        finite-state gains ``gain`` comes from, adds the noise of the sensors it reads."""
        loop = body_closed_loop(self.car, self.road, dt=self.dt, tracks=self.tracks,
                                gain=gain)
        F, Cz = self._matrices(loop)
        if self.radius(F) >= 1.0:
            return math.inf
        theta = np.zeros((self.Bu.shape[1], self.Msigma.shape[0])) if theta is None else theta
        with one_blas_thread():
            return self._stationary(F, Cz, theta)[1]


def _reference(car, weights):
    """The cost's weights by output name and full-state LQR's gain for them."""
    lqr = body_lqr_design(car, DEFAULT_BODY_WEIGHTS if weights is None else weights)
    return lqr.weights, lqr.gain


def design_cost(car: HalfCar | FullCar, law, *, weights=None, road: RandomRoad = DESIGN_ROAD,
                dt: float = 1e-3, tracks="independent", noise: SensorNoise = DEFAULT_NOISE,
                accelerometers=None) -> float:
    """The stationary cost ``E[y' W y]`` at the samples on ``car``'s discrete loop.

    ``law`` is a state feedback ``u[k] = -gain x[k]`` on the ideal state (an array;
    None: passive), or a finite-state law (a :class:`FiniteStateDesign` or
    ``(travel_gain, velocity_gain)``), which reads the sensors with ``noise`` (white,
    each sample's standard deviation :attr:`~suspensim.sensors.SensorNoise.std`).
    ``W`` by output name as :func:`~suspensim.controllers.body_lqr.body_lqr_design`
    takes it. Infinite if the loop is unstable.
    """
    _check_car(car, road)
    w, _ = _reference(car, weights)
    if isinstance(law, FiniteStateDesign):
        accelerometers = law.accelerometers if accelerometers is None else accelerometers
        law = (law.travel_gain, law.velocity_gain)
    chosen = _sensor_corners(car, accelerometers)
    loop = _Loop(car, w, road, check_time_step(dt), tracks, [], noise=noise,
                 accelerometers=chosen)
    if isinstance(law, tuple):
        theta = np.hstack(_theta(car, *law))
        return loop.cost_of(theta @ structure_rows(car), theta)
    return loop.cost_of(law)


def _design(method, car, Kd, Kv, chosen, loop, w, lqr_gain, details):
    """The design's record: its cost, LQR's and passive's on the same loop, its margins."""
    theta = np.hstack([Kd, Kv])
    gain = theta @ structure_rows(car)
    F = body_closed_loop(car, loop.road, dt=loop.dt, tracks=loop.tracks, gain=gain).F[0]
    poles = np.linalg.eigvals(F[loop.plant, loop.plant])
    return FiniteStateDesign(
        method, car, Kd, Kv, chosen, dict(w), loop.cost_of(gain, theta),
        loop.cost_of(lqr_gain), loop.cost_of(None), float(np.max(np.abs(poles))),
        smallest_damping(continuous_poles(poles, loop.dt)), loop.road, loop.dt, loop.tracks,
        details)


def _full_state_floor(car, w, road, dt, tracks, gain, max_iter) -> float:
    """The least cost of any static feedback on the ideal state, ``u = -K x``, on the
    design loop: the descent from ``gain`` over every entry of ``K`` (so below the cost
    of ``gain`` itself, whatever the local optima)."""
    nc, nx = gain.shape
    scale = np.where(np.arange(nx) < 2 * nc, 1e4, 1e3)
    basis = [np.outer(np.eye(nc)[i], np.eye(nx)[j] * scale[j])
             for i in range(nc) for j in range(nx)]
    loop = _Loop(car, w, road, dt, tracks, basis, noise=None, accelerometers=None,
                 rows=np.eye(nx))
    phi = (gain / scale).ravel()
    value0 = loop.cost(phi, scale, gradient=False)[0]

    def merit(p):
        value, grad = loop.cost(p, scale)
        return value / value0, (None if grad is None else grad / value0)

    phi = _bfgs(merit, phi, max_iter=max_iter, tol=1e-10)[0]
    return loop.cost(phi, scale, gradient=False)[0]


def _log_box(lower, upper):
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != (len(FREE_WEIGHTS),) or hi.shape != lo.shape:
        raise SuspensionError(f"lower and upper must give {len(FREE_WEIGHTS)} weights "
                              f"({', '.join(FREE_WEIGHTS)})", argument="lower")
    for i, name in enumerate(FREE_WEIGHTS):
        if not 0 < lo[i] <= hi[i] or not math.isfinite(hi[i]):
            raise SuspensionError(f"the {name} weight's bounds must be 0 < lower <= upper; "
                                  f"got {lo[i]:g}, {hi[i]:g}", argument="lower")
    return np.log10(lo), np.log10(hi)


def _structured_loop(car, w, road, dt, tracks, noise, chosen):
    """The design loop affine in every entry of ``Theta`` and the scale it works in:
    travel gains in 10 kN/m, the body's in N/N."""
    nc, nb = len(car.corners), len(BODY_MOTIONS[car.model])
    ny = nc + nb
    scale = np.concatenate([np.full(nc, 1e4), np.ones(nb)])
    basis = []
    for i in range(nc):
        for j in range(ny):
            B = np.zeros((nc, ny))
            B[i, j] = scale[j]
            basis.append(B)
    return _Loop(car, w, road, dt, tracks, basis, noise=noise, accelerometers=chosen), scale


def _structure_search(car, road, gain_of, bl, bu, rms_limit, rng, starts, max_iter):
    """B's search: the weights whose LQR gain the structure reproduces best."""
    def objective(t):
        """log of the missed share where the law keeps within the limits, else above 0."""
        k = gain_of(t)
        if k is None:
            return 50.0
        Kd, Kv, missed = projected_gains(car, k, road)
        excess = 0.0 if rms_limit is None else _excess(
            car, np.hstack([Kd, Kv]) @ structure_rows(car), road, rms_limit)
        return 1.0 + excess if excess > 0 else math.log(max(missed, 1e-300))

    corners = np.array([[(bl, bu)[(i >> j) & 1][j] for j in range(4)] for i in range(16)])
    points = np.vstack([corners, bl + (bu - bl) * rng.random((starts, 4))])
    ranked = sorted(points, key=objective)
    best = (objective(ranked[0]), ranked[0])
    refined = []
    for t in ranked:
        if len(refined) == 2:
            break
        if any(np.max(np.abs(t - r)) < 0.5 for r in refined):
            continue
        refined.append(t)
        res = scipy.optimize.minimize(objective, t, method="Nelder-Mead",
                                      bounds=list(zip(bl, bu)),
                                      options={"maxiter": max_iter, "xatol": 1e-4,
                                               "fatol": 1e-6})
        if res.fun < best[0]:
            best = (float(res.fun), np.clip(res.x, bl, bu))
    return best[1], {"within_limits": None if rms_limit is None else best[0] <= 0}


def _cost_search(car, road, gain_of, bl, bu, t0, loop, scale, epsilon, rms_limit, rng,
                 starts, max_iter):
    """The weights whose projected law costs least on the design loop, the missed share
    at most ``epsilon`` (or the start's, if that is more), within ``rms_limit``."""
    def evaluate(t):
        k = gain_of(t)
        if k is None:
            return math.inf, math.inf, math.inf
        try:
            Kd, Kv, missed = projected_gains(car, k, road)
        except SuspensionError:
            return math.inf, math.inf, math.inf
        theta = np.hstack([Kd, Kv])
        excess = 0.0 if rms_limit is None else _excess(car, theta @ structure_rows(car),
                                                       road, rms_limit)
        return loop.cost((theta / scale).ravel(), scale, gradient=False)[0], missed, excess

    cost0, missed0, excess0 = evaluate(t0)
    bound = max(epsilon, missed0) if math.isfinite(missed0) else epsilon
    # the start counts as feasible: the result is never worse than it
    best = {"cost": cost0, "t": t0, "missed": missed0, "feasible": excess0 == 0}
    count = [0]

    def merit(t):
        """log J, plus a penalty in decades of missed share above the bound and in the
        RMS limits' relative excess; the best feasible point seen is kept."""
        count[0] += 1
        cost, missed, excess = evaluate(t)
        if not math.isfinite(cost):
            return 50.0
        feasible = missed <= bound and excess == 0
        if feasible and (cost < best["cost"] or not best["feasible"]):
            best.update(cost=cost, t=np.clip(t, bl, bu), missed=missed, feasible=True)
        return math.log(cost) + 10.0 * (max(0.0, math.log10(missed / bound)) + excess)

    points = bl + (bu - bl) * rng.random((starts, len(bl)))
    seeds = [t0]
    if starts:
        seeds.append(points[int(np.argmin([merit(p) for p in points]))])
    for t in seeds:
        scipy.optimize.minimize(merit, t, method="Nelder-Mead", bounds=list(zip(bl, bu)),
                                options={"maxiter": max_iter, "xatol": 1e-3, "fatol": 1e-5})
    return best["t"], {"epsilon": epsilon, "missed_share_bound": bound,
                       "start_cost": cost0, "start_missed_share": missed0,
                       "evaluations": count[0],
                       "within_limits": None if rms_limit is None else best["feasible"]}


def body_fslqr_design(car: HalfCar | FullCar, weights: Mapping[str, float] | None = None, *,
                      road: RandomRoad = DESIGN_ROAD, dt: float = 1e-3,
                      tracks="independent", noise: SensorNoise = DEFAULT_NOISE,
                      accelerometers=None, objective: Objective = "cost",
                      epsilon: float = DEFAULT_EPSILON, lower=DEFAULT_LOWER,
                      upper=DEFAULT_UPPER, rms_limit: float | None = None, seed: int = 0,
                      starts: int = 8, max_iter: int = 100) -> FiniteStateDesign:
    """FSLQR's weight optimisation for the vehicle (eq. 15-18 generalised), then its law.

    Searches the weights ``q`` of :data:`FREE_WEIGHTS` (SWSc, DTLc, the body's
    acceleration at each corner, the force; each the same at every corner) in the box
    ``lower..upper`` (log scale); the law is the projection of their full-state LQR gain
    ``K(q)`` on the finite-state structure (:func:`projected_gains`), which drops what
    the car does not measure. :func:`missed_force_share` is the share of the LQR force's
    variance on ``road`` that the law cannot give (eq. 16's ``|K2| / min(|K1|, |K3|,
    |K4|)`` made a relative norm over every unmeasured direction; eq. 17, the
    relative-velocity form, is part of the structure). ``objective``:

    ``"cost"`` (default)
        minimise the cost ``weights`` judges the law by (:func:`design_cost`: on the
        discrete loop of ``road`` at ``dt``, with the sensors' ``noise``) over ``q``,
        subject to the missed share ``<= epsilon`` (:data:`DEFAULT_EPSILON`, or the
        start's share where that is more). Start: ``q`` = the judged weights (the
        projected LQR of ``weights``), which counts as feasible, so the result never
        costs more; then Nelder-Mead from it and from the best of ``starts`` seeded
        uniform points (``max_iter`` each), the missed share and the RMS limits as
        exterior penalties, the best feasible point evaluated kept.
    ``"structure"``
        the pure structural search: the ``q`` whose LQR gain the structure reproduces
        best (least missed share). Seeded starts: the box's 16 corners and ``starts``
        uniform points, then Nelder-Mead from the best two. It drives the acceleration
        weight to its bound, where the law cancels the suspension and lifts the wheels.

    With ``rms_limit``, only weights whose law keeps the SWSc and DTLc RMS of every
    corner on ``road`` below it count (the continuous car of the metric;
    ``details["within_limits"]`` says whether any did). Bounded and deterministic.

    ``weights`` is the cost the law is judged by (default
    :data:`~suspensim.controllers.body_lqr.DEFAULT_BODY_WEIGHTS`), on the discrete loop
    of ``road`` at ``dt``, against full-state LQR for those weights.

    Raises
    ------
    SuspensionError
        Bad bounds, objective or epsilon, an unknown weight, too few accelerometers; no
        weights in the box whose projected law stabilises the car.
    """
    _check_car(car, road)
    dt = check_time_step(dt)
    seed = check_int("seed", seed)
    starts = check_int("starts", starts)
    max_iter = check_int("max_iter", max_iter, minimum=1)
    if objective not in OBJECTIVES:
        raise SuspensionError(f"objective must be one of {', '.join(OBJECTIVES)}; got "
                              f"{objective!r}", argument="objective")
    if isinstance(epsilon, bool) or not (isinstance(epsilon, (int, float)) and 0 < epsilon <= 1):
        raise SuspensionError(f"epsilon is a share of the force's variance, 0 < epsilon "
                              f"<= 1; got {epsilon!r}", argument="epsilon")
    chosen = _sensor_corners(car, accelerometers)
    w, lqr_gain = _reference(car, weights)
    bl, bu = _log_box(lower, upper)
    if rms_limit is not None:
        rms_limit = check_positive("rms_limit", rms_limit)

    def gain_of(t):
        q = 10.0 ** np.clip(t, bl, bu)
        try:
            return body_lqr_design(car, dict(zip(FREE_WEIGHTS, q))).gain
        except SuspensionError:
            return None

    rng = np.random.default_rng(seed)
    loop, scale = _structured_loop(car, w, road, dt, tracks, noise, chosen)
    if objective == "cost":
        judged = {**DEFAULT_BODY_WEIGHTS, **(weights or {})}
        t0 = np.clip(np.log10([max(float(judged.get(n, DEFAULT_BODY_WEIGHTS[n])), 1e-300)
                               for n in FREE_WEIGHTS]), bl, bu)
        t, found = _cost_search(car, road, gain_of, bl, bu, t0, loop, scale, float(epsilon),
                                rms_limit, rng, starts, max_iter)
    else:
        t, found = _structure_search(car, road, gain_of, bl, bu, rms_limit, rng, starts,
                                     max_iter)
    q = dict(zip(FREE_WEIGHTS, (float(v) for v in 10.0 ** t)))
    Kd, Kv, missed = projected_gains(car, body_lqr_design(car, q).gain, road)
    design = _design("fslqr", car, Kd, Kv, chosen, loop, w, lqr_gain,
                     {"objective": objective, "lqr_weights": q, "missed_share": missed,
                      **found, "rms_limit": rms_limit, "starts": starts, "seed": seed})
    if not math.isfinite(design.cost):
        raise SuspensionError(f"the finite-state projection of the best weights' LQR gain "
                              f"({q}) does not stabilise the {car.model} car at dt = {dt:g}",
                              argument="weights")
    return design


def body_h2_design(car: HalfCar | FullCar, weights: Mapping[str, float] | None = None, *,
                   road: RandomRoad = DESIGN_ROAD, dt: float = 1e-3, tracks="independent",
                   noise: SensorNoise = DEFAULT_NOISE, accelerometers=None, initial=None,
                   max_iter: int = 300, floor: bool = False
                   ) -> FiniteStateDesign:
    """The H2-optimal finite-state law: static output feedback on ``[d, p]``.

    Minimises the stationary cost ``E[y' W y]`` at the samples (``weights`` by output
    name, default :data:`~suspensim.controllers.body_lqr.DEFAULT_BODY_WEIGHTS`) of
    ``u[k] = -Theta C_y x[k]`` on the discrete loop
    (:func:`~suspensim.bodyloop.body_closed_loop`, affine in every entry of ``Theta``),
    which is what the sensor law runs noise-free: exact gradients from the adjoint
    Lyapunov equation, the quasi-Newton descent of the quarter car's H2 designs, whose
    line search refuses every step that destabilises the car. Starts from ``initial``
    (``(travel_gain, velocity_gain)`` or a design), else from the better of the
    projected full-state LQR gain (:func:`projected_gains`) and the passive car.

    With ``floor``, ``details["full_state_floor"]`` is the least cost found for any
    static feedback on the ideal state (every entry of ``K`` free, on the same loop,
    noise-free), descending from the cheaper of this law's gain and LQR's: the
    continuous-time LQR gain is not the optimum of the sampled loop (at 2 ms and a
    force weight of 1e-8 the structured law can beat it), this floor is.

    Raises
    ------
    SuspensionError
        An unknown weight, too few accelerometers, an initial gain that does not
        stabilise the car.
    """
    _check_car(car, road)
    dt = check_time_step(dt)
    max_iter = check_int("max_iter", max_iter, minimum=1)
    chosen = _sensor_corners(car, accelerometers)
    w, lqr_gain = _reference(car, weights)
    nc = len(car.corners)
    loop, scale = _structured_loop(car, w, road, dt, tracks, noise, chosen)
    ny = len(scale)

    def phi_of(Kd, Kv):
        return (np.hstack([Kd, Kv]) / scale).ravel()

    if initial is not None:
        Kd0, Kv0 = ((initial.travel_gain, initial.velocity_gain)
                    if isinstance(initial, FiniteStateDesign) else _theta(car, *initial))
        phi = phi_of(Kd0, Kv0)
        if not math.isfinite(loop.cost(phi, scale, gradient=False)[0]):
            raise SuspensionError("initial gains do not stabilise the car; start from a "
                                  "stabilising gain (zeros, the passive car, always is one)",
                                  argument="initial")
        start = "given"
    else:
        Kd0, Kv0, _ = projected_gains(car, lqr_gain, road)
        candidates = {"projected lqr": phi_of(Kd0, Kv0), "passive": np.zeros(nc * ny)}
        scored = {k: loop.cost(p, scale, gradient=False)[0] for k, p in candidates.items()}
        start = min(scored, key=scored.get)
        phi = candidates[start]
    value0 = loop.cost(phi, scale, gradient=False)[0]

    def merit(p):
        value, grad = loop.cost(p, scale)
        return value / value0, (None if grad is None else grad / value0)

    phi, _, g, iterations, converged = _bfgs(merit, phi, max_iter=max_iter, tol=1e-10)
    theta = phi.reshape(nc, ny) * scale
    details = {"start": start, "iterations": int(iterations), "converged": bool(converged),
               "gradient_norm": float(np.linalg.norm(g))}
    design = _design("h2", car, theta[:, :nc], theta[:, nc:], chosen, loop, w, lqr_gain,
                     details)
    if floor:
        # from the cheaper noise-free of the two, so the floor is below both
        ideal = {"h2": loop.cost_of(design.gain), "lqr": design.lqr_cost}
        gain = design.gain if ideal["h2"] <= ideal["lqr"] else lqr_gain
        details["full_state_floor"] = _full_state_floor(car, w, road, dt, tracks, gain,
                                                        max_iter)
    return design


def body_finite_state_design(controller: Controller, car: HalfCar | FullCar, dt: float
                             ) -> FiniteStateDesign:
    """The finite-state design of the whole car ``car`` for a quarter car's ``controller``.

    The names ``fslqr`` and ``h2`` mean the finite-state law of whatever model is given:
    :class:`~suspensim.controllers.fslqr.FSLQR` becomes :func:`body_fslqr_design` on
    ``car`` (its own weight search, ``objective="cost"``: the quarter car's weights were
    found for one corner), judged by the controller's weights at every corner;
    :class:`~suspensim.controllers.h2.H2FSLQR` becomes :func:`body_h2_design` with the
    controller's weights at every corner (SWSc, DTLc, the body's acceleration at each
    corner, the force; ``q4 = 0`` becomes the whole car's force weight, as
    ``bodysim.body_lqr_weights``). Designs are made at ``dt`` and shared per car.

    Raises
    ------
    SuspensionError
        Another controller (argument ``controller``).
    """
    _check_car(car)
    dt = check_time_step(dt)
    if isinstance(controller, FSLQR):
        q = tuple(float(v) for v in controller.design.weights)
        if isinstance(controller, H2FSLQR):
            return _shared("h2", car, q, dt)
        if type(controller) is FSLQR:
            return _shared("fslqr", car, q, dt)
    name = getattr(controller, "name", type(controller).__name__)
    raise SuspensionError(f"controller {name!r} has no finite-state law for a {car.model} "
                          "car; give fslqr or h2", argument="controller")


def body_finite_state(controller: Controller, car: HalfCar | FullCar, dt: float
                      ) -> DiscreteLaw:
    """The law of :func:`body_finite_state_design` (same arguments, same errors)."""
    return body_finite_state_design(controller, car, dt).law(dt)


def _corner_weights(q) -> dict[str, float]:
    q1, q2, q3, q4 = q
    return {"swsc": q1, "dtlc": q2, "acc_corners": q3,
            "force": q4 if q4 > 0 else DEFAULT_BODY_WEIGHTS["force"]}


@functools.lru_cache(maxsize=16)
def _shared(method: str, car, q: tuple, dt: float) -> FiniteStateDesign:
    weights = _corner_weights(q)
    if method == "h2":
        return body_h2_design(car, weights, dt=dt)
    return body_fslqr_design(car, weights, dt=dt)

