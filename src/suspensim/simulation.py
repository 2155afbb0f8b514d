"""Batched closed-loop simulation: many cars, one call, reproducible for a seed."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ._checks import (
    SuspensionError,
    check_choice,
    check_int,
    check_nonnegative,
    check_positive,
    check_time_step,
    optional_import,
)
from ._kernel import DETERMINISTIC, ZERO, _pairs, run_lanes, run_narrow, seed_words
from ._nonlinear import N_EVENTS, run_nonlinear
from .actuator import IDEAL_ACTUATOR, Actuator
from .bodies import FullCar, HalfCar
from .bodyloop import check_tracks
from .bodysim import body_law, body_ranges, run_body
from .closedloop import (
    closed_loop,
    discretise_plant,
    inter_sample_mean_square,
    require_stable,
    vehicle_spectral_radius,
)
from .comfort import WK_MAX_DT, Comfort, comfort_category
from .controllers.base import Controller
from .controllers.passive import Passive
from .dampers import BumpStops, SemiActiveDamper
from .nonlinear import force_columns
from .roads import Profile, RandomRoad
from .sampling import NOISE_STREAM, ROAD_STREAM, sample_batch, stationary_states
from .sensors import DEFAULT_NOISE, SensorNoise
from .signals import (
    COMFORT_OUTPUTS,
    CORNERS,
    DAMPER_OUTPUTS,
    INSTANTS,
    LIMIT_EVENTS,
    OUTPUTS,
    Instant,
    Status,
    model_outputs,
)
from .vehicle import (
    DEFAULT_RANGES,
    PAPER_VEHICLE,
    ParameterRanges,
    QuarterCar,
    RelativeRanges,
    resolve_ranges,
)

__all__ = ["SimulationResult", "simulate", "compare", "result_bytes", "Start", "STARTS"]

Record = Literal["series", "stats"]
#: Where each car starts: in the stationary state of its closed loop on a random road
#: (no warm-up bias), or at rest.
Start = Literal["stationary", "rest"]
STARTS = ("stationary", "rest")

#: Chunks of up to this many cars run one car at a time (``_kernel.run_narrow``): below
#: it, padding to eight lanes and waking the thread pool cost more than they give.
NARROW = 4
_NO_SERIES = np.empty((0, 0, 0))
_NO_START = np.empty((0, 0))
_NO_LIMIT = (np.inf, np.zeros((0, 1, 1)), np.zeros((0, 1, 1)), np.zeros((0, 1, 1)), -1)


@dataclass(eq=False)
class SimulationResult:
    """What one controller did to a batch of cars.

    Attributes
    ----------
    controller : str
        The controller's name.
    time : ndarray, shape (T,)
        Sample times of the recorded window, s.
    ms, mu : ndarray, shape (n,)
        The masses of each car.
    rms, peak : dict of str to ndarray, shape (n,)
        RMS and peak |value| of each output in :data:`~suspensim.signals.OUTPUTS`, per car, and of the
        Wk-weighted acceleration "acc_weighted" when simulated with ``comfort=True``.
        The RMS is taken at ``instant``; the peak at the samples.
    signals : dict of str to ndarray, shape (n, T), or None
        The time series at the samples (just after each force step), when
        ``record="series"``.
    status : ndarray of str, shape (n,)
        ``"ok"`` or ``"diverged"`` (a non-finite value, or an RMS or peak that is not
        finite: a sum of squares that overflows), per car; the same in both record modes.
    spectral_radius : ndarray, shape (n,)
        Of each car's discrete closed loop (< 1 is stable).
    vdv : ndarray, shape (n,), or None
        Vibration dose value of each car, m/s^1.75, when simulated with ``comfort=True``.
    limits : dict of str to ndarray, shape (n,), or None
        With bump stops or tyre lift-off, per car :data:`~suspensim.signals.LIMIT_EVENTS`
        over the recorded window: ``bump_stop_hits`` (engagements of either stop),
        ``peak_stop_force`` (N), ``lift_off_fraction`` (share of the samples with the
        wheel off the ground) and ``longest_flight`` (s).
    exact_rms : dict of str to ndarray, shape (n,), or None
        Each car's exact stationary RMS of every output at ``instant``, from the
        stationary covariance its start was drawn from (the doubling of
        :meth:`~suspensim.closedloop.ClosedLoop.stationary_covariance`; the Kronecker
        solve of :func:`~suspensim.analysis.stationary_stats` agrees to about 1e-9); NaN
        for a car without one. None unless the road is random and the loop linear (no
        force limit).
    """

    controller: str
    time: np.ndarray
    ms: np.ndarray
    mu: np.ndarray
    rms: dict[str, np.ndarray]
    peak: dict[str, np.ndarray]
    signals: dict[str, np.ndarray] | None
    status: np.ndarray
    spectral_radius: np.ndarray
    seed: int
    first_vehicle: int = 0
    settings: dict = field(default_factory=dict)
    vdv: np.ndarray | None = None
    instant: str = "continuous"
    rms_samples: dict[str, np.ndarray] | None = None
    limits: dict[str, np.ndarray] | None = None
    exact_rms: dict[str, np.ndarray] | None = None

    @property
    def samples(self) -> int:
        return self.ms.shape[0]

    @property
    def ok(self) -> np.ndarray:
        return self.status == Status.OK

    def mean_rms(self) -> dict[str, float]:
        """Mean over the cars that did not diverge of each output's RMS."""
        return {k: float(np.mean(v[self.ok])) if self.ok.any() else math.nan
                for k, v in self.rms.items()}

    def mean_peak(self) -> dict[str, float]:
        return {k: float(np.mean(v[self.ok])) if self.ok.any() else math.nan
                for k, v in self.peak.items()}

    def comfort(self) -> Comfort:
        """ISO 2631-1 aw, VDV, crest factor and Annex C categories of each car.

        Streamed during the simulation (``comfort=True``); the Wk filter starts with the
        car (stationary, or at rest at the first step, warm-up included), so with
        ``start="rest"`` and ``warmup=0`` these are
        :func:`~suspensim.comfort.comfort_of_signal` of the recorded "acc" series.

        Raises
        ------
        SuspensionError
            If the result was simulated with ``comfort=False``.
        """
        if self.vdv is None:
            raise SuspensionError("this result has no comfort measures; simulate with "
                                  "comfort=True")
        aw, top = self.rms["acc_weighted"], self.peak["acc_weighted"]
        with np.errstate(divide="ignore", invalid="ignore"):
            crest = np.where(aw > 0, top / aw, 0.0)
        # a diverged car has no category: its aw is not a number
        cats = tuple(comfort_category(a) if ok else () for a, ok in zip(aw, self.ok))
        return Comfort(aw, self.vdv, crest, cats)

    def to_pandas(self):
        """Tidy table, one row per car and time step (needs pandas)."""
        pd = optional_import("pandas", "data", "to_pandas")
        if self.signals is None:
            raise SuspensionError("this result kept statistics only; simulate with "
                                  "record='series' for time series")
        n, T = self.samples, self.time.shape[0]
        data = {"vehicle": np.repeat(np.arange(n) + self.first_vehicle, T),
                "time": np.tile(self.time, n)}
        for k in self._table_columns():
            data[k] = self.signals[k].ravel()
        return pd.DataFrame(data)

    def _table_columns(self) -> tuple[str, ...]:
        """The outputs a table of the series holds, in the loop's order: every output, a
        damper's included, a whole car's at every corner (``swsc_fl``, ..., ``acc``,
        ``pitch_acc``, ``roll_acc``, ..., ``road_height_rr``). Not the Wk-weighted
        ``acc_weighted``, the comfort filter's output: the columns do not depend on
        ``comfort``."""
        return tuple(k for k in self.signals if k != "acc_weighted")

    def to_csv(self, path) -> None:
        """Write the time series as CSV: vehicle, time, then every output
        (:meth:`_table_columns`: a whole car's by signal name)."""
        if self.signals is None:
            raise SuspensionError("this result kept statistics only; simulate with "
                                  "record='series' to write time series")
        n, T = self.samples, self.time.shape[0]
        columns = self._table_columns()
        cols = [np.repeat(np.arange(n) + self.first_vehicle, T).astype(float),
                np.tile(self.time, n)] + [self.signals[k].ravel() for k in columns]
        table = np.column_stack(cols)
        fmt = ["%d", "%.6f"] + ["%.10g"] * len(columns)
        np.savetxt(path, table, delimiter=",", fmt=fmt,
                   header=",".join(("vehicle", "time") + columns), comments="")

    def plot(self, signal: str = "acc", ax=None, **kwargs):
        """Time plot of one output (the first car unless ``vehicle=`` is given)."""
        from .plots import plot_signal

        return plot_signal(self, signal, ax=ax, **kwargs)


