"""The half and the full car in the compiled simulator: sampled cars, one road normal per track."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ._blas import one_blas_thread
from ._checks import SuspensionError
from ._kernel import DETERMINISTIC, ZERO, run_lanes, run_narrow, seed_words, uniforms
from .bodies import BodyMassRanges, FullCar, HalfCar
from .bodyloop import body_closed_loop, road_tracks, stationary_rms
from .closedloop import require_stable
from .controllers.base import Controller
from .controllers.body_lqr import DEFAULT_BODY_WEIGHTS, body_lqr_design
from .controllers.lqr import FullStateLQR
from .controllers.passive import Passive
from .roads import Bump, RandomRoad
from .sampling import MASS_STREAM, ROAD_STREAM, stationary_draws
from .vehicle import ParameterRanges, RelativeRanges

__all__ = ["BODY_CONTROLLERS", "BodyRun", "DelayLines", "body_gain", "body_lqr_weights",
           "body_ranges", "body_cars", "compact_delay", "compacted", "run_body",
           "exact_body_rms"]

#: The controllers that run on a half or a full car so far.
BODY_CONTROLLERS = ("passive", "lqr")

#: Chunks of up to this many cars run one car at a time (as ``simulation.NARROW``).
_NARROW = 4


def body_lqr_weights(weights) -> dict[str, float]:
    """The whole car's LQR weights from the quarter car's ``(q1, q2, q3, q4)``: SWSc, DTLc
    and the body's acceleration at every corner, and every force; ``q4 = 0`` (Table 2's)
    becomes :data:`~suspensim.controllers.body_lqr.DEFAULT_BODY_WEIGHTS`'s force weight,
    without which a full car's ``R`` is singular."""
    q1, q2, q3, q4 = (float(v) for v in weights)
    return {"swsc": q1, "dtlc": q2, "acc_corners": q3,
            "force": q4 if q4 > 0 else DEFAULT_BODY_WEIGHTS["force"]}


def body_gain(controller: Controller, car: HalfCar | FullCar) -> np.ndarray | None:
    """The state feedback ``u = -gain x`` of ``controller`` on the whole car ``car``.

    Passive: None. Full-state LQR: :func:`~suspensim.controllers.body_lqr.body_lqr_design`
    on ``car`` with the controller's weights at every corner (:func:`body_lqr_weights`).

    Raises
    ------
    SuspensionError
        Any other controller (argument ``controller``): it does not run on a whole car yet.
    """
    if isinstance(controller, Passive):
        return None
    if isinstance(controller, FullStateLQR):
        return body_lqr_design(car, body_lqr_weights(controller.design.weights)).gain
    name = getattr(controller, "name", type(controller).__name__)
    raise SuspensionError(f"controller {name!r} does not run on a {car.model} car yet; "
                          f"give one of {', '.join(BODY_CONTROLLERS)}", argument="controller")


def body_ranges(ranges) -> BodyMassRanges | None:
    """The whole car's mass uncertainty from the ranges a simulation takes.

    Relative ranges (the default, Table 1's spread) keep their spread; explicit ranges in
    kg are a quarter car's and are refused.
    """
    if ranges is None or isinstance(ranges, BodyMassRanges):
        return ranges
    if isinstance(ranges, RelativeRanges):
        return BodyMassRanges(ms_spread=ranges.like.spread["ms"],
                              mu_spread=ranges.like.spread["mu"])
    if isinstance(ranges, ParameterRanges):
        raise SuspensionError("ranges in kg are a quarter car's; a half or full car takes "
                              "BodyMassRanges (relative spreads of ms and mu) or None",
                              argument="ranges")
    raise SuspensionError(f"ranges must be BodyMassRanges, RelativeRanges or None; got "
                          f"{ranges!r}", argument="ranges")


def body_cars(car: HalfCar | FullCar, ranges: BodyMassRanges | None, seed: int,
              indices) -> list:
    """The cars ``indices`` of a seeded Monte Carlo: ms (with the inertias) and every mu
    from the two uniforms of each car's mass stream, as the quarter car's."""
    idx = np.asarray(indices, dtype=np.uint64).reshape(-1)
    if ranges is None:
        return [car] * len(idx)
    return ranges.cars(car, uniforms(seed_words(seed), idx, MASS_STREAM, 2))


@dataclass(frozen=True, eq=False)
class DelayLines:
    """A loop's chains of shift states run as ring buffers in the kernel.

    ``keep`` are the loop's states that the kernel still holds (in order): every state
    but the links of a chain that no row reads; the links some row reads are the taps,
    set each step from their chain's history (:func:`~suspensim._kernel._taps`).
    """

    keep: np.ndarray
    heads: np.ndarray
    tap_state: np.ndarray
    tap_chain: np.ndarray
    tap_lag: np.ndarray
    links: tuple
    size: int

    def kernel_args(self, x0: np.ndarray, n: int) -> tuple:
        """The kernel's ``delay`` for ``n`` cars starting at ``x0`` (n, states of the
        loop; no rows: at rest): each chain's head before step 0, ``c_0[-j] = c_j[0]``."""
        ring0 = np.zeros((n, len(self.links), self.size))
        if x0.shape[0]:
            for t, links in enumerate(self.links):
                lags = np.arange(1, len(links) + 1)
                ring0[:, t, (-lags) % self.size] = x0[:, links]
        return self.heads, self.tap_state, self.tap_chain, self.tap_lag, ring0


