"""The whole car's closed loop on its wheels' roads: wheelbase delay, tracks, F, G, H, J.

The half and the full car in :class:`~suspensim.closedloop.ClosedLoop`'s form, for a
random road (the ISO 8608 filter of eq. 24 on each track) and a state-feedback law
``u = -K x`` (none: passive). The rear wheel meets the front wheel's road ``(a + b) / V``
later: a delay line of the front road's past samples, exact for a whole number of steps
and linearly interpolated between two samples otherwise (docs/vehicle.md states its
error). The statistics and the simulation here are at the samples.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from ._blas import one_blas_thread
from ._checks import SuspensionError, check_choice, check_int, check_positive, check_shape
from .bodies import FullCar, HalfCar, state_space
from .closedloop import ClosedLoop, require_stable
from .roads import WHITE_NOISE_INTENSITY, Bump, RandomRoad
from .signals import corner_signals

__all__ = [
    "TRACKS",
    "CoherentTracks",
    "check_tracks",
    "track_coherence",
    "WheelbaseDelay",
    "road_tracks",
    "body_closed_loop",
    "stationary_rms",
    "simulate_samples",
    "continuous_response",
]

#: How the left and the right track of a full car relate: two independent realisations
#: of the same road class, one road under both sides, or a coherent pair
#: (:class:`CoherentTracks` with its default wavenumber).
TRACKS = ("independent", "identical", "coherent")


@dataclass(frozen=True)
class CoherentTracks:
    """Left and right tracks of the same class, coherent at long wavelengths.

    The construction of Liu, Wang, Shan and He ("Construction of road roughness in left
    and right wheel paths based on PSD and coherence function", Mechanical Systems and
    Signal Processing, 2015, doi:10.1016/j.ymssp.2015.01.034): each track is a part
    common to both sides plus a part of its own, independent of the other side's, their
    spectra split by the coherence. Here the common part is one road of the class
    (eq. 24) through a first-order low-pass in wavenumber, ``L = 1 / (1 + j n / n_c)``,
    and each side's own part another road through ``1 - L``: ``|L|^2 + |1 - L|^2 = 1``,
    so each track keeps the class's PSD exactly, and the magnitude-squared coherence is
    :func:`track_coherence`, ``(1 + (n / n_c)^2)^-2``: 1 at long wavelengths, falling
    at short ones, the shape that measured pairs show (K. Bogsjo, "Coherence of road
    roughness in left and right wheel-path", Vehicle System Dynamics, IAVSD supplement,
    fits parametric coherences to measured pairs). The rational form is the one a
    state-space loop carries exactly (two states per road, Van Loan's discretisation).

    Parameters
    ----------
    wavenumber : float, optional
        ``n_c``, cycles/m, where the coherence is 1/4. Default ``1 / (2 pi B)`` with ``B``
        the car's mean track width (0.103 cycles/m for 1.55 m): a scale, not a fit to
        measurements; give one fitted to the roads of interest.
    """

    wavenumber: float | None = None

    def __post_init__(self):
        if self.wavenumber is not None:
            object.__setattr__(self, "wavenumber",
                               check_positive("coherence_wavenumber", self.wavenumber))

    def cutoff(self, car) -> float:
        """``n_c`` for ``car``, cycles/m."""
        if self.wavenumber is not None:
            return self.wavenumber
        return 1.0 / (2 * math.pi * float(np.mean(car.track)))


def track_coherence(n, wavenumber: float) -> np.ndarray:
    """The magnitude-squared coherence of :class:`CoherentTracks` at wavenumbers ``n``
    (cycles/m): ``(1 + (n / n_c)^2)^-2``."""
    return 1.0 / (1.0 + (np.asarray(n, dtype=float) / wavenumber) ** 2) ** 2


def check_tracks(tracks) -> str:
    """The name of a choice of tracks (:data:`TRACKS`, or a :class:`CoherentTracks`);
    refuse anything else (argument ``tracks``)."""
    return _tracks(tracks)[0]


def _tracks(tracks):
    """The tracks' choice as a name and, for a coherent pair, its :class:`CoherentTracks`."""
    if isinstance(tracks, CoherentTracks):
        return "coherent", tracks
    check_choice("tracks", tracks, TRACKS)
    return tracks, CoherentTracks() if tracks == "coherent" else None


@dataclass(frozen=True)
class WheelbaseDelay:
    """The rear wheel's delay behind the front one, ``(a + b) / V``, in steps of ``dt``.

    ``rear[k] = (1 - fraction) front[k - steps] + fraction front[k - steps - 1]``: exact
    when the delay is a whole number of steps (``fraction = 0``, to 1e-9 of a step), a
    linear interpolation between two samples otherwise.

    Examples
    --------
    >>> d = WheelbaseDelay.of(2.7, 100 / 3.6, 1e-3)
    >>> d.steps, round(d.fraction, 6)
    (97, 0.2)
    >>> WheelbaseDelay.of(2.7, 27.0, 1e-3).fraction
    0.0
    """

    steps: int
    fraction: float

    @classmethod
    def of(cls, wheelbase: float, speed: float, dt: float) -> WheelbaseDelay:
        """The delay of a wheelbase (m) at ``speed`` (m/s) sampled every ``dt`` (s)."""
        delay = check_positive("wheelbase", wheelbase) / (check_positive("speed", speed)
                                                           * check_positive("dt", dt))
        steps = math.floor(delay)
        fraction = delay - steps
        if fraction < 1e-9:
            fraction = 0.0
        elif fraction > 1 - 1e-9:
            steps, fraction = steps + 1, 0.0
        return cls(steps, fraction)

    @property
    def weights(self) -> np.ndarray:
        """``c`` of ``rear[k] = sum_j c_j front[k - j]``, ``j = 0 .. steps + 1``."""
        c = np.zeros(self.steps + 2)
        c[self.steps] = 1.0 - self.fraction
        c[self.steps + 1] = self.fraction
        return c


def _check_car(car):
    if not isinstance(car, (HalfCar, FullCar)):
        raise SuspensionError(f"vehicle must be a HalfCar or FullCar; got {car!r}",
                              argument="vehicle")


def _check_road(road):
    if not isinstance(road, (RandomRoad, Bump)):
        raise SuspensionError(f"a whole car's road must be a RandomRoad or a Bump; got "
                              f"{type(road).__name__}", argument="road")


def _gain(car, gain, nx, nc) -> np.ndarray:
    return np.zeros((nc, nx)) if gain is None else check_shape("gain", gain, (nc, nx))


def _discretise(ss, dt: float):
    """Phi, Gamma_u, Gamma_w of the plant's exact zero-order-hold discretisation."""
    nx, nc = ss.B.shape
    M = np.zeros((nx + 2 * nc, nx + 2 * nc))
    M[:nx, :nx], M[:nx, nx:nx + nc], M[:nx, nx + nc:] = ss.A, ss.B, ss.E
    with one_blas_thread():
        X = scipy.linalg.expm(M * dt)
    return X[:nx, :nx], X[:nx, nx:nx + nc], X[:nx, nx + nc:]


def _warp(ss) -> np.ndarray | None:
    """The unit row ``l`` with ``l A = 0`` and ``l B = 0`` (the full car's road warp of
    travel plus tyre deflection), None when there is none (the half car)."""
    fixed = scipy.linalg.null_space(np.hstack([ss.A, ss.B]).T)
    return fixed[:, 0] if fixed.shape[1] else None


def _lowpassed_road(road: RandomRoad, speed: float, wavenumber: float, dt: float):
    """A road of eq. 24 and its first-order low-pass at ``wavenumber`` (cycles/m), sampled
    exactly: ``q[k+1] = Ad q[k] + Lq e[k]``, two unit normals, ``Lq Lq'`` the exact
    covariance of a step (Van Loan's integral)."""
    wc = 2 * math.pi * wavenumber * speed
    A = np.array([[-road.pole, 0.0], [wc, -wc]])
    BB = np.array([[road.gain**2 * WHITE_NOISE_INTENSITY, 0.0], [0.0, 0.0]])
    M = np.zeros((4, 4))
    M[:2, :2], M[:2, 2:], M[2:, 2:] = -A, BB, A.T
    with one_blas_thread():
        X = scipy.linalg.expm(M * dt)
    Ad = X[2:, 2:].T
    Q = Ad @ X[:2, 2:]
    return Ad, np.linalg.cholesky(0.5 * (Q + Q.T))


def _track_sources(nt: int, cutoff: float | None, road: RandomRoad, dt: float, tracks):
    """The roads that make the ``nt`` tracks: ``s[k+1] = Fs s[k] + Gs e[k]``, the front
    road of each track ``Hs s[k]`` (rows: tracks); ``cutoff`` the coherent pair's ``n_c``."""
    name, _ = _tracks(tracks)
    if name != "coherent" or nt == 1:
        phi, sigma = road.ar1(dt)
        Gs = np.zeros((nt, nt))
        # identical tracks: the right side's road is driven by the left side's normal
        Gs[np.arange(nt), 0 if name == "identical" else np.arange(nt)] = sigma
        return phi * np.eye(nt), Gs, np.eye(nt)
    # [common road, its low-pass; left road, its low-pass; right road, its low-pass]
    Ad, Lq = _lowpassed_road(road, road.speed, cutoff, dt)
    Fs, Gs = scipy.linalg.block_diag(Ad, Ad, Ad), scipy.linalg.block_diag(Lq, Lq, Lq)
    Hs = np.array([[0.0, 1.0, 1.0, -1.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0, 1.0, -1.0]])
    return Fs, Gs, Hs


def road_tracks(car, road: Bump) -> np.ndarray:
    """Which tracks of ``car`` a deterministic road lies under, in track order (left,
    right; a half car's one track): a :class:`~suspensim.roads.Bump` by its ``side``, any
    other road under every track."""
    if isinstance(car, HalfCar):
        return np.array([True])
    side = getattr(road, "side", "both")
    return np.array([side in ("left", "both"), side in ("right", "both")])


def _deterministic_sources(nt: int, dt: float):
    """The front road of each of the ``nt`` tracks as the quarter car's deterministic
    road: ``zr[k+1] = zr[k] + dt w[k]``, ``w[k]`` its velocity over the step (the profile
    linear between the samples), one input per track."""
    return np.eye(nt), dt * np.eye(nt), np.eye(nt)


def _road_system(car, road: RandomRoad | Bump, dt: float, tracks):
    """The road states r = [the roads that make the tracks; each track's past front
    samples], and the wheels'.

    Returns (Fr, Gr, Rw, delay, sources): ``r[k+1] = Fr r[k] + Gr e[k]`` with ``e`` unit
    normals (one per track; two per road of a coherent pair), or for a deterministic road
    each track's road velocity ``w[k]`` (:func:`road_tracks` says which tracks carry it),
    ``zr_wheels[k] = Rw r[k]`` in corner order, ``sources`` the number of leading states
    that are roads. It depends on the car through its model, wheelbase and track only, not
    its masses: the cars of a Monte Carlo share it (made once, read-only).
    """
    nt = 1 if isinstance(car, HalfCar) else 2
    name, coherent = _tracks(tracks)
    cutoff = coherent.cutoff(car) if name == "coherent" and nt == 2 else None
    return _road_parts(nt, car.wheelbase, cutoff, road, dt, tracks)


@functools.lru_cache(maxsize=16)
def _road_parts(nt: int, wheelbase: float, cutoff: float | None, road, dt: float, tracks):
    """:func:`_road_system` of a car with ``nt`` tracks and this wheelbase."""
    if isinstance(road, RandomRoad):
        Fs, Gs, Hs = _track_sources(nt, cutoff, road, dt, tracks)
    else:
        Fs, Gs, Hs = _deterministic_sources(nt, dt)
    nt, ns = Hs.shape
    delay = WheelbaseDelay.of(wheelbase, road.speed, dt)
    c = delay.weights
    length = len(c) - 1  # past samples held per track
    nr = ns + nt * length
    Fr = np.zeros((nr, nr))
    Gr = np.zeros((nr, Gs.shape[1]))
    Rw = np.zeros((2 * nt, nr))
    Fr[:ns, :ns] = Fs
    Gr[:ns] = Gs
    for t in range(nt):
        past = ns + t * length + np.arange(length)
        Fr[past[0], :ns] = Hs[t]
        Fr[past[1:], past[:-1]] = 1.0
        # front wheel of this track, then its rear wheel (FL, FR, RL, RR; half car F, R)
        Rw[t, :ns] = Hs[t]
        Rw[nt + t, :ns] = c[0] * Hs[t]
        Rw[nt + t, past] = c[1:]
    for part in (Fr, Gr, Rw):
        part.flags.writeable = False
    return Fr, Gr, Rw, delay, ns


def body_closed_loop(car: HalfCar | FullCar, road: RandomRoad | Bump, *, dt: float = 1e-3,
                     gain=None, tracks="independent") -> ClosedLoop:
    """The discrete closed loop of ``car`` on ``road`` under ``u[k] = -gain x[k]``.

    ``xi = [x (the plant's :func:`~suspensim.bodies.state_space` states), r (the road of
    each track and the delay line of its past samples)]``, blocks ``"plant"``, ``"road"``
    (and ``"delay"`` within it); for the full car the plant block holds the 14
    directions of ``x`` other than the road warp (which the road's state gives exactly),
    so that the loop has no pole at 1; ``d`` one unit normal per track; outputs the plant's
    :func:`~suspensim.signals.model_outputs` and the road height under every wheel
    (``road_height_fl``, ...). The plant is discretised exactly (zero-order hold of the
    force and of each wheel's road velocity over the step, ``w = (zr[k+1] - zr[k]) / dt``,
    as the quarter car's loop).

    On a :class:`~suspensim.roads.Bump` the road of each track is an integrator of its
    velocity, ``d`` one input per track (the bump's ``w[k]`` under the tracks of
    :func:`road_tracks`, zero under the other), and the rear wheels meet it through the
    same delay line; ``tracks`` is then ignored.

    Parameters
    ----------
    gain : array (corners, states), optional
        State feedback (the force at each corner, N, per state); None is passive.
    tracks : {"independent", "identical", "coherent"} or CoherentTracks
        The full car's left and right tracks (:data:`TRACKS`); ``d`` has two normals per
        road of a coherent pair (six).
    """
    _check_car(car)
    _check_road(road)
    _tracks(tracks)
    dt = check_positive("dt", dt)
    ss = state_space(car)
    nx, nc = ss.A.shape[0], ss.B.shape[1]
    K = _gain(car, gain, nx, nc)
    Fr, Gr, Rw, _, sources = _road_system(car, road, dt, tracks)
    nr, nt = Gr.shape
    Phi, Gu, Gw = _discretise(ss, dt)
    # each wheel's road velocity over step k, from the road's state and inputs
    Wr = (Rw @ Fr - Rw) / dt
    Wd = Rw @ Gr / dt
    Fx, Fxr, Gx = Phi - Gu @ K, Gw @ Wr, Gw @ Wd
    Hx = ss.C - ss.D @ K
    # the full car's road warp: l'x - l'E zr_wheels is constant (l A = 0, l B = 0, so
    # l'x[k+1] - l'x[k] = dt l'E w[k] exactly) and 0 in the stationary state; the loop
    # keeps the plant's other 14 directions z = V'x, with x = V z + l l'E Rw r
    V, back = np.eye(nx), np.zeros((nx, nr))
    warp = _warp(ss)
    if warp is not None:
        V = scipy.linalg.null_space(warp[None, :])
        back = np.outer(warp, warp @ ss.E @ Rw)
    nz = V.shape[1]
    n = nz + nr
    F = np.zeros((n, n))
    G = np.zeros((n, nt))
    F[:nz, :nz] = V.T @ Fx @ V
    F[:nz, nz:] = V.T @ (Fx @ back + Fxr)
    G[:nz] = V.T @ Gx
    F[nz:, nz:] = Fr
    G[nz:] = Gr
    H = np.zeros((len(ss.outputs) + nc, n))
    H[:len(ss.outputs), :nz] = Hx @ V
    H[:len(ss.outputs), nz:] = Hx @ back
    H[len(ss.outputs):, nz:] = Rw
    J = np.zeros((H.shape[0], nt))
    model = car.model
    states = {"plant": slice(0, nz), "road": slice(nz, n), "delay": slice(nz + sources, n),
              "controller": slice(n, n), "actuator": slice(n, n), "noise": slice(n, n),
              "filters": slice(n, n)}
    return ClosedLoop(F[None], G[None], H[None], J[None], dt, True,
                      outputs=ss.outputs + corner_signals("road_height", model),
                      states=states)


def stationary_rms(loop: ClosedLoop) -> dict[str, float]:
    """Each output's stationary RMS at the samples, ``H S H' + J J'`` with
    ``S = F S F' + G G'``.

    Solved by Bartels and Stewart's method (:func:`scipy.linalg.solve_discrete_lyapunov`),
    not the quarter car's doubling: a symmetric car on identical tracks has states of
    zero variance (its roll), where the doubling's relative stopping rule never holds.
    """
    require_stable(loop, "the law")
    F, G = loop.F[0], loop.G[0]
    with one_blas_thread():
        S = scipy.linalg.solve_discrete_lyapunov(F, G @ G.T)
    H, J = loop.H[0], loop.J[0]
    var = np.einsum("ij,jk,ik->i", H, S, H) + np.einsum("ij,ij->i", J, J)
    return dict(zip(loop.outputs, np.sqrt(np.maximum(var, 0.0)).tolist()))


def simulate_samples(car: HalfCar | FullCar, road: RandomRoad, *, steps: int, seed: int,
                     dt: float = 1e-3, gain=None, tracks: str = "independent",
                     warmup: int = 0) -> dict[str, np.ndarray]:
    """A simulation of :func:`body_closed_loop`'s system, road first, then the car.

    Each track's road is the filter of eq. 24 run over one normal sequence (from the
    stationary state); the rear wheels' is the front's through the delay line; the car
    steps its exact discretisation under each wheel's road velocity. Returns every output
    at the ``steps`` samples after ``warmup``, keyed by name. Normals from
    ``numpy.random.default_rng(seed)``.
    """
    if not isinstance(road, RandomRoad):
        raise SuspensionError("simulate_samples draws a random road; simulation.simulate "
                              "runs a bump", argument="road")
    loop = body_closed_loop(car, road, dt=dt, gain=gain, tracks=tracks)
    if _tracks(tracks)[0] == "coherent":
        raise SuspensionError("simulate_samples draws independent or identical tracks; "
                              "simulation.simulate runs a coherent pair", argument="tracks")
    steps = check_int("steps", steps, minimum=1)
    warmup = check_int("warmup", warmup)
    nt = loop.G.shape[2]
    c = WheelbaseDelay.of(car.wheelbase, road.speed, dt).weights
    lead = len(c)
    total = steps + warmup + 1
    rng = np.random.default_rng(seed)
    phi, sigma = road.ar1(dt)
    e = rng.standard_normal((lead + total, nt))
    if tracks == "identical":
        e[:, 1:] = e[:, :1]
    start = rng.standard_normal(nt) * sigma / math.sqrt(1 - phi**2)
    if tracks == "identical":
        start[1:] = start[0]
    # front[k + 1] = phi front[k] + sigma e[k] (eq. 24 sampled), front[0] the start
    front = np.empty((lead + total, nt))
    powers = phi ** np.arange(1, lead + total)
    for t in range(nt):
        front[0, t] = start[t]
        front[1:, t] = powers * start[t] + scipy.signal.lfilter([sigma], [1.0, -phi],
                                                                 e[:-1, t])
    rear = sum(c[j] * front[lead - j:lead - j + total] for j in range(len(c)))
    wheels = np.hstack([front[lead:], rear])
    w = np.diff(wheels, axis=0) / dt
    # the car alone, in its own 15 or 8 states, driven by the wheels' road velocities
    ss = state_space(car)
    nx, nc = ss.B.shape
    Phi, Gu, Gw = _discretise(ss, dt)
    K = _gain(car, gain, nx, nc)
    Fx, Hx = Phi - Gu @ K, ss.C - ss.D @ K
    drive = w @ Gw.T
    x = np.zeros(nx)
    warp = _warp(ss)
    if warp is not None:
        # start with the road's warp in the tyres (the stationary state's, see body_closed_loop)
        x = warp * (warp @ ss.E @ wheels[0])
    nout = len(ss.outputs)
    out = np.empty((steps, len(loop.outputs)))
    for k in range(total - 1):
        if k >= warmup:
            out[k - warmup, :nout] = Hx @ x
        x = Fx @ x + drive[k]
    out[:, nout:] = wheels[warmup:warmup + steps]
    return dict(zip(loop.outputs, out.T))


def continuous_response(car: HalfCar | FullCar, speed: float, frequency_hz, *, gain=None,
                        tracks: str = "independent") -> dict[str, np.ndarray]:
    """The continuous car's response to a sinusoidal road under the front wheel of the
    left track (the half car's one track), per m of road height, keyed by output.

    The rear wheel of that track sees the same road ``e^{-j w (a + b) / V}`` later,
    exactly; the other track is flat (``"independent"``) or the same road
    (``"identical"``). ``u = -gain x`` acts continuously.
    """
    _check_car(car)
    if _tracks(tracks)[0] == "coherent":
        raise SuspensionError("a coherent pair of tracks is random: it has spectra, not a "
                              "response to one road; give independent or identical",
                              argument="tracks")
    speed = check_positive("speed", speed)
    ss = state_space(car)
    nx, nc = ss.A.shape[0], ss.B.shape[1]
    K = _gain(car, gain, nx, nc)
    A, C = ss.A - ss.B @ K, ss.C - ss.D @ K
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    tau = car.wheelbase / speed
    out = np.empty((len(ss.outputs), len(f)), dtype=complex)
    left = [i for i, name in enumerate(car.corners)
            if name in ("f", "r") or name[1] == "l" or tracks == "identical"]
    for k, fk in enumerate(f):
        s = 2j * np.pi * fk
        # road heights per wheel for a unit height under the front wheel; w = s zr
        zr = np.zeros(nc, dtype=complex)
        for i in left:
            zr[i] = 1.0 if car.corners[i][0] == "f" else np.exp(-s * tau)
        x = np.linalg.solve(s * np.eye(nx) - A, ss.E @ (s * zr))
        out[:, k] = C @ x
    return dict(zip(ss.outputs, out))