def _check_settings(duration, dt, samples, seed, warmup, chunk_size, record, model):
    duration = check_positive("duration", duration)
    dt = check_time_step(dt)
    samples = check_int("samples", samples, minimum=1)
    seed = check_int("seed", seed)
    warmup = check_nonnegative("warmup", warmup)
    chunk_size = check_int("chunk_size", chunk_size, minimum=1)
    check_choice("record", record, ("series", "stats"))
    steps = int(round(duration / dt))
    if steps < 1 or abs(steps * dt - duration) > 1e-9 * max(duration, 1.0):
        raise SuspensionError(
            f"duration must be a whole number of time steps dt = {dt!r}; got {duration!r}",
            argument="duration",
        )
    warm = int(round(warmup / dt))
    _check_size(samples, steps, warm, record, model)
    return duration, dt, samples, seed, warmup, chunk_size, steps, warm


#: The most memory one simulation may ask for its results and inputs, bytes: a request
#: above it is refused before anything is allocated, with the estimate.
MAX_RESULT_BYTES = 4 * 2**30
#: The most car-steps one simulation may ask for (about 7 hours at 40 M car-steps/s).
MAX_CAR_STEPS = 10**12


def result_bytes(samples: int, steps: int, warm: int = 0, record: str = "series", *,
                 model: str = "quarter") -> int:
    """Bytes a simulation of ``samples`` cars of ``model`` over ``warm + steps`` steps
    allocates for its results and inputs: the estimate that :data:`MAX_RESULT_BYTES` bounds.

    Examples
    --------
    >>> result_bytes(1, 1000) > result_bytes(1, 1000, record="stats")
    True
    >>> result_bytes(1, 1000, model="full") > result_bytes(1, 1000)
    True
    """
    outputs = output_count(model)
    # per car: RMS, mean square, peak of each output, and a handful of per-car numbers;
    # the series; a deterministic road's input over the whole run
    need = 8 * (samples * (3 * outputs + 8) + (warm + steps))
    if record == "series":
        need += 8 * samples * outputs * steps
    return need