def compact_delay(F: np.ndarray, G: np.ndarray, block: slice, *readers) -> DelayLines | None:
    """The chains of shift states of the loop ``F``, ``G`` (n, ns, ns), (n, ns, nd) in
    ``block`` (the loop's ``"delay"`` states), for the kernel to run as ring buffers.

    A link is a state whose row of ``[F G]`` is one 1 at an earlier state for every car
    (``c_j[k+1] = c_{j-1}[k]``); following them from a state that is no link (the head,
    the front road of a track) gives a chain. Rows of ``F`` outside the chains and the
    ``readers`` (matrices whose last axis is the state: ``H``, a hold's ``P``) say which
    links are read: the taps. None when ``block`` holds no chain.

    The delay line of the wheelbase is ``steps + 1`` states per track, each one multiply
    and one store per step in the dense loop, of which two or three are read: as ring
    buffers the full car's loop at 100 km/h and 1 ms drops from 212 states to 20.
    """
    ns = F.shape[1]
    used = np.any(F != 0.0, axis=0)
    fed = np.any(G != 0.0, axis=(0, 2))
    pred = {}
    for i in range(ns)[block]:
        cols = np.flatnonzero(used[i])
        if (len(cols) == 1 and not fed[i] and cols[0] < i
                and np.all(F[:, i, cols[0]] == 1.0)):
            pred[int(i)] = int(cols[0])
    if not pred:
        return None
    succ = {p: i for i, p in pred.items()}
    chains = []
    for head in sorted(set(succ) - set(pred)):
        links, at = [], head
        while at in succ:
            at = succ[at]
            links.append(at)
        chains.append((head, np.array(links)))
    linked = np.zeros(ns, dtype=bool)
    linked[list(pred)] = True
    read = np.any(used[~linked], axis=0)
    for M in readers:
        read |= np.any(M.reshape(-1, ns) != 0.0, axis=0)
    keep = np.flatnonzero(~linked | read)
    where = np.full(ns, -1)
    where[keep] = np.arange(len(keep))
    taps = [(t, lag + 1, int(link)) for t, (_, links) in enumerate(chains)
            for lag, link in enumerate(links) if read[link]]
    longest = max(len(links) for _, links in chains)
    return DelayLines(
        keep=keep, heads=np.array([where[h] for h, _ in chains], dtype=np.int64),
        tap_state=np.array([where[s] for *_, s in taps], dtype=np.int64),
        tap_chain=np.array([t for t, *_ in taps], dtype=np.int64),
        tap_lag=np.array([lag for _, lag, _ in taps], dtype=np.int64),
        links=tuple(links for _, links in chains),
        size=1 << int(longest).bit_length())


def compacted(delay: DelayLines | None, F, G, H, *columns):
    """``F``, ``G``, ``H`` and further state-column matrices with the states ``delay``
    keeps; a tap's row of ``F`` is zero (the kernel sets the tap from its chain)."""
    if delay is None:
        return (F, G, H) + columns
    k = delay.keep
    Fc = F[:, k][:, :, k]
    Fc[:, delay.tap_state] = 0.0
    return (Fc, G[:, k], H[:, :, k]) + tuple(M[..., k] for M in columns)


@dataclass(eq=False)
class BodyRun:
    """What the compiled kernel did to a batch of whole cars.

    ``outputs`` names the columns of ``rms`` and ``peak`` (n, ny) and the rows of
    ``signals`` (n, ny, T), at the samples; ``finite`` and ``spectral_radius`` per car.
    """

    outputs: tuple[str, ...]
    cars: list
    rms: np.ndarray
    peak: np.ndarray
    signals: np.ndarray | None
    finite: np.ndarray
    spectral_radius: np.ndarray


def _road_inputs(car, road, dt: float, warm: int, steps: int):
    """The kernel's ``sources`` and ``w`` for the whole car's road inputs: on a random
    road one normal per input from the road stream; on a bump its velocity ``w[k]``
    under the tracks it lies under (:func:`~suspensim.bodyloop.road_tracks`), zero
    under the others, from ``warm`` steps before the recording."""
    if isinstance(road, RandomRoad):
        return None, np.zeros(0)
    on = road_tracks(car, road)
    sources = np.where(on, DETERMINISTIC, ZERO).astype(np.int64)
    return sources, road.velocity_input(dt, warm + steps, start=-warm * dt)


