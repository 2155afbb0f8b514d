"""The whole car's closed loop on its wheels' roads: wheelbase delay, tracks, law, sensors, Hold.

The half and the full car in :class:`~suspensim.closedloop.ClosedLoop`'s form, for a
random road (the ISO 8608 filter of eq. 24 on each track) and a law that reads the state
or the car's sensors (travel at every corner, body accelerometers), with sensor noise, an
actuator lag and the ISO 2631-1 filter. The rear wheel meets the front wheel's road
``(a + b) / V`` later: a delay line of the front road's past samples, exact for a whole
number of steps and linearly interpolated between two samples otherwise (docs/vehicle.md
states its error). The loop's :class:`~suspensim.closedloop.Hold` gives the RMS over all
time (the default), the samples on request.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from ._blas import one_blas_thread
from ._checks import (SuspensionError, UnstableDesignError, check_choice, check_int,
                      check_positive, check_shape, check_time_step)
from .actuator import IDEAL_ACTUATOR, Actuator
from .bodies import FullCar, HalfCar, state_space, state_space_arrays
from .closedloop import ClosedLoop, Hold, append_wk, hold_wk, require_stable, solve_stein
from .law import DiscreteLaw
from .roads import WHITE_NOISE_INTENSITY, Bump, RandomRoad
from .sensors import NO_NOISE, SensorNoise
from .signals import (ACCELEROMETERS, BODY_ACCELERATION, BODY_MOTIONS, INSTANTS, Instant,
                      corner_signals)

__all__ = [
    "ACCELEROMETERS",
    "TRACKS",
    "CoherentTracks",
    "check_tracks",
    "track_coherence",
    "WheelbaseDelay",
    "road_tracks",
    "road_system",
    "body_closed_loop",
    "body_closed_loops",
    "state_law",
    "sensor_signals",
    "stationary_rms",
    "block_stationary_covariance",
    "stationary_covariance",
    "output_covariances",
    "simulate_samples",
    "continuous_response",
    "frequency_response",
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


def _discretise(ss, dt: float, bandwidth_hz: float | None = None):
    """Phi, Gamma_u, Gamma_w of the plant's exact zero-order-hold discretisation.

    With an actuator lag of ``bandwidth_hz`` at every corner the discretised state is
    ``[x; Fa]``, ``Fa' = 2 pi bandwidth_hz (u - Fa)`` the force that acts: it moves within
    a step, so plant and lag are discretised together (as the quarter car's).
    """
    return tuple(m[0] for m in _discretise_all(ss.A[None], ss.B[None], ss.E[None], dt,
                                               bandwidth_hz))


def _discretise_all(A, B, E, dt: float, bandwidth_hz: float | None = None):
    """:func:`_discretise` of each car of a batch (``A``, ``B``, ``E`` (n, ., .))."""
    n, nx, nc = B.shape
    m = nx + (0 if bandwidth_hz is None else nc)
    M = np.zeros((n, m + 2 * nc, m + 2 * nc))
    M[:, :nx, :nx], M[:, :nx, m + nc:] = A, E
    if bandwidth_hz is None:
        M[:, :nx, m:m + nc] = B
    else:
        omega = 2.0 * math.pi * bandwidth_hz
        M[:, :nx, nx:m] = B
        M[:, nx:m, nx:m] = -omega * np.eye(nc)
        M[:, nx:m, m:m + nc] = omega * np.eye(nc)
    with one_blas_thread():
        X = scipy.linalg.expm(M * dt)
    return X[:, :m, :m], X[:, :m, m:m + nc], X[:, :m, m + nc:]


def _warp(car) -> np.ndarray | None:
    """The unit row ``l`` with ``l A = 0`` and ``l B = 0`` of ``car``'s state space (the
    full car's road warp of travel plus tyre deflection, :attr:`~suspensim.bodies.
    FullCar.warp`), None when there is none (the half car)."""
    return car.warp if isinstance(car, FullCar) else None


def _warps(cars) -> np.ndarray | None:
    """:func:`_warp` of each car of a batch, (n, nx); None when the cars have none. From
    the geometry, which the cars of a loop share: the same row for each, alone or in a
    batch (it was the left singular vector of ``[A B]``, car by car, a tenth of the
    loop's Python; the test checks it against that)."""
    warp = _warp(cars[0])
    return None if warp is None else np.repeat(warp[None], len(cars), axis=0)


def _force_states(law: DiscreteLaw, staged: int) -> list[tuple[int, int]]:
    """``(i, j)`` for each state ``i`` of ``law`` whose update is its force ``j``
    (``[Ac Bc]`` row ``i`` is ``[Cc Dc]`` row ``j``, exactly), when the law reads its
    ``staged`` samples (``staged`` > 0): then ``c_i[k+1] = u_j[k]``."""
    if not staged:
        return []
    step = np.concatenate([law.Ac, law.Bc], axis=1)
    force = np.concatenate([law.Cc, law.Dc], axis=1)
    pairs = []
    for i, row in enumerate(step):
        same = np.flatnonzero(np.all(force == row, axis=1))
        if same.size:
            pairs.append((i, int(same[0])))
    return pairs


def _corner_geometries(cars) -> np.ndarray:
    """Each car's corner geometry (:attr:`FullCar.corner_geometry`), (n, corners,
    motions); the first's alone, (1, ...), when the cars share the place of their CG (a
    Monte Carlo's sampled cars do: their wheelbase and track are one loop's already)."""
    first = cars[0]
    if all(c.a == first.a and c.b == first.b for c in cars):
        return _geometry(first)[None]
    return np.stack([_geometry(c) for c in cars])


@functools.lru_cache(maxsize=64)
def _geometry(car) -> np.ndarray:
    """``car.corner_geometry``, read-only, once per car (a block asks for it each time)."""
    g = car.corner_geometry
    g.setflags(write=False)
    return g


def _warp_bases(warps: np.ndarray, E_road: np.ndarray):
    """The full car's plant states without its warp, per car: ``x = V z + back r``.

    ``l x = l E_road r`` holds at every step (``warps`` are each car's ``l``, the warp no
    force moves; ``E_road`` maps the road's state to the plant's road input, per car), so
    one coordinate of ``x`` follows from the others: the last of those with the largest
    weight in ``l`` (on a car with the usual geometry, the right rear tyre's deflection),
    the same for every car of the batch. ``z = x[keep]`` are the others, each a state of
    the car as it is, so that the loop's rows stay as sparse as the car's equations (an
    orthonormal basis of the warp's null space would make every output read every
    state). Entries of ``l`` below 1e-12 of its largest are rounding (the warp has no
    velocity part) and are taken as zero.
    """
    n, nx = warps.shape
    big = np.abs(warps).max(axis=1, keepdims=True)
    l = np.where(np.abs(warps) > 1e-12 * big, warps, 0.0)
    # each car's last entry of at least half its largest weight
    heavy = np.abs(l) >= 0.5 * np.abs(l).max(axis=1, keepdims=True)
    drops = nx - 1 - np.argmax(heavy[:, ::-1], axis=1)
    if np.any(drops != drops[0]):
        raise SuspensionError("the cars of one loop have different warps", argument="cars")
    drop = int(drops[0])
    keep = np.delete(np.arange(nx), drop)
    V = np.repeat(np.eye(nx)[None][:, :, keep], n, axis=0)
    V[:, drop] = -l[:, keep] / l[:, drop, None]
    back = (l[:, None, :] @ E_road) / l[:, drop, None, None]
    full = np.zeros((n, nx, E_road.shape[-1]))
    full[:, drop] = back[:, 0]
    return V, full, keep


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


def road_system(car, road: RandomRoad | Bump, dt: float, tracks):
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
    """:func:`road_system` of a car with ``nt`` tracks and this wheelbase."""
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


def state_law(car: HalfCar | FullCar, gain, dt: float) -> DiscreteLaw:
    """``u[k] = -gain x[k]``: a whole car's state feedback as a law that reads its state.

    ``gain`` is (corners, states) over :func:`~suspensim.signals.model_states`; the law
    reads all of them, in order, and has no state of its own.
    """
    _check_car(car)
    ss = state_space(car)
    nx, nc = ss.A.shape[0], ss.B.shape[1]
    K = check_shape("gain", gain, (nc, nx))
    return DiscreteLaw(np.zeros((0, 0)), np.zeros((0, nx)), np.zeros((nc, 0)), -K, "state",
                       dt, reads=ss.states)


def sensor_signals(car: HalfCar | FullCar, law: DiscreteLaw | None = None
                   ) -> tuple[str, ...]:
    """The measured signals of ``car``'s loop: the suspension travel at every corner
    (``travel_measured_<c>``), then the body accelerometers (``acc_measured_<c>``) at
    the corners of :data:`ACCELEROMETERS` and at any other corner ``law`` reads, in
    corner order.

    >>> sensor_signals(FullCar())[4:]
    ('acc_measured_fl', 'acc_measured_fr', 'acc_measured_rl')
    """
    model = car.model
    reads = set(law.reads) if law is not None and law.measures == "sensors" else set()
    acc = tuple(name for c, name in zip(car.corners, corner_signals("acc_measured", model))
                if c in ACCELEROMETERS[model] or name in reads)
    return corner_signals("travel_measured", model) + acc


def _check_law(car, law, dt: float, ss) -> None:
    """Refuse a law that does not run on ``car`` at ``dt`` (argument ``law``, ``reads``,
    ``dt``)."""
    if not isinstance(law, DiscreteLaw):
        raise SuspensionError(f"law must be a DiscreteLaw; got {law!r}", argument="law")
    model = car.model
    if law.reads is None:
        raise SuspensionError(f"law is a quarter car's (it names no signals it reads); a "
                              f"{model} car's law names them (reads=)", argument="law")
    if law.n_forces != len(car.corners):
        raise SuspensionError(f"law commands {law.n_forces} forces; the {model} car has "
                              f"{len(car.corners)} corners ({', '.join(ss.inputs)})",
                              argument="law")
    if abs(law.dt - dt) > 1e-15 * dt:
        raise SuspensionError(f"the law runs at dt = {law.dt!r}, the loop at {dt!r}",
                              argument="dt")
    if law.measures == "state":
        if law.reads != ss.states:
            raise SuspensionError(f"a state law on the {model} car reads its states "
                                  f"{', '.join(ss.states)} in order; got "
                                  f"{', '.join(law.reads)}", argument="reads")
        return
    carried = corner_signals("travel_measured", model) + corner_signals("acc_measured", model)
    for name in law.reads:
        if name not in carried:
            raise SuspensionError(f"{name!r} is no sensor of the {model} car; a law reads "
                                  f"{', '.join(carried)}", argument="reads")


def _check_options(noise, actuator, comfort, model: str) -> SensorNoise:
    """The sensors' noise (None: none), after refusing what the whole car does not take."""
    noise = NO_NOISE if noise is None else noise
    if not isinstance(noise, SensorNoise):
        raise SuspensionError(f"noise must be a SensorNoise or None; got {noise!r}",
                              argument="noise")
    if not isinstance(actuator, Actuator):
        raise SuspensionError(f"actuator must be an Actuator; got {actuator!r}",
                              argument="actuator")
    for name in ("force_limit", "rate_limit"):
        if getattr(actuator, name) is not None:
            raise SuspensionError(f"a {model} car's actuator takes a bandwidth only so far, "
                                  f"no {name.replace('_', ' ')}", argument=name)
    if not isinstance(comfort, bool):
        raise SuspensionError(f"comfort must be True or False; got {comfort!r}",
                              argument="comfort")
    return noise


def body_closed_loop(car: HalfCar | FullCar, road: RandomRoad | Bump, *, dt: float = 1e-3,
                     law: DiscreteLaw | None = None, gain=None,
                     noise: SensorNoise | None = None, actuator: Actuator = IDEAL_ACTUATOR,
                     comfort: bool = False, tracks="independent") -> ClosedLoop:
    """The discrete closed loop of ``car`` on ``road`` under ``law``, with its Hold.

    ``xi = [z (the plant), c (the law's states), F (the force acting when the sensors
    are read, per corner: a lag's state, or for the ideal actuator the force of the step
    before), n (each sensor's noise, when there is any), r (the road of each track and
    the delay line of its past samples), q (the Wk filter, with comfort)]``, blocks
    ``"plant"``, ``"controller"``, ``"actuator"``, ``"noise"``, ``"road"`` (``"delay"``
    within it), ``"filters"``. ``z`` is the plant's state ``x``
    (:func:`~suspensim.bodies.state_space`), but for the full car the 14 directions of
    ``x`` other than the road warp, which the road's state gives exactly (``x = V z +
    back r``, :func:`_warp_bases`), so that the loop has no pole at 1. ``d`` = [one unit normal per
    track (two per road of a coherent pair), one per sensor for its noise].

    The plant is discretised exactly (zero-order hold of the force and of each wheel's
    road velocity over the step, ``w = (zr[k+1] - zr[k]) / dt``, as the quarter car's
    loop), with the lag ``F' = 2 pi f_b (u - F)`` at every corner when ``actuator`` has a
    bandwidth. The sensors (:func:`sensor_signals`) are read just before the force steps,
    as the quarter car's (docs/conventions.md): ``travel_measured_<c> = d_c(kT) + n``,
    ``acc_measured_<c>`` the body's vertical acceleration at the corner under the force
    acting then, ``+ n``; each sensor's noise is the quarter car's model of that sensor
    (:class:`~suspensim.sensors.SensorNoise`: the travel density on every travel sensor,
    the accelerometer's on every accelerometer), independent of the others'. The law
    computes ``u[k]`` from them (or from ``x[k]``), so its feed-through makes no
    algebraic loop.

    Outputs: the plant's :func:`~suspensim.signals.model_outputs` but its ideal sensors,
    at the samples just after the force steps; the measured signals (what the law read,
    noise included); the road height under every wheel (``road_height_fl``, ...); with
    ``comfort`` the ISO 2631-1 Wk-weighted heave acceleration at the CG,
    ``acc_weighted`` (the digital filter of :func:`~suspensim.comfort.wk_state_space`
    on the samples of ``acc``). ``loop.hold`` describes the plant between the samples
    (:class:`~suspensim.closedloop.Hold`), for the continuous-time RMS.

    On a :class:`~suspensim.roads.Bump` the road of each track is an integrator of its
    velocity, ``d`` one input per track (the bump's ``w[k]`` under the tracks of
    :func:`road_tracks`, zero under the other), and the rear wheels meet it through the
    same delay line; ``tracks`` is then ignored.

    Parameters
    ----------
    law : DiscreteLaw, optional
        A whole car's law (``reads`` names what it reads: every state, or measured
        signals); None with no ``gain`` is passive.
    gain : array (corners, states), optional
        State feedback ``u = -gain x`` (:func:`state_law`), instead of ``law``.
    noise : SensorNoise, optional
        Of every sensor; None is none.
    actuator : Actuator
        Ideal, or a first-order lag (``bandwidth_hz``) at every corner; a force or rate
        limit is refused (nonlinear: not on the whole car yet).
    comfort : bool
        Append the Wk filter on ``acc``; needs dt <= 2.5 ms.
    tracks : {"independent", "identical", "coherent"} or CoherentTracks
        The full car's left and right tracks (:data:`TRACKS`).
    """
    _check_car(car)
    return body_closed_loops([car], road, dt=dt, law=law, gain=gain, noise=noise,
                             actuator=actuator, comfort=comfort, tracks=tracks)


def body_closed_loops(cars, road: RandomRoad | Bump, *, dt: float = 1e-3,
                      law: DiscreteLaw | None = None, gain=None,
                      noise: SensorNoise | None = None, actuator: Actuator = IDEAL_ACTUATOR,
                      comfort: bool = False, tracks="independent",
                      road_states=None) -> ClosedLoop:
    """:func:`body_closed_loop` of several cars at once, one loop with a car per batch row.

    The cars are of one model and one geometry (wheelbase and track: the same road and
    the same states), as a Monte Carlo's sampled cars are (:func:`~suspensim.bodysim.
    body_cars`); they differ in their masses, springs and dampers. Each car's rows are
    those :func:`body_closed_loop` gives it alone (the same products, car by car), built
    for the whole batch at once: 64 full cars in 0.05-0.06 s against 0.13 s one by one
    (measured 2026-12-24).

    ``road_states`` = ``(keep, taps)`` builds the loop for the simulator's ring buffers
    (:func:`~suspensim.bodysim.road_delay`): of the road's states (:func:`road_system`)
    only ``keep``, the rows of ``taps`` (indices into ``keep``) zero, since the kernel
    sets them from their delay line. Its rows are those of the whole loop on the states
    kept, but it is no model of the road: for the kernel only. On the full car at 100
    km/h and 1 ms it has 37 states, not 227.
    """
    cars = list(cars)
    if not cars:
        raise SuspensionError("cars must hold at least one car", argument="cars")
    for c in cars:
        _check_car(c)
    first = cars[0]
    if any(type(c) is not type(first) or c.wheelbase != first.wheelbase
           or getattr(c, "track", None) != getattr(first, "track", None) for c in cars):
        raise SuspensionError("the cars of one loop share a model, a wheelbase and a track",
                              argument="cars")
    _check_road(road)
    _tracks(tracks)
    dt = check_positive("dt", dt)
    noise = _check_options(noise, actuator, comfort, first.model)
    ss = state_space(first)
    if gain is not None:
        if law is not None:
            raise SuspensionError("give a law or a gain, not both", argument="gain")
        law = state_law(first, gain, dt)
    if law is not None:
        _check_law(first, law, dt, ss)
    nx, nw = ss.B.shape
    n = len(cars)
    A, B, E, C_all, D_all = state_space_arrays(cars)

    def rows(names):
        idx = [ss.outputs.index(k) for k in names]
        return C_all[:, idx], D_all[:, idx]

    sensors = sensor_signals(first, law)
    Fr, Gr, Rw, _, sources = road_system(first, road, dt, tracks)
    RwFr = Rw @ Fr
    if road_states is not None:
        kept, taps = road_states
        Fr = Fr[kept][:, kept]
        Fr[taps] = 0.0
        Gr, Rw, RwFr = Gr[kept], Rw[:, kept], RwFr[:, kept]
    nr, nt = Gr.shape
    lag = actuator.bandwidth_hz is not None
    Phi, Gu, Gw = _discretise_all(A, B, E, dt, actuator.bandwidth_hz)
    # the full car's road warp: l'x - l'E zr_wheels is constant (l A = 0, l B = 0, so
    # l'x[k+1] - l'x[k] = dt l'E w[k] exactly) and 0 in the stationary state; the loop
    # keeps 14 of the plant's states, z = x[keep], with x = V z + back r (_warp_bases)
    V, back, keep = np.eye(nx)[None], np.zeros((1, nx, nr)), np.arange(nx)
    warps = _warps(cars)
    if warps is not None:
        V, back, keep = _warp_bases(warps, E @ Rw)
    nc = 0 if law is None else law.n_states
    nm = len(sensors)
    nn = nm if noise.active else 0
    # the road last (but the Wk filter's, appended after it): nothing else feeds it, so
    # the stationary covariance solves it once per chunk (bodysim) and draws it first
    sizes = {"plant": V.shape[2], "controller": nc, "actuator": nw, "noise": nn, "road": nr}
    states, start = {}, 0
    for name, size in sizes.items():
        states[name] = slice(start, start + size)
        start += size
    states["delay"] = slice(states["road"].start + sources, states["road"].stop)
    ns, nd = start, nt + nn
    sp, sr, sc, sa, sn = (states[k] for k in ("plant", "road", "controller", "actuator",
                                               "noise"))
    # every row below is a function of [xi; d; v]: the quantities v are staged, computed
    # once per step in this order, each block from the ones before it, and read by the
    # rows they move (_kernel's stage): the road under the wheels (each wheel's road
    # velocity over the step; the warp's road term), the body's accelerations but the
    # force's part (the accelerometers' and the body's share it), the samples m that a
    # law of the sensors reads, its forces u, the body's accelerations
    reads = [] if law is None or law.measures == "state" else [
        sensors.index(r) for r in law.reads]
    body = [BODY_ACCELERATION[m] for m in BODY_MOTIONS[first.model]]
    nsm, nb, nq = len(reads), len(body), 0 if warps is None else 1
    o = ns + nd
    sw = slice(o, o + nw)
    sq = slice(sw.stop, sw.stop + nq)
    sx = slice(sq.stop, sq.stop + nb)
    sm = slice(sx.stop, sx.stop + nsm)
    su = slice(sm.stop, sm.stop + nw)
    sb = slice(su.stop, su.stop + nb)
    nz = sb.stop
    stage = np.zeros((n, nz - o, nz))

    def row(block: slice) -> slice:
        """The rows of ``stage`` that compute the staged columns ``block``."""
        return slice(block.start - o, block.stop - o)

    X = np.zeros((n, nx, nz))
    X[:, :, sp] = V
    if nq:
        drop = nx * (nx - 1) // 2 - int(keep.sum())  # the one index keep leaves out
        X[:, drop, sq] = 1.0
        stage[:, row(sq), sr] = back[:, drop:drop + 1]
    Sa = np.zeros((nw, nz))
    Sa[:, sa] = np.eye(nw)
    Zr = np.zeros((nw, nz))
    Zr[:, sr] = Rw
    U = np.zeros((nw, nz))
    U[:, su] = np.eye(nw)
    # each wheel's road velocity over step k, from the road's state and inputs
    stage[:, row(sw), sr] = (RwFr - Rw) / dt
    stage[:, row(sw), ns:ns + nt] = Rw @ Gr / dt
    W = np.zeros((nw, nz))
    W[:, sw] = np.eye(nw)
    # the body's accelerations from its motion alone, staged; under the force acting at
    # kT- (an accelerometer's, at its corner) or under the new force (the body's)
    Cb, Db = rows(body)
    stage[:, row(sx)] = Cb @ X
    Xb = np.zeros((nb, nz))
    Xb[:, sx] = np.eye(nb)
    geometry = _corner_geometries(cars)
    # the sensors at kT-, under the force acting then, plus their noise (eq. 7 per corner)
    Cm, Dm = rows(sensors)
    Ys = Cm @ X + Dm @ Sa
    accelerometers = [i for i, k in enumerate(sensors) if k.startswith("acc_measured")]
    at = [corner_signals("acc_measured", first.model).index(sensors[i])
          for i in accelerometers]
    Ys[:, accelerometers] = geometry[:, at] @ Xb + Dm[:, accelerometers] @ Sa
    if nn:
        Ys[:, :, sn] += np.eye(nn)
    if law is not None:
        Mm = X if law.measures == "state" else Ys[:, reads]
        if nsm:
            stage[:, row(sm)] = Mm
        # the law as the ECU runs it: u = Cc c + Dc m, from its samples (or the state)
        stage[:, row(su), sc] = law.Cc
        if nsm:
            stage[:, row(su), sm] = law.Dc
        else:
            stage[:, row(su)] += law.Dc @ Mm
    # the force on the car at the sample: the lag's state, or the command itself
    Fu = Sa if lag else U
    Pp = np.concatenate([X, np.broadcast_to(Sa, (n,) + Sa.shape)], axis=1) if lag else X
    moved = Phi @ Pp + Gu @ U + Gw @ W
    T = np.zeros((n, ns, nz))
    T[:, sp] = moved[:, keep]
    T[:, sa] = moved[:, nx:] if lag else U
    T[:, sr, sr] = Fr
    T[:, sr, ns:ns + nt] = Gr
    if nn:
        # each sensor's low-pass, sampled exactly: n[k+1] = a n[k] + b e[k]
        a, b = noise.sampled(dt)
        T[:, sn, sn] = a * np.eye(nn)
        T[:, sn, ns + nt:ns + nd] = np.diag([b[0] if s.startswith("travel") else b[1]
                                             for s in sensors])
    if nc:
        T[:, sc, sc] += law.Ac
        if nsm:
            T[:, sc, sm] += law.Bc
        else:
            T[:, sc] += law.Bc @ Mm
        # a state that is the law's own force of the step (FSLQR's and H2's are: eq. 22's
        # force one step late) reads that force: the same sum, bit for bit, made once
        for i, j in _force_states(law, nsm):
            T[:, sc.start + i] = 0.0
            T[:, sc.start + i, su.start + j] = 1.0
    measured = ("travel_measured", "acc_measured")
    shown = [k for k in ss.outputs if not k.startswith(measured)]
    Co, Do = rows(shown)
    HJo = Co @ X + Do @ Fu
    # the body's accelerations staged (a); each corner's is the body's at its place, T_c a
    ib = [shown.index(k) for k in body]
    stage[:, row(sb)] = Xb + Db @ Fu
    HJo[:, ib] = 0.0
    HJo[:, ib, sb] = np.eye(nb)
    ic = [shown.index(k) for k in corner_signals("acc", first.model)]
    HJo[:, ic] = 0.0
    HJo[:, ic, sb] = geometry
    # the samples the law reads are staged: their outputs read them
    Yo = Ys.copy()
    if nsm:
        Yo[:, reads] = 0.0
        Yo[:, reads, sm] = np.eye(nsm)
    HJ = np.concatenate([HJo, Yo, np.broadcast_to(Zr, (n,) + Zr.shape)], axis=1)
    outputs = tuple(shown) + sensors + corner_signals("road_height", first.model)
    hold = _body_hold(A, B, E, actuator, dt, Pp, Sa, Zr, U, W, states, ns, Co, Do, Cm, Dm)
    F, G, H, J = T[:, :, :ns], T[:, :, ns:], HJ[:, :, :ns], HJ[:, :, ns:]
    # v over [xi; d], for the loop over [xi; d] (_collapsed): each block from those before
    K = np.zeros((n, nz - o, o))
    for block in (slice(sw.start, sq.stop), sx, sm, su, sb):
        at = row(block)
        K[:, at] = stage[:, at, :o] + stage[:, at, o:block.start] @ K[:, :at.start]
    forces = row(su)
    if comfort:
        Bo, Dclip = np.zeros((n, ns, 1)), np.zeros((n, len(outputs), 1))
        F, G, H, J, K, _, Dclip = append_wk(F, G, H, J, K, Bo, Dclip, dt,
                                            outputs.index("acc"))
        nf = F.shape[1] - ns
        stage = np.concatenate([stage[:, :, :ns], np.zeros((n, stage.shape[1], nf)),
                                stage[:, :, ns:]], axis=2)
        hold = hold_wk(hold, H, J, Dclip)
        outputs += ("acc_weighted",)
        # the filter's states before the road's, so that the road stays the loop's last
        # block (nothing else feeds it: its covariance by blocks, its start drawn first)
        r0, nq = sr.start, F.shape[1] - ns
        order = np.r_[np.arange(r0), np.arange(ns, ns + nq), np.arange(r0, ns)]
        F, G, H = F[:, order][:, :, order], G[:, order], H[:, :, order]
        K = K[:, :, np.r_[order, np.arange(F.shape[1], K.shape[2])]]
        stage = stage[:, :, np.r_[order, np.arange(F.shape[1], stage.shape[2])]]
        hold = dataclasses.replace(
            hold, P=hold.P[:, :, np.r_[order, np.arange(F.shape[1], hold.P.shape[2])]])
        states["filters"] = slice(r0, r0 + nq)
        states["road"] = slice(r0 + nq, F.shape[1])
        states["delay"] = slice(states["delay"].start + nq, F.shape[1])
    else:
        states["filters"] = slice(ns, ns)
    staged = ClosedLoop(F, G, H, J, dt, isinstance(road, RandomRoad), command=K,
                        outputs=outputs, states=states, hold=hold, stage=stage)
    return _collapsed(staged, nd, forces)


def _plus(A: np.ndarray, B: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``A + B K`` (batch axis first), the product on the rows of ``B`` that are not zero.

    C-ordered whatever ``A``'s layout (the comfort filter's reordering leaves the batch
    axis innermost): each car's matrix is then laid out alike in a batch of any size, so
    that LAPACK's solves on it (the stationary covariance) give the same bits for a car
    alone and in a batch. Laid out otherwise, they differed by rounding, which the
    stationary draw of a near-singular covariance magnified to 2e-5 of a state.
    """
    out = np.array(A, order="C")
    moved = B != 0.0
    rows = np.flatnonzero(np.any(moved, axis=(0, 2)))
    if rows.size:
        # and only the staged quantities that some row reads
        cols = np.flatnonzero(np.any(moved, axis=(0, 1)))
        out[:, rows] += B[:, rows][:, :, cols] @ K[:, cols]
    return out


def _collapsed(staged: ClosedLoop, nd: int, forces: slice) -> ClosedLoop:
    """The loop over ``[xi; d]`` of a loop whose last inputs are its staged quantities
    ``v = K [xi; d]`` (``command``): ``F = F0 + Gv Kx``, ``G = Gd + Gv Kd``, and so
    ``H``, ``J`` and the Hold's ``P``; ``staged`` is kept as the loop's :attr:`staged`,
    which the simulator runs (a row that nothing staged moves is the same in both, bit
    for bit). Its ``command`` is the rows ``forces`` of ``K``, the law's."""
    ns = staged.n_states
    K = staged.command
    F, G = _plus(staged.F, staged.G[:, :, nd:], K[:, :, :ns]), _plus(
        staged.G[:, :, :nd], staged.G[:, :, nd:], K[:, :, ns:])
    H, J = _plus(staged.H, staged.J[:, :, nd:], K[:, :, :ns]), _plus(
        staged.J[:, :, :nd], staged.J[:, :, nd:], K[:, :, ns:])
    P = staged.hold.P
    hold = dataclasses.replace(staged.hold, P=_plus(P[:, :, :ns + nd], P[:, :, ns + nd:], K))
    return dataclasses.replace(staged, F=F, G=G, H=H, J=J, hold=hold, staged=staged,
                               command=K[:, forces], stage=None)


def _body_hold(A, B, E, actuator: Actuator, dt: float, Pp, Sa, Zr, Ku, W, states, ns: int,
               Co, Do, Cm, Dm) -> Hold:
    """The whole car between two samples (:class:`~suspensim.closedloop.Hold`), per car.

    ``s = [x (and the lag's force per corner); zr, u, w per corner; each sensor's
    noise]``: eq. 2 under the held command and road velocities (the road height moving
    linearly), the noise held; rows over ``[xi; d]`` as in :func:`body_closed_loop`.
    The outputs are the loop's in its order; the measured ones are the sensors' signals
    (their samples are the signals at the end of the step before). ``A``, ``B``, ``E``,
    ``Co``, ``Do``, ``Cm``, ``Dm`` have a leading batch axis (a car each); the rows
    over ``[xi; d]`` have one or are the cars' alike.
    """
    n, nx, nw = B.shape
    lag = actuator.bandwidth_hz is not None
    npl = Pp.shape[-2]
    zr, cmd, vel = (slice(npl + i * nw, npl + (i + 1) * nw) for i in range(3))
    sn = np.arange(ns)[states["noise"]]
    size = npl + 3 * nw + sn.size
    M = np.zeros((n, size, size))
    M[:, :nx, :nx] = A
    M[:, :nx, vel] = E
    M[:, zr, vel] = np.eye(nw)
    if lag:
        omega = 2.0 * np.pi * actuator.bandwidth_hz
        M[:, :nx, nx:npl] = B
        M[:, nx:npl, nx:npl] = -omega * np.eye(nw)
        M[:, nx:npl, cmd] = omega * np.eye(nw)
        force = slice(nx, npl)
    else:
        M[:, :nx, cmd] = B
        force = cmd
    noise = np.zeros((sn.size, Pp.shape[-1]))
    noise[np.arange(sn.size), sn] = 1.0
    P = np.concatenate([np.broadcast_to(m, (n,) + m.shape[-2:])
                        for m in (Pp, Zr, Ku, W, noise)], axis=1)
    no, nm = Co.shape[1], Cm.shape[1]
    C = np.zeros((n, no + nm + nw, size))
    C[:, :no, :nx] = Co
    C[:, :no, force] += Do
    C[:, no:no + nm, :nx] = Cm
    C[:, no:no + nm, force] += Dm
    if sn.size:
        C[:, no:no + nm, npl + 3 * nw:] += np.eye(sn.size)
    C[:, no + nm:, zr] = np.eye(nw)
    return Hold(M, P, C, np.zeros((n, size, 1)), dt, size, ())


def stationary_rms(loop: ClosedLoop, instant: Instant = "continuous") -> dict[str, float]:
    """Each output's exact stationary RMS: over all time (``instant="continuous"``, the
    mean over each step of the continuous signal, :meth:`ClosedLoop.output_covariance`)
    or at the samples (``"samples"``, ``H S H' + J J'``), with ``S = F S F' + G G'``.

    Solved by Bartels and Stewart's method (:func:`stationary_covariance`), not the
    quarter car's doubling: a symmetric car on identical tracks has states of zero
    variance (its roll), where the doubling's relative stopping rule never holds.
    """
    check_choice("instant", instant, INSTANTS)
    require_stable(loop, "the law")
    var = np.diagonal(output_covariances(loop)[INSTANTS.index(instant)][0]).copy()
    return dict(zip(loop.outputs, np.sqrt(np.maximum(var, 0.0)).tolist()))


def stationary_covariance(loop: ClosedLoop) -> np.ndarray:
    """The stationary covariance of a whole car's ``loop`` (one car), ``S = F S F' + G G'``.

    With the road block last (no Wk filter after it), by blocks
    (:func:`block_stationary_covariance`: the road's own equation, the car-road block in
    the Schur basis of the car's, then the car's small Lyapunov equation), which the
    simulator's stationary start shares, so that analyze and simulate give the same
    exact numbers. Otherwise Bartels and Stewart's method on the loop balanced
    (:func:`~suspensim.closedloop.solve_stein`) and one step of iterative refinement
    (the same solve on the residual): the delay line's shift chain makes the whole solve
    ill-conditioned (to 1e-8 of an RMS alone; 1e-10 refined, as a decoupled half car
    against two quarter cars shows).
    """
    F, G = loop.F[0], loop.G[0]
    road = loop.states["road"]
    with one_blas_thread():
        if road.stop == loop.n_states:
            S, _ = block_stationary_covariance(F, G, road)
        else:
            S = solve_stein(F, G @ G.T)
            S = S + solve_stein(F, F @ S @ F.T + G @ G.T - S)
    return 0.5 * (S + S.T)


def block_stationary_covariance(F: np.ndarray, G: np.ndarray, road: slice, road_part=None):
    """``S = F S F' + G G'`` of one car's loop whose trailing ``road`` block is fed by
    no other state, and lower triangular (the roads, then each track's delay line).

    With ``F = [[A, B], [0, R]]`` and ``G = [Gz; Gr]``: ``Srr = R Srr R' + Gr Gr'`` (the
    road's own, the same for every car: give it as ``road_part``), then ``Szr = A Szr R'
    + B Srr R' + Gz Gr'``, a Stein equation solved column by column by forward
    substitution (``R`` is lower triangular; most of its columns are the delay line's
    links, whose own pole is 0: one product with ``A`` each), then
    ``Szz`` from the car's small Lyapunov equation. A few milliseconds for the full car's
    212 states where Bartels and Stewart on the whole loop take tens. Returns ``(S,
    Srr)``; falls back to the whole loop's solve when the blocks are not so.
    """
    n = F.shape[0]
    r0 = road.start
    A, B, R = F[:r0, :r0], F[:r0, r0:], F[r0:, r0:]
    Gz, Gr = G[:r0], G[r0:]
    if road.stop != n or F[r0:, :r0].any() or np.triu(R, 1).any():
        return solve_stein(F, G @ G.T), None
    Srr = road_part if road_part is not None else scipy.linalg.solve_discrete_lyapunov(
        R, Gr @ Gr.T)
    Q = B @ Srr @ R.T + Gz @ Gr.T
    # column by column (R is lower triangular): (I - R_jj A) Szr_j = A sum_{k<j} Szr_k
    # R_jk + Q_j; a delay link's R_jj is 0 and its row one or two taps, so most columns
    # are one product with A, and the few distinct R_jj (the roads' poles) one LU each
    Szr = np.zeros(Q.shape)
    eye, lus = np.eye(r0), {}
    for j in range(R.shape[0]):
        taps = np.flatnonzero(R[j, :j])
        rhs = Q[:, j] + A @ (Szr[:, taps] @ R[j, taps]) if taps.size else Q[:, j].copy()
        pole = R[j, j]
        if pole == 0.0:
            Szr[:, j] = rhs
        else:
            if pole not in lus:
                lus[pole] = scipy.linalg.lu_factor(eye - pole * A)
            Szr[:, j] = scipy.linalg.lu_solve(lus[pole], rhs)
    cross = A @ Szr @ B.T
    Szz = solve_stein(A, cross + cross.T + B @ Srr @ B.T + Gz @ Gz.T)
    S = np.empty((n, n))
    S[:r0, :r0], S[:r0, r0:], S[r0:, :r0], S[r0:, r0:] = Szz, Szr, Szr.T, Srr
    return 0.5 * (S + S.T), Srr


def output_covariances(loop: ClosedLoop, S: np.ndarray | None = None):
    """``(continuous, samples)`` output covariances of a whole car's ``loop`` (one car),
    each (1, ny, ny), from its stationary covariance ``S`` (:func:`stationary_covariance`
    when None)."""
    if S is None:
        S = stationary_covariance(loop)
    return loop.output_covariance(np.asarray(S).reshape((1,) + loop.F.shape[1:]))


def simulate_samples(car: HalfCar | FullCar, road: RandomRoad, *, steps: int, seed: int,
                     dt: float = 1e-3, gain=None, tracks: str = "independent",
                     warmup: int = 0) -> dict[str, np.ndarray]:
    """A simulation of :func:`body_closed_loop`'s system (noise-free, ideal actuator,
    ``u = -gain x``), road first, then the car.

    Each track's road is the filter of eq. 24 run over one normal sequence (from the
    stationary state); the rear wheels' is the front's through the delay line; the car
    steps its exact discretisation under each wheel's road velocity, the sensors read
    before the force steps (under the force of the step before). Returns every output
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
    sensors = set(sensor_signals(car))
    plant = [k for k in loop.outputs if k in ss.outputs]
    rows = [ss.outputs.index(k) for k in plant]
    late = np.array([k in sensors for k in plant])
    Cy, Dy = ss.C[rows], ss.D[rows]
    drive = w @ Gw.T
    x = np.zeros(nx)
    warp = _warp(car)
    if warp is not None:
        # start with the road's warp in the tyres (the stationary state's, see body_closed_loop)
        x = warp * (warp @ ss.E @ wheels[0])
    out = np.empty((steps, len(loop.outputs)))
    before = np.zeros(nc)
    for k in range(total - 1):
        u = -K @ x
        if k >= warmup:
            out[k - warmup, :len(plant)] = Cy @ x + np.where(late, Dy @ before, Dy @ u)
        x = Phi @ x + Gu @ u + drive[k]
        before = u
    out[:, len(plant):] = wheels[warmup:warmup + steps]
    return dict(zip(loop.outputs, out.T))


def _wheel_roads(car, tracks: str, s: complex, tau: float) -> np.ndarray:
    """Each wheel's road height for a unit height ``e^{s t}`` under the front wheel of the
    left track (the half car's one track): the rear wheel of that track ``e^{-s tau}``,
    the other track flat (``"independent"``) or the same (``"identical"``)."""
    zr = np.zeros(len(car.corners), dtype=complex)
    for i, name in enumerate(car.corners):
        if name in ("f", "r") or name[1] == "l" or tracks == "identical":
            zr[i] = 1.0 if name[0] == "f" else np.exp(-s * tau)
    return zr


def _sinusoidal_tracks(tracks) -> str:
    name = _tracks(tracks)[0]
    if name == "coherent":
        raise SuspensionError("a coherent pair of tracks is random: it has spectra, not a "
                              "response to one road; give independent or identical",
                              argument="tracks")
    return name


def continuous_response(car: HalfCar | FullCar, speed: float, frequency_hz, *, gain=None,
                        tracks: str = "independent") -> dict[str, np.ndarray]:
    """The continuous car's response to a sinusoidal road under the front wheel of the
    left track (the half car's one track), per m of road height, keyed by output.

    The rear wheel of that track sees the same road ``e^{-j w (a + b) / V}`` later,
    exactly; the other track is flat (``"independent"``) or the same road
    (``"identical"``). ``u = -gain x`` acts continuously: the limit of
    :func:`frequency_response` as dt -> 0, and its check.
    """
    _check_car(car)
    tracks = _sinusoidal_tracks(tracks)
    speed = check_positive("speed", speed)
    ss = state_space(car)
    nx, nc = ss.A.shape[0], ss.B.shape[1]
    K = _gain(car, gain, nx, nc)
    A, C = ss.A - ss.B @ K, ss.C - ss.D @ K
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    tau = car.wheelbase / speed
    out = np.empty((len(ss.outputs), len(f)), dtype=complex)
    for k, fk in enumerate(f):
        s = 2j * np.pi * fk
        # w = s zr: the road velocity under each wheel
        x = np.linalg.solve(s * np.eye(nx) - A, ss.E @ (s * _wheel_roads(car, tracks, s, tau)))
        out[:, k] = C @ x
    return dict(zip(ss.outputs, out))


def _frequencies(frequency_hz, dt: float) -> np.ndarray:
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise SuspensionError(f"frequency_hz must be positive finite numbers; got "
                              f"{frequency_hz!r}", argument="frequency_hz")
    if np.any(f >= 0.5 / dt):
        raise SuspensionError(f"frequency_hz must be below the Nyquist frequency "
                              f"{0.5 / dt:g} Hz of dt = {dt!r}; got up to {f.max():g}",
                              argument="frequency_hz")
    return f


def frequency_response(car: HalfCar | FullCar, law: DiscreteLaw | None, speed: float,
                       frequency_hz, *, dt: float = 1e-3, tracks: str = "independent",
                       actuator: Actuator = IDEAL_ACTUATOR,
                       instant: Instant = "continuous") -> dict[str, np.ndarray]:
    """The sampled-data loop's response to a sinusoidal road under the front wheel of the
    left track (the half car's one track), per m of road height, keyed by output.

    The road ``zr(t) = e^{j w t}`` under that wheel is continuous, its rear wheel meets it
    ``tau = (a + b) / V`` later, ``e^{-j w tau}``, exactly (the input is a sinusoid: no
    delay line); the other track is flat (``"independent"``) or the same
    (``"identical"``); no noise. ``law`` runs as in :func:`body_closed_loop` (sampled,
    sensors read at kT-, its force held over the step, through ``actuator``'s lag if it
    has one); None is passive. As the quarter car's
    :func:`~suspensim.frequency.frequency_response`: the plant's state (with the lag's
    force) is ``p(t) = P_r e^{j w t} + p_u(t)``, ``P_r = (j w I - A)^{-1} E w_r`` its forced
    response to the wheels' road velocities ``w_r = j w zr`` and ``p_u`` moving under the
    held force alone; the loop (plant, law, force acting at kT-) is driven at the
    samples by ``(z I - Phi) P_r z^k``, ``z = e^{j w dt}``, so its state there is
    ``Xi = (z I - F)^{-1} S (z I - Phi) P_r``.

    ``instant="samples"``: the loop's outputs at the samples (just after the force steps;
    the measured signals just before, as the law reads them). ``"continuous"`` (the
    default): the fundamental of the continuous output, the mean over a step of
    ``e^{-j w t}`` times it (the loop's :class:`~suspensim.closedloop.Hold` from the
    state just after the sample; Yamamoto and Khargonekar, IEEE Trans. Autom. Control
    41(2), 1996): the continuous car's exactly for the passive car
    (:func:`continuous_response`), within O(dt) of the continuous law's for a law.

    Parameters
    ----------
    law : DiscreteLaw or None
        A whole car's law (:func:`~suspensim.bodysim.body_law`), None for passive.
    speed : float
        m/s: the wheelbase delay.
    frequency_hz : array_like
        Positive, below the Nyquist frequency of ``dt``.
    tracks : {"independent", "identical"}
    actuator : Actuator
        Ideal or a first-order lag.
    instant : {"continuous", "samples"}

    Examples
    --------
    >>> car = HalfCar()
    >>> r = frequency_response(car, None, 20.0, [1.0, 2.0])
    >>> c = continuous_response(car, 20.0, [1.0, 2.0])
    >>> bool(np.allclose(r["acc"], c["acc"], rtol=1e-9))
    True
    """
    _check_car(car)
    tracks = _sinusoidal_tracks(tracks)
    speed = check_positive("speed", speed)
    dt = check_time_step(dt)
    check_choice("instant", instant, INSTANTS)
    _check_options(None, actuator, False, car.model)
    ss = state_space(car)
    if law is not None:
        _check_law(car, law, dt, ss)
    f = _frequencies(frequency_hz, dt)
    nx, nw = ss.B.shape
    lag = actuator.bandwidth_hz is not None
    Phi, Gu, _ = _discretise(ss, dt, actuator.bandwidth_hz)
    npl = Phi.shape[0]
    nc = 0 if law is None else law.n_states
    # xi = [p (x, then the lag's force), c (the law's), the force of the step before
    # (ideal actuator)]: body_closed_loop's blocks without the road, in x itself (the
    # sinusoid's warp is in P_r, so the full car keeps all its states)
    ns = npl + nc + (0 if lag else nw)
    sc = slice(npl, npl + nc)
    sa = slice(nx, npl) if lag else slice(npl + nc, ns)
    X = np.eye(nx, ns)
    Pp = np.eye(npl, ns)
    Sa = np.zeros((nw, ns))
    Sa[:, sa] = np.eye(nw)
    # every sensor a corner can carry (the law reads some): the outputs of the continuous car
    measured = ("travel_measured", "acc_measured")
    sensors = tuple(k for k in ss.outputs if k.startswith(measured))
    Cm = np.array([ss.output(name)[0] for name in sensors])
    Dm = np.array([ss.output(name)[1] for name in sensors])
    Ys = Cm @ X + Dm @ Sa
    Ku = np.zeros((nw, ns))
    if law is not None:
        Mm = X if law.measures == "state" else Ys[[sensors.index(r) for r in law.reads]]
        Ku = law.Dc @ Mm
        Ku[:, sc] += law.Cc
    F = np.zeros((ns, ns))
    F[:npl] = Phi @ Pp + Gu @ Ku
    if not lag:
        F[sa] = Ku
    if nc:
        F[sc, sc] += law.Ac
        F[sc] += law.Bc @ Mm
    _require_steady(F, _warp(car) is not None, car.model)
    shown = [k for k in ss.outputs if not k.startswith(measured)]
    Co = np.array([ss.output(k)[0] for k in shown])
    Do = np.array([ss.output(k)[1] for k in shown])
    outputs = tuple(shown) + sensors
    ny = len(outputs)
    H = np.vstack([Co @ X + Do @ (Sa if lag else Ku), Ys])
    none = np.zeros((nw, ns))
    hold = _body_hold(ss.A[None], ss.B[None], ss.E[None], actuator, dt, Pp, Sa, none, Ku,
                      none, {"noise": slice(0, 0)}, ns, Co[None], Do[None], Cm[None],
                      Dm[None])
    M, P, C = hold.M[0], hold.P[0], hold.C[0][:ny]
    Ap, Ep = M[:npl, :npl], M[:npl, npl + 2 * nw:npl + 3 * nw]
    tau = car.wheelbase / speed
    out = np.empty((ny, f.size), dtype=complex)
    for i, fi in enumerate(f):
        jw = 2j * np.pi * fi
        z = np.exp(jw * dt)
        Pr = np.linalg.solve(jw * np.eye(npl) - Ap, Ep @ (jw * _wheel_roads(car, tracks, jw,
                                                                           tau)))
        inject = np.zeros(ns, dtype=complex)
        inject[:npl] = (z * np.eye(npl) - Phi) @ Pr
        Xi = np.linalg.solve(z * np.eye(ns) - F, inject)
        if instant == "samples":
            out[:, i] = H @ Xi
        else:
            s_r = np.zeros(hold.size, dtype=complex)
            s_r[:npl] = Pr
            out[:, i] = C @ (s_r + _mean_rotated(M, jw, dt) @ (P @ Xi - s_r))
    return dict(zip(outputs, out))


def _require_steady(F: np.ndarray, warp: bool, model: str) -> None:
    """Refuse a loop that does not settle to a steady response (argument ``law``).

    The full car's road warp is an eigenvalue 1 of ``F`` that no force moves (``l' F =
    l'`` on the plant's rows) and that a sinusoid never excites (``P_r`` carries it): it
    is left out."""
    rho = np.sort(np.abs(np.linalg.eigvals(F)))
    if warp:
        rho = np.delete(rho, np.argmin(np.abs(rho - 1.0)))
    if rho.size and not rho[-1] < 1.0:
        raise UnstableDesignError(
            f"the law does not stabilise the {model} car: closed-loop spectral radius "
            f"{rho[-1]:.6g} >= 1 (an unstable loop has no steady response to a sinusoidal "
            "road; change the design or the car)", argument="law")


def _mean_rotated(M: np.ndarray, jw: complex, dt: float) -> np.ndarray:
    """``(1/dt) int_0^dt e^{(M - j w I) t} dt``, from one matrix exponential."""
    m = M.shape[0]
    big = np.zeros((2 * m, 2 * m), dtype=complex)
    big[:m, :m] = M - jw * np.eye(m)
    big[:m, m:] = np.eye(m)
    with one_blas_thread():
        return scipy.linalg.expm(big * dt)[:m, m:] / dt