def output_count(model: str = "quarter") -> int:
    """The most outputs a closed loop of ``model`` records, a bound to what it holds: the
    quarter car's with comfort; a whole car's plant outputs (an accelerometer at every
    corner), the road height at every corner and comfort's ``acc_weighted``."""
    if model == "quarter":
        return len(COMFORT_OUTPUTS)
    return len(model_outputs(model)) + len(CORNERS[model]) + 1


def _check_size(samples: int, steps: int, warm: int, record: str,
                model: str = "quarter") -> None:
    """Refuse, before any allocation, a run whose results cannot fit or will not finish."""
    outputs = output_count(model)
    need = result_bytes(samples, steps, warm, record, model=model)
    if need > MAX_RESULT_BYTES:
        what = "samples" if samples * outputs * 8 * 3 > MAX_RESULT_BYTES else "duration"
        hint = ", or statistics only (record='stats')" if record == "series" else ""
        raise SuspensionError(
            f"this simulation needs about {need / 2**30:.3g} GiB for its results "
            f"({samples} cars x {float(warm + steps):.4g} steps, record={record!r}); the "
            f"limit is {MAX_RESULT_BYTES / 2**30:g} GiB: fewer cars or a shorter "
            f"duration{hint}", argument=what)
    if samples * (warm + steps) > MAX_CAR_STEPS:
        raise SuspensionError(
            f"this simulation asks for {float(samples * (warm + steps)):.3g} car-steps "
            f"({samples} cars x {float(warm + steps):.4g} steps); the limit is "
            f"{MAX_CAR_STEPS:.0e} (hours of work): fewer cars or a shorter duration",
            argument="samples")


