"""The half and the full car in the compiled simulator: the law of a controller, sampled cars, the streams."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, as_completed
import dataclasses
from dataclasses import dataclass

import numba
import numpy as np

from ._blas import one_blas_thread
from ._checks import SuspensionError
from ._kernel import DETERMINISTIC, LANES, ZERO, run_lanes, run_narrow, seed_words, uniforms
from .actuator import IDEAL_ACTUATOR, Actuator
from .bodies import BodyMassRanges, FullCar, HalfCar
from .bodyloop import (block_stationary_covariance, body_closed_loop, body_closed_loops,
                       output_covariances, road_system, road_tracks, state_law,
                       stationary_covariance, stationary_rms)
from .closedloop import ClosedLoop, inter_sample_mean_square, require_stable
from .controllers.base import Controller
from .controllers.body_fs import body_finite_state, body_finite_state_design
from .controllers.body_lqr import DEFAULT_BODY_WEIGHTS, body_lqr_design
from .controllers.body_skyhook import body_skyhook_law, corner_skyhook_c_sky
from .controllers.fslqr import FSLQR
from .controllers.h2 import H2FSLQR
from .controllers.lqr import FullStateLQR
from .controllers.passive import Passive
from .controllers.skyhook import Skyhook
from .law import DiscreteLaw
from .roads import Bump, RandomRoad
from .sampling import MASS_STREAM, NOISE_STREAM, ROAD_STREAM, stationary_draws
from .sensors import NO_NOISE, SensorNoise
from .signals import Instant
from .vehicle import ParameterRanges, RelativeRanges

__all__ = ["BODY_CONTROLLERS", "BodyRun", "DelayLines", "body_law", "body_gain",
           "body_lqr_weights", "body_ranges", "body_cars", "compact_delay", "compacted",
           "kernel_matrices", "road_delay", "run_body", "exact_body_rms", "body_description"]

#: The controllers that run on a half or a full car: ``fslqr`` and ``h2`` are the
#: vehicle's finite-state law (:mod:`~suspensim.controllers.body_fs`), ``skyhook`` the
#: sky-hook at every corner (:mod:`~suspensim.controllers.body_skyhook`).
BODY_CONTROLLERS = ("passive", "lqr", "fslqr", "h2", "skyhook")

#: Chunks of up to this many cars run one car at a time (as ``simulation.NARROW``).
_NARROW = 4
#: A chunk's cars are built and run in blocks of at most this many: each car's dense loop
#: holds its wheelbase delay line (a few hundred states, 1 MB with its staged twin), and
#: a chunk of 256 of them spends a third of its building time touching new memory
#: (measured: 0.81 s against 0.51 s in blocks of 64 for 250 full cars).
_BLOCK = 64
#: Blocks built ahead of the kernel.
_AHEAD = 2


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


def _skyhook_c_sky(controller: Skyhook, car: HalfCar | FullCar):
    """A sky-hook's coefficient on ``car``: designed again for each corner when the
    controller was designed for a quarter car, its own ``c_sky`` when it was given."""
    if controller.design is None:
        return controller.c_sky
    return corner_skyhook_c_sky(car, weights=controller.design.weights,
                                leak_hz=controller.leak_hz, measures=controller.measures)


def body_law(controller: Controller, car: HalfCar | FullCar, dt: float) -> DiscreteLaw | None:
    """The law ``controller`` runs on the whole car ``car`` every ``dt`` s: the one
    dispatch from a controller to the whole car's law.

    - Passive: None.
    - Full-state LQR: the state law ``u = -K x`` of :func:`body_gain`
      (:func:`~suspensim.bodyloop.state_law`).
    - FSLQR and H2 (the names ``fslqr`` and ``h2``): the vehicle's finite-state law,
      designed on ``car`` (:func:`~suspensim.controllers.body_fs.body_finite_state`).
    - Sky-hook: at every corner (:func:`~suspensim.controllers.body_skyhook.body_skyhook_law`);
      a sky-hook designed for a quarter car (``Skyhook.designed``, what the name
      ``skyhook`` makes) is designed again for each corner of ``car`` with its weights
      (:func:`~suspensim.controllers.body_skyhook.corner_skyhook_c_sky`), a given
      ``c_sky`` is used at every corner as it is.

    Raises
    ------
    SuspensionError
        Any other controller (argument ``controller``): it does not run on a whole car.
    """
    if isinstance(controller, (Passive, FullStateLQR)):
        gain = body_gain(controller, car)
        return None if gain is None else state_law(car, gain, dt)
    if isinstance(controller, Skyhook):
        c_sky = _skyhook_c_sky(controller, car)
        return body_skyhook_law(car, c_sky, dt, leak_hz=controller.leak_hz,
                                measures=controller.measures)
    if isinstance(controller, FSLQR) and type(controller) in (FSLQR, H2FSLQR):
        return body_finite_state(controller, car, dt)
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
    ``readers`` (matrices whose last axis starts with the states: ``H``, a hold's ``P``
    over ``[xi; d]``) say which links are read: the taps. None when ``block`` holds no chain.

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
        read |= np.any(M[..., :ns].reshape(-1, ns) != 0.0, axis=0)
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
    """``F``, ``G``, ``H`` and further matrices over the states (or over ``[xi; d]``, a
    hold's ``P``: the inputs' columns stay) with the states ``delay`` keeps; a tap's row
    of ``F`` is zero (the kernel sets the tap from its chain)."""
    if delay is None:
        return (F, G, H) + columns
    k, ns = delay.keep, F.shape[1]
    Fc = F[:, k][:, :, k]
    Fc[:, delay.tap_state] = 0.0
    return (Fc, G[:, k], H[:, :, k]) + tuple(
        M[..., np.concatenate([k, np.arange(ns, M.shape[-1])])] for M in columns)


def road_delay(car: HalfCar | FullCar, road: RandomRoad | Bump, dt: float,
               tracks) -> DelayLines | None:
    """The wheelbase's delay lines (:func:`compact_delay`) found on the road's own
    system (:func:`~suspensim.bodyloop.road_system`): the links that the wheels' height
    or road velocity reads are the taps (all that a car's rows read of the road). In the
    road's numbering: ``keep`` and ``taps`` build the loop on these states alone
    (``body_closed_loops(..., road_states=)``), and :func:`kernel_matrices` moves them to
    the loop's. None when the road has no delay line."""
    Fr, Gr, Rw, _, sources = road_system(car, road, dt, tracks)
    return compact_delay(Fr[None], Gr[None], slice(sources, Fr.shape[0]), Rw[None],
                         (Rw @ Fr)[None])


def kernel_matrices(loop: ClosedLoop, road: DelayLines | None = None) -> tuple:
    """A block's loop (:func:`~suspensim.bodyloop.body_closed_loops`, a car per batch
    row) for the kernel, its delay lines as ring buffers.

    Returns ``(F, G, H, J, P, S, delay)`` (:func:`compact_delay`, :func:`compacted`),
    ``P`` the Hold's (over ``[xi; d]``, for the continuous-time RMS), ``S`` the staged
    quantities' rows (``ClosedLoop.stage``, in order: then ``G``, ``J`` and ``P`` have
    them as their last inputs; no rows for a loop that stages nothing). The chains and taps are
    found on every car of the block at once: the links that any car's ``F``, ``H``,
    Hold's ``P`` or ``S`` reads are kept. A loop built on the road's kept states alone
    (``road``, :func:`road_delay`) is already compact: its delay lines are ``road``'s,
    moved to the loop's numbering (``links`` too, which name no state of that loop: its
    start is at rest).
    """
    S = np.zeros((loop.F.shape[0], 0, loop.F.shape[1] + loop.G.shape[2])) \
        if loop.staged is None else loop.staged.stage
    run = loop if loop.staged is None else loop.staged
    if road is not None:
        r0 = run.states["road"].start
        delay = dataclasses.replace(road, keep=np.arange(run.n_states), heads=road.heads + r0,
                                    tap_state=road.tap_state + r0,
                                    links=tuple(links + r0 for links in road.links))
        return run.F, run.G, run.H, run.J, run.hold.P, S, delay
    delay = compact_delay(run.F, run.G, run.states["delay"], run.H, run.hold.P, S)
    F, G, H, P, S = compacted(delay, run.F, run.G, run.H, run.hold.P, S)
    return F, G, H, run.J, P, S, delay


@dataclass(eq=False)
class BodyRun:
    """What the compiled kernel did to a batch of whole cars.

    ``outputs`` names the columns of ``rms``, ``rms_samples`` and ``peak`` (n, ny) and
    the rows of ``signals`` (n, ny, T), the series and the peaks at the samples, ``rms``
    over all time (continuous) or at the samples as the run was asked; ``exact_rms`` (n,
    ny) each car's exact stationary RMS at the same instant, from the covariance its
    stationary start was drawn from (None for a start at rest); ``sum4`` (n,) the sum of
    the fourth powers of ``acc_weighted`` (for the vibration dose value; None without
    comfort); ``finite`` and ``spectral_radius`` per car.
    """

    outputs: tuple[str, ...]
    cars: list
    rms: np.ndarray
    rms_samples: np.ndarray
    peak: np.ndarray
    signals: np.ndarray | None
    finite: np.ndarray
    spectral_radius: np.ndarray
    exact_rms: np.ndarray | None = None
    sum4: np.ndarray | None = None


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


def _stationary(loops, cars, rho) -> np.ndarray:
    """Each car's stationary covariance, NaN for a car that has none; solved once per
    distinct car (every car, without mass ranges). A loop whose road block is trailing
    (no Wk filter after it) by :func:`block_stationary_covariance`, the road's part once
    per chunk (the same road for every car); any other by
    :func:`~suspensim.bodyloop.stationary_covariance`."""
    n = loops[0].n_states
    S = np.full((len(loops), n, n), np.nan)
    done, shared = {}, None
    with one_blas_thread():
        for b, (lp, car, r) in enumerate(zip(loops, cars, rho)):
            if r >= 1.0:
                continue
            if id(car) not in done:
                road = lp.states["road"]
                part = None
                if road.stop != n:
                    done[id(car)] = stationary_covariance(lp)
                else:
                    if shared is not None and np.array_equal(lp.F[0, road, road], shared[0]) \
                            and np.array_equal(lp.G[0, road], shared[1]):
                        part = shared[2]
                    done[id(car)], part = block_stationary_covariance(lp.F[0], lp.G[0], road,
                                                                      part)
                    if shared is None and part is not None:
                        shared = (lp.F[0, road, road], lp.G[0, road], part)
            S[b] = done[id(car)]
    return S


def _each(loop: ClosedLoop) -> list[ClosedLoop]:
    """The cars of a batched ``loop`` (:func:`~suspensim.bodyloop.body_closed_loops`), each
    a loop of its own (views, no copies)."""
    def car(b):
        one = slice(b, b + 1)
        hold = dataclasses.replace(loop.hold, M=loop.hold.M[one], P=loop.hold.P[one],
                                   C=loop.hold.C[one], clip_input=loop.hold.clip_input[one])
        return dataclasses.replace(loop, F=loop.F[one], G=loop.G[one], H=loop.H[one],
                                   J=loop.J[one], command=loop.command[one], hold=hold,
                                   staged=None)
    return [car(b) for b in range(loop.F.shape[0])]


def run_body(car: HalfCar | FullCar, law: DiscreteLaw | None, road: RandomRoad, *,
             tracks: str, dt: float, steps: int, warm: int, samples: int, seed: int, ranges,
             series: bool, stationary: bool, allow_unstable: bool, chunk_size: int,
             first_vehicle: int, name: str, progress: Callable[[int], None] | None = None,
             noise: SensorNoise = NO_NOISE, actuator: Actuator = IDEAL_ACTUATOR,
             comfort: bool = False, instant: Instant = "continuous") -> BodyRun:
    """Simulate ``samples`` cars about ``car`` under ``law`` (None: passive) on ``road``.

    Each car's loop is :func:`~suspensim.bodyloop.body_closed_loop` of its sampled
    masses (:func:`body_cars`) with the law designed on ``car``, the sensors' ``noise``,
    the ``actuator`` and, with ``comfort``, the Wk filter; its inputs come from its own
    streams: one unit normal per track from its road stream, track by track within a
    step, one per sensor from its noise stream (as the quarter car's two). A stationary
    start draws every state of the loop from its exact covariance with the car's start
    stream (:func:`~suspensim.sampling.stationary_draws`). ``instant="continuous"`` sums
    ``s_k s_k'`` of the loop's Hold in the kernel, so that ``rms`` is the exact mean of
    ``y(t)^2`` over the run (as the quarter car's, :func:`~suspensim.simulation.simulate`).
    The numbers depend on (seed, index) only: not on the chunk or the batch.
    """
    if not isinstance(road, (RandomRoad, Bump)):
        raise SuspensionError(f"a {car.model} car runs on a random road or a bump; got "
                              f"{type(road).__name__}", argument="road")
    continuous = instant == "continuous"
    road_sources, w = _road_inputs(car, road, dt, warm, steps)
    ranges = body_ranges(ranges)
    words = seed_words(seed)
    rms = rms_samples = peak = signals = exact = None
    sum4 = np.zeros(samples if comfort else 0)
    finite = np.ones(samples, dtype=bool)
    rho = np.empty(samples)
    cars = []
    streams = np.array([ROAD_STREAM, NOISE_STREAM], dtype=np.uint64)
    # from rest the loop is built on the road's states that the kernel keeps (its delay
    # lines run as ring buffers); a stationary start draws every state of the whole loop
    lines = None if stationary else road_delay(car, road, dt, tracks)
    kept = None if lines is None else (lines.keep, lines.tap_state)
    block = min(chunk_size, _BLOCK)
    starts = list(range(0, samples, block))

    def prepare(lo: int) -> dict:
        """Block ``lo``'s cars, loop, checks, start and kernel matrices."""
        hi = min(lo + block, samples)
        indices = range(first_vehicle + lo, first_vehicle + hi)
        chunk = body_cars(car, ranges, seed, indices)
        loop = body_closed_loops(chunk, road, dt=dt, law=law, noise=noise,
                                 actuator=actuator, comfort=comfort, tracks=tracks,
                                 road_states=kept)
        # the road block is triangular below the car (its poles phi and 0): the car's
        r = loop.spectral_radius()
        if not allow_unstable:
            require_stable(loop, name, r, simulating=True, first=first_vehicle + lo)
        x0, exact_rms = np.empty((0, 0)), None
        if stationary:
            loops = _each(loop)
            S = _stationary(loops, chunk, r)
            exact_rms = np.full((hi - lo, loop.H.shape[1]), np.nan)
            for b, (lp, rb) in enumerate(zip(loops, r)):
                if rb < 1.0:
                    cov = output_covariances(lp, S[b])[0 if continuous else 1][0]
                    exact_rms[b] = np.sqrt(np.clip(np.diagonal(cov), 0.0, None))
            x0 = stationary_draws(S, seed, indices, road=loop.states["road"])
        F, G, H, J, P, S, delay = kernel_matrices(loop, lines)
        ring = None if delay is None else delay.kernel_args(x0, hi - lo)
        if delay is not None and x0.shape[0]:
            x0 = x0[:, delay.keep]
        noisy, nd = loop.states["noise"], loop.G.shape[2]
        # the road's inputs (normals from slot 0, the road stream; or a bump's velocity),
        # then the sensors' normals from slot 1 (the noise stream)
        sources = np.zeros(nd, dtype=np.int64)
        if road_sources is not None:
            sources[:len(road_sources)] = road_sources
        sources[nd - (noisy.stop - noisy.start):] = 1
        # only the entries of sum s s' that some output reads (the same bits)
        pairs = loop.hold.pairs() if continuous else None
        # the kernel's arrays contiguous, as the quarter car's: views of the loop's blocks
        # (and a stationary start's transposed draws) are other argument types, each a
        # compile of the kernel of its own (30-40 s)
        F, G, H, J, P, S, x0 = (np.ascontiguousarray(M) for M in (F, G, H, J, P, S, x0))
        return dict(hi=hi, chunk=chunk, hold=loop.hold, outputs=loop.outputs, rho=r,
                    exact=exact_rms, x0=x0, ring=ring, sources=sources, pairs=pairs,
                    matrices=(F, G, H, J), P=P, S=S)

    def finish(lo: int, job: dict, sq: np.ndarray, outer: np.ndarray, a: int = 0,
               b: int | None = None) -> None:
        """The RMS of cars ``a .. b`` of block ``lo`` (all of them by default) from the
        kernel's sums."""
        b = job["hi"] - lo if b is None else b
        cut = slice(lo + a, lo + b)
        rms_samples[cut] = np.sqrt(sq[a:b] / steps)
        if continuous:
            hold = job["hold"] if (a, b) == (0, job["hi"] - lo) else job["hold"].cars(a, b)
            with np.errstate(invalid="ignore"):
                mean_square = inter_sample_mean_square(hold, outer[a:b], job["pairs"]) / steps
            # a diverged car's sums are not numbers either way
            rms[cut] = np.where(finite[cut, None], np.sqrt(np.clip(mean_square, 0.0, None)),
                                rms_samples[cut])
        else:
            rms[cut] = rms_samples[cut]

    def run_cars(job: dict, lo: int, a: int, b: int, out: np.ndarray, sq: np.ndarray,
                 outer: np.ndarray) -> None:
        """The kernel on cars ``a .. b`` of block ``lo`` (views of its arrays: the same
        argument types as the whole block's, so the same compiled kernel)."""
        F, G, H, J = (M[a:b] for M in job["matrices"])
        x0 = job["x0"][a:b] if job["x0"].shape[0] else job["x0"]
        ring = job["ring"]
        if ring is not None:
            ring = ring[:4] + (ring[4][a:b],)
        fourth = job["outputs"].index("acc_weighted") if comfort else -1
        kernel = run_narrow if b - a <= _NARROW else run_lanes
        kernel(F, G, H, J, words, first_vehicle + lo + a, streams, job["sources"], True,
               -1, 0.0, 0.0, x0, w, warm, steps, np.inf, np.zeros((0, 1, 1)),
               np.zeros((0, 1, 1)), np.zeros((0, 1, 1)), -1, fourth, job["P"][a:b],
               job["hold"].clip_input[a:b], out[a:b] if out.shape[0] else out, sq[a:b],
               peak[lo + a:lo + b], sum4[lo + a:lo + b] if comfort else sum4,
               outer[a:b], finite[lo + a:lo + b], delay=ring, stage=job["S"][a:b],
               pairs=job["pairs"])

    # every car's linear algebra on one BLAS thread: beside the kernel's threads a
    # threaded OpenBLAS made a full car's stationary start 4 times slower on 2 cores
    # (eigh, the output covariances), and the loops' building with it. The blocks are
    # built, and their RMS computed, on a thread of their own (two blocks ahead), and
    # each block's groups of cars run on a pool of kernel threads, one group each (one
    # Numba thread per pool thread): a thread that is done takes the next group, where
    # the kernel's own threads waited at the end of every block for the slower of them
    # (the one that shared its core with the Python).
    kernels, grouped = _kernel_pool()
    with one_blas_thread(), ThreadPoolExecutor(max_workers=1) as pool, kernels:
        ahead = [pool.submit(prepare, lo) for lo in starts[:_AHEAD]]
        running, done = [], []
        for i, lo in enumerate(starts):
            job = ahead.pop(0).result()
            if i + _AHEAD < len(starts):
                ahead.append(pool.submit(prepare, starts[i + _AHEAD]))
            hi, outputs = job["hi"], job["outputs"]
            n_out = len(outputs)
            if rms is None:
                rms, rms_samples, peak = (np.empty((samples, n_out)) for _ in range(3))
                signals = np.empty((samples, n_out, steps)) if series else None
                exact = np.full((samples, n_out), np.nan) if stationary else None
            cars += job["chunk"]
            rho[lo:hi] = job["rho"]
            if stationary:
                exact[lo:hi] = job["exact"]
            out = signals[lo:hi] if series else np.empty((0, 0, 0))
            sq = np.empty((hi - lo, n_out))
            outer = np.empty((hi - lo, job["pairs"].shape[1] if continuous else 0))
            width = LANES if grouped and hi - lo > _NARROW else hi - lo
            groups = {kernels.submit(run_cars, job, lo, a, min(a + width, hi - lo), out, sq,
                                     outer): (a, min(a + width, hi - lo))
                      for a in range(0, hi - lo, width)}
            running.append((lo, job, groups, sq, outer))
            # the block before is done (its groups were queued first): its RMS; the last
            # block's group by group, each as soon as its cars are, so that the first
            # one's runs beside the kernel of the last (otherwise the run's last
            # milliseconds, on one core)
            while running and (len(running) > 1 or i + 1 == len(starts)):
                lo0, job0, groups0, sq0, outer0 = running.pop(0)
                if running or i + 1 < len(starts) or len(groups0) == 1:
                    for g in groups0:
                        g.result()
                    done.append(pool.submit(finish, lo0, job0, sq0, outer0))
                else:
                    for g in as_completed(groups0):
                        g.result()
                        done.append(pool.submit(finish, lo0, job0, sq0, outer0, *groups0[g]))
                if progress is not None:
                    progress(job0["hi"] - lo0)
        for f in done:
            f.result()
    return BodyRun(outputs, cars, rms, rms_samples, peak, signals, finite, rho, exact,
                   sum4 if comfort else None)


def _kernel_pool() -> tuple[ThreadPoolExecutor, bool]:
    """The threads that run a block's kernel, and whether each takes one group of cars.

    One pool thread per Numba thread of the caller, each running its groups on one Numba
    thread of its own, where Numba's threading layer allows kernels launched from several
    threads at once (OpenMP, TBB); with its ``workqueue`` layer (which does not) one pool
    thread runs each block whole, over the caller's number of Numba threads (as before
    2026-12-25). Either way the run uses the threads the caller's
    ``numba.set_num_threads`` allows, which is a setting per thread.
    """
    threads = numba.get_num_threads()  # starts Numba's threading layer if it is not yet
    if threads == 1 or numba.threading_layer() == "workqueue":
        return ThreadPoolExecutor(max_workers=1, initializer=numba.set_num_threads,
                                  initargs=(threads,)), False
    return ThreadPoolExecutor(max_workers=threads, initializer=numba.set_num_threads,
                              initargs=(1,)), True


def exact_body_rms(cars, law: DiscreteLaw | None, road: RandomRoad, *, dt: float,
                   tracks: str, noise: SensorNoise = NO_NOISE,
                   actuator: Actuator = IDEAL_ACTUATOR, comfort: bool = False,
                   instant: Instant = "continuous") -> dict[str, float]:
    """Mean over ``cars`` of each output's exact stationary RMS at ``instant``
    (:func:`~suspensim.bodyloop.stationary_rms`), ``law`` (None: passive) on each (a
    random road: a bump has no stationary state)."""
    if not isinstance(road, RandomRoad):
        raise SuspensionError(f"the exact stationary RMS needs a random road; got "
                              f"{type(road).__name__}", argument="road")
    each = [stationary_rms(body_closed_loop(c, road, dt=dt, law=law, noise=noise,
                                            actuator=actuator, comfort=comfort,
                                            tracks=tracks), instant)
            for c in cars]
    return {k: float(np.mean([e[k] for e in each])) for k in each[0]}


def body_description(controller: Controller, car: HalfCar | FullCar, dt: float) -> dict:
    """What the law ``controller`` runs on the whole car ``car`` is (:func:`body_law`'s).

    - Passive: ``controller`` only.
    - Full-state LQR: ``method`` "lqr", ``measures`` "state", ``weights`` by output name
      (the controller's at every corner, :func:`body_lqr_weights`).
    - FSLQR and H2: the design's (:func:`~suspensim.controllers.body_fs.body_finite_state_design`)
      ``method``, ``weights`` (the judged cost, by output name), ``measures``
      "sensors" and ``reads`` (the sensor set), ``gains`` by force and travel or body
      motion, ``cost``, ``lqr_cost``, ``passive_cost`` (``E[y' W y]`` at the samples on
      the design loop), ``cost_vs_lqr`` and ``cost_vs_passive`` (ratios),
      ``spectral_radius`` and ``damping`` of the design loop and ``design_loop`` (its
      road class, speed, dt, tracks); FSLQR adds ``objective``, ``lqr_weights`` (the
      free weights found), ``missed_share`` and ``epsilon``.
    - Sky-hook: ``c_sky`` by corner (N s/m), ``leak_hz``, ``measures``.

    Raises
    ------
    SuspensionError
        A controller that does not run on a whole car (argument ``controller``).
    """
    out = {"controller": getattr(controller, "name", type(controller).__name__)}
    if isinstance(controller, Passive):
        return out
    if isinstance(controller, FullStateLQR):
        weights = body_lqr_design(car, body_lqr_weights(controller.design.weights)).weights
        return {**out, "method": "lqr", "measures": "state",
                "weights": {k: float(v) for k, v in weights.items()}}
    if isinstance(controller, Skyhook):
        c_sky = _skyhook_c_sky(controller, car)
        c_sky = np.broadcast_to(np.asarray(c_sky, dtype=float), (len(car.corners),))
        return {**out, "c_sky": dict(zip(car.corners, map(float, c_sky))),
                "leak_hz": float(controller.leak_hz), "measures": controller.measures}
    if isinstance(controller, FSLQR) and type(controller) in (FSLQR, H2FSLQR):
        design = body_finite_state_design(controller, car, dt)
        out.update(method=design.method, measures="sensors",
                   reads=list(design.law(dt).reads),
                   weights={k: float(v) for k, v in design.weights.items()})
        if design.method == "fslqr":
            d = design.details
            out.update(objective=d["objective"], lqr_weights=dict(d["lqr_weights"]),
                       missed_share=float(d["missed_share"]), epsilon=d.get("epsilon"))
        out.update(gains=design.named_gains(), cost=design.cost, lqr_cost=design.lqr_cost,
                   passive_cost=design.passive_cost, cost_vs_lqr=design.relative_cost,
                   cost_vs_passive=design.cost / design.passive_cost,
                   spectral_radius=design.spectral_radius, damping=design.damping,
                   design_loop={"road_class": design.road.road_class,
                                "speed_kmh": design.road.speed_kmh, "dt": design.dt,
                                "tracks": design.tracks})
        return out
    raise SuspensionError(f"controller {out['controller']!r} does not run on a {car.model} "
                          f"car yet; give one of {', '.join(BODY_CONTROLLERS)}",
                          argument="controller")