def run_body(car: HalfCar | FullCar, gain, road: RandomRoad, *, tracks: str, dt: float,
             steps: int, warm: int, samples: int, seed: int, ranges, series: bool,
             stationary: bool, allow_unstable: bool, chunk_size: int, first_vehicle: int,
             name: str, progress: Callable[[int], None] | None = None) -> BodyRun:
    """Simulate ``samples`` cars about ``car`` under ``u = -gain x`` on ``road``.

    Each car's loop is :func:`~suspensim.bodyloop.body_closed_loop` of its sampled
    masses (:func:`body_cars`); its inputs, one unit normal per track, come from its road
    stream, track by track within a step; a stationary start draws every state of the
    loop from its exact covariance with the car's start stream
    (:func:`~suspensim.sampling.stationary_draws`). The numbers depend on (seed, index)
    only: not on the chunk or the batch.
    """
    if not isinstance(road, (RandomRoad, Bump)):
        raise SuspensionError(f"a {car.model} car runs on a random road or a bump; got "
                              f"{type(road).__name__}", argument="road")
    sources, w = _road_inputs(car, road, dt, warm, steps)
    ranges = body_ranges(ranges)
    words = seed_words(seed)
    rms = peak = signals = None
    finite = np.ones(samples, dtype=bool)
    rho = np.empty(samples)
    cars = []
    for lo in range(0, samples, chunk_size):
        hi = min(lo + chunk_size, samples)
        indices = range(first_vehicle + lo, first_vehicle + hi)
        chunk = body_cars(car, ranges, seed, indices)
        cars += chunk
        loops = [body_closed_loop(c, road, dt=dt, gain=gain, tracks=tracks) for c in chunk]
        F, G, H, J = (np.concatenate([getattr(lp, m) for lp in loops])
                      for m in ("F", "G", "H", "J"))
        outputs, n_out = loops[0].outputs, H.shape[1]
        if rms is None:
            rms, peak = np.empty((samples, n_out)), np.empty((samples, n_out))
            signals = np.empty((samples, n_out, steps)) if series else None
        with one_blas_thread():
            # the road block is triangular below the car (its poles phi and 0): the car's
            rho[lo:hi] = [lp.spectral_radius()[0] for lp in loops]
        if not allow_unstable:
            for lp, r in zip(loops, rho[lo:hi]):
                require_stable(lp, name, np.array([r]), simulating=True)
        x0 = np.empty((0, 0))
        if stationary:
            S = np.full(F.shape, np.nan)
            with one_blas_thread():
                for b, r in enumerate(rho[lo:hi]):
                    if r < 1.0:
                        S[b] = scipy.linalg.solve_discrete_lyapunov(F[b], G[b] @ G[b].T)
            x0 = stationary_draws(S, seed, indices)
        nd = G.shape[2]
        if sources is None:
            sources = np.zeros(nd, dtype=np.int64)
        out = signals[lo:hi] if series else np.empty((0, 0, 0))
        sq = np.empty((hi - lo, n_out))
        delay = compact_delay(F, G, loops[0].states["delay"], H)
        F, G, H = compacted(delay, F, G, H)
        ring = None if delay is None else delay.kernel_args(x0, hi - lo)
        if delay is not None and x0.shape[0]:
            x0 = x0[:, delay.keep]
        kernel = run_narrow if hi - lo <= _NARROW else run_lanes
        kernel(F, G, H, J, words, first_vehicle + lo, np.array([ROAD_STREAM], dtype=np.uint64),
               sources, True, -1, 0.0, 0.0, x0, w, warm,
               steps, np.inf, np.zeros((0, 1, 1)), np.zeros((0, 1, 1)), np.zeros((0, 1, 1)),
               -1, -1, np.zeros((hi - lo, 0, F.shape[1] + nd)), np.zeros((hi - lo, 0, 1)),
               out, sq, peak[lo:hi], np.zeros(0), np.empty((hi - lo, 0)), finite[lo:hi],
               delay=ring)
        rms[lo:hi] = np.sqrt(sq / steps)
        if progress is not None:
            progress(hi - lo)
    return BodyRun(outputs, cars, rms, peak, signals, finite, rho)


def exact_body_rms(cars, gain, road: RandomRoad, *, dt: float, tracks: str
                   ) -> dict[str, float]:
    """Mean over ``cars`` of each output's exact stationary RMS at the samples (a random
    road: a bump has no stationary state)."""
    if not isinstance(road, RandomRoad):
        raise SuspensionError(f"the exact stationary RMS needs a random road; got "
                              f"{type(road).__name__}", argument="road")
    each = [stationary_rms(body_closed_loop(c, road, dt=dt, gain=gain, tracks=tracks))
            for c in cars]
    return {k: float(np.mean([e[k] for e in each])) for k in each[0]}