def simulate(
    controller: Controller,
    road,
    *,
    car: QuarterCar = PAPER_VEHICLE,
    duration: float = 10.0,
    dt: float = 1e-3,
    samples: int = 1,
    seed: int = 0,
    noise: SensorNoise = DEFAULT_NOISE,
    ranges: ParameterRanges | RelativeRanges | None = DEFAULT_RANGES,
    warmup: float = 0.0,
    record: Record = "series",
    allow_unstable: bool = False,
    chunk_size: int = 256,
    first_vehicle: int = 0,
    progress: Callable[[int], None] | None = None,
    actuator: Actuator = IDEAL_ACTUATOR,
    comfort: bool = False,
    start: Start = "stationary",
    instant: Instant = "continuous",
    damper: SemiActiveDamper | None = None,
    bump_stops: BumpStops | None = None,
    lift_off: bool = True,
    tracks: str = "independent",
) -> SimulationResult:
    """Simulate ``controller`` on ``samples`` cars over ``road``.

    Each car's masses are drawn uniformly from ``ranges`` about ``car`` (by default
    Table 1's relative spread about it; None keeps them nominal), its random road and its
    sensor noise from its own seeded streams; the controller is the one designed on
    ``car``. Plant, road filter and noise are discretised exactly.

    Parameters
    ----------
    controller : Controller
        E.g. :class:`~suspensim.controllers.FSLQR`.
    road : Bump, RandomRoad or Profile
    car : QuarterCar, HalfCar or FullCar
        The nominal car (design model, and the fixed parameters of every car). A half or
        full car runs :func:`~suspensim.bodysim.run_body`: the law of
        :func:`~suspensim.bodysim.body_law` (passive, full-state LQR with its weights at
        every corner), on a random road, with noise on every sensor, an ideal or lagged
        actuator (no force or rate limit) and, with ``comfort``, the Wk filter on the
        heave acceleration; its ``rms`` at ``instant`` as the quarter car's, keyed by the
        whole car's signal names, ``ms`` the sprung and ``mu`` the first corner's
        unsprung mass of each car (every corner's scales with it, ``BodyMassRanges``).
    duration, dt, warmup : float
        Recorded time, time step and time simulated before recording starts, s.
    samples, seed : int
        Number of cars and the Monte Carlo seed.
    noise : SensorNoise
        Noise of the sensors the law reads.
    ranges : RelativeRanges, ParameterRanges or None
        The uniform mass ranges: relative to ``car`` (default :data:`DEFAULT_RANGES`,
        Table 1's spread), explicit (they must contain the nominal masses), or None.
        ``settings["ranges"]`` of the result holds the ranges used, in kg.
    record : {"series", "stats"}
        Keep the time series, or only RMS and peak (memory independent of duration).
    allow_unstable : bool
        Simulate a controller that does not stabilise every car (else refuse).
    chunk_size : int
        Cars simulated together; results do not depend on it.
    first_vehicle : int
        Index of the first car in the Monte Carlo (for splitting a campaign).
    progress : callable, optional
        Called with the number of cars finished after each chunk.
    actuator : Actuator
        Force limit and bandwidth between the law and the car (default ideal). With
        either, the "force" output is the force that acts on the car.
    comfort : bool
        Stream the ISO 2631-1 measures (output "acc_weighted", :meth:`SimulationResult.comfort`)
        through the digital Wk filter appended to the closed loop; needs dt <= 2.5 ms.
        Off by default: the filter's eight states per car cost about 1.7x the time of
        the FSLQR loop without them (the CLI and studies switch it on).
    start : {"stationary", "rest"}
        On a random road each car starts in the stationary state of its closed loop
        (default): its state is drawn from the exact stationary covariance (the discrete
        Lyapunov equation of that car's loop, with its sensors' noise and the Wk filter)
        from the car's own start stream, so a run of any length has no warm-up bias and
        its RMS estimates the exact one. ``"rest"`` starts the car at rest on the
        stationary road, as releases before it did. A deterministic road always starts
        at rest (the car on the profile's height). With a force limit the start is the
        stationary state of the unclipped loop; a car without one (unstable, with
        ``allow_unstable``) starts at rest.
    instant : {"continuous", "samples"}
        What ``rms`` is: "continuous" (default), the exact mean of ``y(t)^2`` over all
        time, the plant moving between samples under the held force and road velocity
        (the kernel sums ``s_k s_k'`` of the loop's :class:`~suspensim.closedloop.Hold`;
        one Van Loan integral of that sum per car), so it agrees with
        :func:`~suspensim.analysis.stationary_stats`; or "samples", the RMS of the
        samples alone (just after each force step), which ``rms_samples`` holds in
        either case. The digital Wk filter's "acc_weighted" is held between samples.
    damper : SemiActiveDamper, optional
        A semi-active damper in place of the car's passive one: the law's force is
        delivered by the clipped-optimal rule (or the law's own, ``damper_rule``), and the
        outputs gain :data:`~suspensim.signals.DAMPER_OUTPUTS` ("force" is then the
        damper's force minus the passive damper's). Needed by a semi-active law.
    bump_stops : BumpStops, optional
        Bump and rebound stops at the ends of the travel.
    lift_off : bool
        The tyre never pulls the wheel down (DTLc <= 1): beyond the static load the wheel
        leaves the road (default). False keeps the linear tyre.

    A car whose linear run never reaches a stop nor lifts its wheel (checked on every
    recorded sample; with a warm-up every car is run nonlinearly) keeps its linear
    numbers; the others, and every car with a damper or a rate limit, are run step by
    step with the nonlinear forces held over the step (``_nonlinear``). In such a run
    the RMS over all time is exact but for DTLc while the wheel flies (then at the
    samples) and the damper's outputs (at the samples).
    tracks : {"independent", "identical", "coherent"} or CoherentTracks
        A full car's left and right tracks (:data:`~suspensim.bodyloop.TRACKS`).

    Raises
    ------
    SuspensionError
        Bad settings; UnstableDesignError when the loop is unstable for some car.

    Examples
    --------
    >>> from suspensim import Passive, RandomRoad
    >>> r = simulate(Passive(), RandomRoad("C", 35), duration=1.0, samples=2, seed=1)
    >>> r.signals["acc"].shape
    (2, 1000)
    """
    duration, dt, samples, seed, warmup, chunk_size, steps, warm = _check_settings(
        duration, dt, samples, seed, warmup, chunk_size, record,
        car.model if isinstance(car, (HalfCar, FullCar)) else "quarter",
    )
    check_choice("instant", instant, INSTANTS)
    continuous = instant == "continuous"
    first_vehicle = check_int("first_vehicle", first_vehicle)
    if not isinstance(actuator, Actuator):
        raise SuspensionError(f"actuator must be an Actuator; got {actuator!r}",
                              argument="actuator")
    if not isinstance(controller, Controller):
        raise SuspensionError(f"controller must be a Controller; got {controller!r}",
                              argument="controller")
    if not isinstance(comfort, bool):
        raise SuspensionError(f"comfort must be True or False; got {comfort!r}",
                              argument="comfort")
    check_choice("start", start, STARTS)
    if comfort and dt > WK_MAX_DT:
        raise SuspensionError(f"comfort needs dt <= 2.5 ms to resolve the Wk band (100 Hz); "
                              f"got dt = {dt!r}; switch comfort off (comfort=False)",
                              argument="comfort")
    if isinstance(car, (HalfCar, FullCar)):
        return _simulate_body(controller, road, car, duration=duration, dt=dt, steps=steps,
                              warm=warm, samples=samples, seed=seed, ranges=ranges,
                              record=record, allow_unstable=allow_unstable,
                              chunk_size=chunk_size, first_vehicle=first_vehicle,
                              progress=progress, noise=noise, actuator=actuator,
                              comfort=comfort, start=start, instant=instant, tracks=tracks,
                              warmup=warmup,
                              nonlinear=(damper, bump_stops))
    ranges = resolve_ranges(ranges, car)
    rule = _check_nonlinear(controller, damper, bump_stops, lift_off, actuator)
    rule_of_law = getattr(controller, "damper_rule", None)
    law = controller.law(dt)
    given_road = road
    if isinstance(road, RandomRoad) and not road.rational:
        road = _synthesised(road, seed, dt, warm, steps)
    random_road = isinstance(road, RandomRoad)
    if random_road:
        w, zr0 = np.zeros(0), 0.0
    else:
        w = road.velocity_input(dt, warm + steps, start=-warm * dt)
        zr0 = float(road.profile(np.array([-warm * dt]))[0])
    road_std = road.height_std if random_road else 0.0
    noisy = noise.active
    stationary = random_road and start == "stationary"
    words = seed_words(seed)
    streams = np.array([ROAD_STREAM, NOISE_STREAM], dtype=np.uint64)
    # the road's input from slot 0, the two sensors' from slot 1 (closedloop.N_INPUTS)
    sources = np.array([0 if random_road else DETERMINISTIC] + [1 if noisy else ZERO] * 2,
                       dtype=np.int64)
    outputs = COMFORT_OUTPUTS if comfort else OUTPUTS
    if damper is not None:
        outputs = outputs + DAMPER_OUTPUTS
    n_out = len(outputs)
    n_loop = n_out - (len(DAMPER_OUTPUTS) if damper is not None else 0)
    fourth = outputs.index("acc_weighted") if comfort else -1
    sum4 = np.zeros(samples if comfort else 0)
    rms = np.empty((samples, n_out))
    mean_square = np.empty((samples, n_out))
    peak = np.empty((samples, n_out))
    finite = np.ones(samples, dtype=bool)
    rho = np.empty(samples)
    ms = np.empty(samples)
    mu = np.empty(samples)
    limited = bump_stops is not None or lift_off
    events = np.zeros((samples, N_EVENTS))
    signals = np.empty((samples, n_out, steps)) if record == "series" else None
    # a force limit makes the loop nonlinear: its unclipped covariance is no exact answer
    # and so does a damper: its linear loop is the passive car, not what runs
    exact = (np.empty((samples, n_out))
             if random_road and actuator.linear and damper is None else None)
    for lo in range(0, samples, chunk_size):
        hi = min(lo + chunk_size, samples)
        batch = sample_batch(car, ranges, seed, range(first_vehicle + lo, first_vehicle + hi))
        ms[lo:hi], mu[lo:hi] = batch.ms, batch.mu
        loop = closed_loop(batch, law, road, noise, dt, actuator, comfort=comfort)
        rho[lo:hi] = vehicle_spectral_radius(loop)
        if damper is not None:
            # a damper only absorbs power: the car is as stable as the passive car
            rho[lo:hi] = _passive_spectral_radius(batch, dt)
        elif not allow_unstable:
            require_stable(loop, controller.name, rho[lo:hi], simulating=True)
        # each car draws its own streams inside the kernel, so chunking changes nothing;
        # both record modes stream the same sums, so they agree on RMS, peak and status
        out = signals[lo:hi] if record == "series" else _NO_SERIES
        sq = np.empty((hi - lo, n_out))
        limit = _NO_LIMIT if actuator.force_limit is None else (
            actuator.limit, loop.command, loop.command_input,
            loop.command_output, loop.force_output)
        x0 = _NO_START
        if exact is not None or stationary:
            S = loop.stationary_covariance()
            if exact is not None:
                # the exact statistics of the covariance the start draws from (NaN for a
                # car without a stationary state): what the Monte Carlo estimates
                cont, samp = loop.output_covariance(S)
                chosen_cov = cont if continuous else samp
                with np.errstate(invalid="ignore"):
                    exact[lo:hi] = np.sqrt(np.clip(
                        np.diagonal(chosen_cov, axis1=1, axis2=2), 0.0, None))
        if stationary:
            # a semi-active law's desired force is no linear law of its own: its cars
            # start as the passive car would (same states: neither law has any)
            if rule_of_law is not None:
                S = closed_loop(batch, Passive().law(dt), road, noise, dt, actuator,
                                comfort=comfort).stationary_covariance()
            x0 = stationary_states(S, seed,
                                   range(first_vehicle + lo, first_vehicle + hi),
                                   loop.states["road"].start, road_std,
                                   listeners=loop.filter_states)
            # the actuator's force (a lag's, or the held force of the step before) never
            # leaves the limit its command is clipped to, so neither does the force it
            # starts with (the unclipped loop's draw may)
            held = x0[:, loop.states["actuator"]]
            x0[:, loop.states["actuator"]] = np.clip(held, -actuator.limit, actuator.limit)
        hold = loop.hold
        m = hold.size
        outer = np.empty((hi - lo, m * (m + 1) // 2 if continuous else 0))
        nonlinear = np.ones(hi - lo, dtype=bool)
        if damper is None and actuator.rate_limit is None:
            kernel = run_narrow if hi - lo <= NARROW else run_lanes
            kernel(loop.F, loop.G, loop.H, loop.J, words, first_vehicle + lo, streams, sources,
                   random_road, loop.states["road"].start, zr0, road_std, x0, w, warm, steps,
                   *limit, fourth, hold.P, hold.clip_input, out, sq, peak[lo:hi],
                   sum4[lo:hi], outer, finite[lo:hi])
            if continuous:
                mean_square[lo:hi] = inter_sample_mean_square(hold, outer) / steps
            nonlinear = _touches_limits(peak[lo:hi], outputs, car, bump_stops, lift_off,
                                        warm) if limited else ~nonlinear
        if nonlinear.any():
            _run_nonlinear(
                nonlinear, loop, batch, law, controller, damper, rule, bump_stops, lift_off,
                actuator,
                words=words, first=first_vehicle + lo, streams=streams,
                random_road=random_road, zr0=zr0, road_std=road_std, x0=x0, sources=sources,
                w=w, warm=warm, steps=steps, fourth=fourth, continuous=continuous,
                out=out, sq=sq, peak=peak[lo:hi], sum4=sum4[lo:hi],
                mean_square=mean_square[lo:hi], finite=finite[lo:hi],
                events=events[lo:hi], outputs=outputs, n_loop=n_loop)
        rms[lo:hi] = np.sqrt(sq / steps)
        if progress is not None:
            progress(hi - lo)
    status = np.where(finite, Status.OK, Status.DIVERGED)
    at_samples = {k: rms[:, i] for i, k in enumerate(outputs)}
    if continuous:
        with np.errstate(invalid="ignore"):
            chosen = np.sqrt(np.clip(mean_square, 0.0, None))
        # a diverged car's sums are not numbers either way
        chosen[~finite] = rms[~finite]
        chosen = {k: chosen[:, i] for i, k in enumerate(outputs)}
    else:
        chosen = at_samples
    return SimulationResult(
        controller=controller.name,
        time=dt * np.arange(steps),
        ms=ms,
        mu=mu,
        rms=chosen,
        peak={k: peak[:, i] for i, k in enumerate(outputs)},
        signals=None if signals is None else {k: signals[:, i] for i, k in enumerate(outputs)},
        status=status,
        spectral_radius=rho,
        seed=seed,
        first_vehicle=first_vehicle,
        settings={"duration": duration, "dt": dt, "warmup": warmup, "road": given_road,
                  "noise": noise, "ranges": ranges, "car": car, "actuator": actuator,
                  "comfort": comfort, "start": "stationary" if stationary else "rest",
                  "instant": instant, "damper": damper, "bump_stops": bump_stops,
                  "lift_off": lift_off},
        vdv=(sum4 * dt) ** 0.25 if comfort else None,
        instant=instant,
        rms_samples=at_samples,
        limits=dict(zip(LIMIT_EVENTS, (events[:, 0].astype(int), events[:, 1],
                                       events[:, 2] / steps, events[:, 3] * dt)))
        if limited else None,
        exact_rms=None if exact is None else {k: exact[:, i] for i, k in enumerate(outputs)},
    )


def _synthesised(road: RandomRoad, seed: int, dt: float, warm: int, steps: int) -> Profile:
    """The one profile every car of a run drives on a random road of waviness other than 2:
    spectral synthesis at the run's spacing ``V dt`` from the seed's road stream (there is
    no first-order filter for the kernel to run per car; docs/roads.md)."""
    rng = np.random.default_rng([seed, ROAD_STREAM])
    dx = road.speed * dt
    return road.realisation(dx * (warm + steps + 1), dx, rng, start=-warm * dx)


def _check_nonlinear(controller, damper, bump_stops, lift_off, actuator) -> str:
    """Check the nonlinear settings; return the damper's rule ("clipped" for an active law)."""
    if damper is not None and not isinstance(damper, SemiActiveDamper):
        raise SuspensionError(f"damper must be a SemiActiveDamper or None; got {damper!r}",
                              argument="damper")
    if bump_stops is not None and not isinstance(bump_stops, BumpStops):
        raise SuspensionError(f"bump_stops must be BumpStops or None; got {bump_stops!r}",
                              argument="bump_stops")
    if not isinstance(lift_off, bool):
        raise SuspensionError(f"lift_off must be True or False; got {lift_off!r}",
                              argument="lift_off")
    rule = getattr(controller, "damper_rule", None)
    if rule is not None and damper is None:
        raise SuspensionError(f"{controller.name!r} is a semi-active law: it needs a damper "
                              "(damper=SemiActiveDamper(c_min, c_max))", argument="damper")
    if damper is not None and not actuator.ideal:
        raise SuspensionError("a semi-active damper is the actuator: it takes no force "
                              "limit, rate limit or actuator bandwidth (its own are c_min, "
                              "c_max and bandwidth_hz)", argument="damper")
    return rule or "clipped"


def _passive_spectral_radius(batch, dt: float) -> np.ndarray:
    """Spectral radius of each car's passive plant over a step (< 1 for any c_s > 0)."""
    Phi, _, _ = discretise_plant(batch, dt)
    return np.max(np.abs(np.linalg.eigvals(Phi)), axis=-1)


def _touches_limits(peak, outputs, car, bump_stops, lift_off, warm) -> np.ndarray:
    """Which cars of a linear run may have met a stop or lifted a wheel (a peak at a
    limit); every car when a warm-up went unrecorded."""
    if warm > 0:
        return np.ones(peak.shape[0], dtype=bool)
    touched = np.zeros(peak.shape[0], dtype=bool)
    if lift_off:
        # DTLc = 1 is the static load: beyond it the linear tyre pulls
        touched |= ~(peak[:, outputs.index("dtlc")] <= 1.0)
    if bump_stops is not None:
        clearance = min(bump_stops.bump_clearance, bump_stops.rebound_clearance)
        touched |= ~(peak[:, outputs.index("swsc")] * car.z_max <= clearance)
    return touched


#: The kernel's numbers of the damper rules (:data:`~suspensim.dampers.DAMPER_RULES`).
_RULES = ("clipped", "on-off", "hybrid")


def _run_nonlinear(which, loop, batch, law, law_of, damper, rule, bump_stops, lift_off,
                   actuator, *,
                   words, first, streams, random_road, zr0, road_std, x0, sources, w, warm,
                   steps, fourth, continuous, out, sq, peak, sum4, mean_square, finite,
                   events, outputs, n_loop):
    """Run the cars ``which`` of a chunk in the nonlinear kernel, into the chunk's arrays.

    Contiguous runs of cars go together, each car with its own index, so that its
    streams are the ones the linear kernel drew.
    """
    cols = force_columns(loop, batch, law)
    hold = cols.hold
    m = hold.size
    nominal = batch.nominal
    if damper is not None:
        c_start = min(max(nominal.cs, damper.c_min), damper.c_max)
        pole = damper.pole(loop.dt)
        mean_lag = 0.0 if damper.bandwidth_hz is None else (
            (1.0 - pole) / (2.0 * np.pi * damper.bandwidth_hz * loop.dt))
        semi = (damper.c_min, damper.c_max)
    else:
        c_start, pole, mean_lag, semi = 0.0, 0.0, 0.0, (0.0, 0.0)
    if bump_stops is not None:
        stops = (bump_stops.bump_clearance, bump_stops.rebound_clearance, bump_stops.curve())
    else:
        stops = (np.inf, np.inf, np.zeros((2, 2)) + [[0.0, 0.0], [1.0, 0.0]])
    weight = (batch.ms + batch.mu) * nominal.g
    hybrid = np.array(getattr(law_of, "hybrid_gains", (0.0, 0.0)), dtype=float)
    force_out = loop.force_output
    picked = np.flatnonzero(which)
    breaks = np.flatnonzero(np.diff(picked) > 1) + 1
    for run in np.split(picked, breaks):
        a, b = int(run[0]), int(run[-1]) + 1
        n = b - a
        outer = np.empty((n, m * (m + 1) // 2 if continuous else 0))
        pi, pj = _pairs(m, outer.shape[1])
        part_sq = np.empty((n, sq.shape[1]))
        part_peak = np.empty((n, sq.shape[1]))
        part_finite = np.ones(n, dtype=bool)
        part_events = np.zeros((n, events.shape[1]))
        part_sum4 = np.zeros(n if sum4.shape[0] else 0)
        part_out = out[a:b] if out.shape[0] else out
        run_nonlinear(loop.F[a:b], loop.G[a:b], loop.H[a:b], loop.J[a:b], words, first + a,
                      streams, sources, random_road, loop.states["road"].start, zr0,
                      road_std, x0[a:b] if x0.shape[0] else x0, w, warm, steps, loop.command[a:b], loop.command_input[a:b],
                      loop.command_output[a:b], force_out, cols.stop_input[a:b],
                      cols.stop_output[a:b], cols.wheel_input[a:b], hold.P[a:b],
                      cols.hold_input[a:b], actuator.limit, actuator.rate_per_step(loop.dt),
                      damper is not None, _RULES.index(rule), hybrid, semi[0], semi[1],
                      float(nominal.cs), c_start, pole, mean_lag, stops[0], stops[1],
                      stops[2], lift_off, weight[a:b], float(nominal.kt),
                      outputs.index("dtlc"), fourth, pi, pj, part_out, part_sq, part_peak,
                      part_sum4, outer, part_finite, part_events)
        sq[a:b], peak[a:b], finite[a:b], events[a:b] = part_sq, part_peak, part_finite, \
            part_events
        if sum4.shape[0]:
            sum4[a:b] = part_sum4
        if continuous:
            sub = _slice_hold(hold, a, b)
            mean_square[a:b, :n_loop] = inter_sample_mean_square(sub, outer) / steps
            # the damper's outputs are taken at the samples, and so is DTLc in flight
            mean_square[a:b, n_loop:] = part_sq[:, n_loop:] / steps
            flew = part_events[:, 2] > 0
            dtlc = outputs.index("dtlc")
            mean_square[a:b, dtlc] = np.where(flew, part_sq[:, dtlc] / steps,
                                              mean_square[a:b, dtlc])


def _slice_hold(hold, a: int, b: int):
    return dataclasses.replace(hold, M=hold.M[a:b], P=hold.P[a:b], C=hold.C[a:b],
                   clip_input=hold.clip_input[a:b])


def _simulate_body(controller, road, car, *, duration, dt, steps, warm, samples, seed,
                   ranges, record, allow_unstable, chunk_size, first_vehicle, progress,
                   noise, actuator, comfort, start, instant, tracks, warmup,
                   nonlinear) -> SimulationResult:
    """:func:`simulate` of a half or a full car (:func:`~suspensim.bodysim.run_body`)."""
    check_tracks(tracks)
    if any(part is not None for part in nonlinear):
        raise SuspensionError(f"a {car.model} car has no semi-active damper or bump stops "
                              "yet (its tyre is linear)", argument="damper")
    if not isinstance(noise, SensorNoise):
        raise SuspensionError(f"noise must be a SensorNoise; got {noise!r}", argument="noise")
    for name in ("force_limit", "rate_limit"):
        if getattr(actuator, name) is not None:
            raise SuspensionError(f"a {car.model} car's actuator takes a bandwidth only so "
                                  f"far, no {name.replace('_', ' ')}", argument=name)
    law = body_law(controller, car, dt)
    ranges = body_ranges(ranges)
    stationary = isinstance(road, RandomRoad) and start == "stationary"
    run = run_body(car, law, road, tracks=tracks, dt=dt, steps=steps, warm=warm,
                   samples=samples, seed=seed, ranges=ranges, series=record == "series",
                   stationary=stationary, allow_unstable=allow_unstable,
                   chunk_size=chunk_size, first_vehicle=first_vehicle, name=controller.name,
                   progress=progress, noise=noise, actuator=actuator, comfort=comfort,
                   instant=instant)

    def named(a):
        return {k: a[:, i] for i, k in enumerate(run.outputs)}

    return SimulationResult(
        controller=controller.name, time=dt * np.arange(steps),
        ms=np.array([c.ms for c in run.cars]), mu=np.array([c.mu[0] for c in run.cars]),
        rms=named(run.rms), peak=named(run.peak),
        signals=None if run.signals is None else {
            k: run.signals[:, i] for i, k in enumerate(run.outputs)},
        status=np.where(run.finite, Status.OK, Status.DIVERGED),
        spectral_radius=run.spectral_radius, seed=seed, first_vehicle=first_vehicle,
        settings={"duration": duration, "dt": dt, "warmup": warmup, "road": road,
                  "noise": noise, "ranges": ranges, "car": car, "cars": run.cars,
                  "law": law, "tracks": tracks, "actuator": actuator, "comfort": comfort,
                  "start": "stationary" if stationary else "rest", "instant": instant},
        vdv=(run.sum4 * dt) ** 0.25 if comfort else None,
        instant=instant, rms_samples=named(run.rms_samples),
        exact_rms=None if run.exact_rms is None else named(run.exact_rms))


def compare(
    controllers: Mapping[str, Controller] | Sequence[Controller], road, **options
) -> dict[str, SimulationResult]:
    """Simulate several controllers on the same cars, roads and noise (same seed)."""
    items = controllers.items() if isinstance(controllers, Mapping) else (
        (c.name, c) for c in controllers)
    return {name: simulate(c, road, **options) for name, c in items}
