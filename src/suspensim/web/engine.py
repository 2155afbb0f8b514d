"""The web layer's calls into the core: one request model in, one JSON-ready dict out."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._checks import SuspensionError, to_jsonable
from ..comfort import WK_MAX_DT
from ..controllers import SEMI_ACTIVE_NAMES, fslqr_design, lqr_design, make_controller
from ..dampers import BumpStops, SemiActiveDamper
from ..metrics import improvement
from ..roads import Bump, RandomRoad
from ..signals import COMFORT_OUTPUTS, DAMPER_OUTPUTS, OUTPUTS, PERFORMANCE
from ..simulation import output_count, result_bytes, simulate
from ..summaries import (
    analysis_summary,
    frequency_responses,
    frequency_summary,
    fslqr_design_summary,
    lqr_design_summary,
    simulation_summary,
)
from ..vehicle import PAPER_VEHICLE, ParameterRanges, QuarterCar, RelativeRanges, mass_ranges
from . import wholecar
from .series import series_payload
from .settings import actuator_of, noise_of
from .errors import FIELD_OF, RequestError, field_of, fields_of, refusal
from .models import (
    AnalyzeRequest,
    CarFields,
    CompareRequest,
    ControllerSpec,
    FrequencyRequest,
    FSLQRDesignRequest,
    LQRDesignRequest,
    Scenario,
    SimulateRequest,
    VehicleFields,
)

__all__ = [
    "RequestError",
    "FIELD_OF",
    "field_of",
    "refusal",
    "vehicle_of",
    "ranges_of",
    "noise_of",
    "actuator_of",
    "damper_of",
    "stops_of",
    "road_of",
    "attach_profile",
    "duration_of",
    "steps_of",
    "cars_of",
    "work_of",
    "bytes_of",
    "SMALL_REQUEST_BYTES",
    "design_lqr",
    "design_fslqr",
    "analyze",
    "frequency",
    "compare_controllers",
    "simulate_one",
]


#: The core's arguments of the damper and the stops, at their nested field.
_DAMPER_FIELD = {"c_min": "c_min", "c_max": "c_max", "damper_bandwidth": "bandwidth_hz"}
_STOPS_FIELD = {"bump_clearance": "bump_clearance", "rebound_clearance": "rebound_clearance",
                "stiffness": "stiffness"}


#: Progress updates per controller: enough for a smooth bar, few enough to cost nothing.
_PROGRESS_STEPS = 20


def vehicle_of(req: CarFields) -> QuarterCar:
    return PAPER_VEHICLE.replace(ms=req.ms, mu=req.mu, ks=req.ks, cs=req.cs, kt=req.kt,
                                 ct=req.ct, z_max=req.z_max)


def ranges_of(req: VehicleFields) -> ParameterRanges | RelativeRanges | None:
    """The mass ranges of the Monte Carlo (those given, the others following the car), or
    None with ``no_uncertainty``."""
    if getattr(req, "no_uncertainty", False):
        return None
    with fields_of(type(req)):
        return mass_ranges(vehicle_of(req), ms=req.ms_range, mu=req.mu_range)


def damper_of(req: Scenario) -> SemiActiveDamper | None:
    """As ``--damper``: None for the passive damper (the car's cs)."""
    d = req.damper
    if d.kind == "passive":
        return None
    try:
        return SemiActiveDamper(c_min=d.c_min, c_max=d.c_max, bandwidth_hz=d.bandwidth_hz)
    except SuspensionError as exc:
        loc = ("damper", _DAMPER_FIELD[exc.argument]) if exc.argument in _DAMPER_FIELD else ("damper",)
        raise RequestError(str(exc), loc) from None


def stops_of(req: Scenario) -> BumpStops | None:
    """As ``--bump-stops`` (true: the default stops) and the stops' settings."""
    s = req.bump_stops
    if s is False:
        return None
    if s is True:
        return BumpStops()
    try:
        rebound = s.bump_clearance if s.rebound_clearance is None else s.rebound_clearance
        return BumpStops(bump_clearance=s.bump_clearance, rebound_clearance=rebound,
                         stiffness=s.stiffness)
    except SuspensionError as exc:
        loc = ("bump_stops", _STOPS_FIELD[exc.argument]) if exc.argument in _STOPS_FIELD \
            else ("bump_stops",)
        raise RequestError(str(exc), loc) from None


def _needs_damper(specs: list[ControllerSpec], req: Scenario, within=()) -> None:
    """Refuse a semi-active law without a semi-active damper, at its controller field."""
    if req.damper.kind == "semi-active":
        return
    for i, spec in enumerate(specs):
        if spec.controller in SEMI_ACTIVE_NAMES:
            where = ("controllers", i, "controller") if within else ("controller",)
            raise RequestError(f"controller {spec.controller!r} is a semi-active law: it "
                               "needs damper kind 'semi-active'", where)


def road_of(req: Scenario):
    if req.road == "profile":
        if req._profile_road is None:
            raise RequestError("profile: give the id of a profile uploaded with POST "
                               "/api/profiles", ("profile",))
        return req._profile_road
    if req.road == "bump":
        return Bump(height=req.bump_height, length=req.bump_length, speed_kmh=req.speed_kmh,
                    side=req.bump_side)
    return RandomRoad(req.road_class, req.speed_kmh)


def attach_profile(req: Scenario, store) -> None:
    """Find ``req.profile`` in ``store`` (a :class:`~suspensim.web.uploads.ProfileStore`)
    and set the request's road to its track; refuse the profile fields on another road."""
    if req.road != "profile":
        given = [f for f in ("profile", "track", "offset") if getattr(req, f) is not None]
        given += ["repeat"] if req.repeat else []
        if given:
            raise RequestError(f"{given[0]}: {', '.join(given)} describe an uploaded profile; "
                               "they need road 'profile'", (given[0],))
        return
    if req.profile is None:
        raise RequestError("profile: road 'profile' needs the id of a profile uploaded with "
                           "POST /api/profiles", ("profile",))
    with fields_of(type(req)):
        req._profile_road = store.get(req.profile).road(
            speed_kmh=req.speed_kmh, track=req.track, offset=req.offset, repeat=req.repeat)


def duration_of(req: Scenario) -> float:
    """The CLI's default: 3 s over the bump, 10 s on the random road."""
    if req.duration is not None:
        return req.duration
    if req.road == "profile":
        # the CLI's: the whole profile in whole steps (the last one inside it), or 10 s
        road = road_of(req)
        return 10.0 if req.repeat else req.dt * int((road.length / road.speed) / req.dt)
    return 3.0 if req.road == "bump" else 10.0


def steps_of(req: Scenario) -> int:
    """Time steps of one car, warm-up included."""
    return int(round((duration_of(req) + req.warmup) / req.dt))


def _distinct(specs: list[ControllerSpec]) -> None:
    names = [s.controller for s in specs]
    for i, name in enumerate(names):
        if names.count(name) > 1:
            raise RequestError(f"controllers must be distinct; got {name!r} "
                               f"{names.count(name)} times", ("controllers", i, "controller"))


def _specs(req: CompareRequest) -> tuple[list[ControllerSpec], bool]:
    _distinct(req.controllers)
    names = [s.controller for s in req.controllers]
    specs = list(req.controllers)
    # improvement over passive needs the passive car on the same roads (Table 4)
    added = "passive" not in names
    if added:
        specs.append(ControllerSpec(controller="passive"))
    return specs, added


def cars_of(req: CompareRequest | SimulateRequest) -> int:
    """Cars a request simulates: samples per run, plus the first car's time series."""
    runs = len(_specs(req)[0]) if isinstance(req, CompareRequest) else 1
    # car 0 runs again for its series, a whole car's as a quarter car's
    extra = 1 if req.series and req.samples > 1 else 0
    return runs * (req.samples + extra)


def work_of(req: CompareRequest | SimulateRequest) -> int:
    """Car-steps a request costs, the quantity that the work cap limits (a whole car's
    steps counted in the quarter car's, :func:`~suspensim.web.wholecar.work_of`)."""
    car = wholecar.body_of(req)
    if car is not None:
        runs = len(_specs(req)[0]) if isinstance(req, CompareRequest) else 1
        return wholecar.work_of(req, car, runs)
    return cars_of(req) * steps_of(req)


#: Bytes of each returned point of a time series while the response is built: the float
#: in the decimated copy (8), as a Python float in a list (32), again in the validated
#: response (32) and as JSON text (up to 24). Measured by tests/test_web_limits.py.
_BYTES_PER_RETURNED_POINT = 96
#: What any request needs besides its results: the closed loop's matrices, the request
#: and the statistics (a design, an analysis or a frequency response needs no more).
SMALL_REQUEST_BYTES = 16 * 2**20


def bytes_of(req: CompareRequest | SimulateRequest, *, max_series_points: int) -> int:
    """Memory a simulation request needs at its peak, bytes: one run's results (as
    :func:`~suspensim.simulation.result_bytes` counts them, with the time axis) at a time,
    the runs one after another, plus every run's returned time series."""
    runs = len(_specs(req)[0]) if isinstance(req, CompareRequest) else 1
    steps = int(round(duration_of(req) / req.dt))
    returned = 0
    car = wholecar.body_of(req)
    if car is not None:
        if req.series:
            returned = (runs * (output_count(car.model) + 1) * min(steps, max_series_points)
                        * _BYTES_PER_RETURNED_POINT)
        return wholecar.bytes_of(req, car, runs, SMALL_REQUEST_BYTES) + returned
    warm = int(round(req.warmup / req.dt))
    whole = req.series and req.samples == 1
    one_run = result_bytes(req.samples, steps, warm, "series" if whole else "stats") + 8 * steps
    if req.series and not whole:
        # the batch's statistics are kept while car 0 runs again for its time series
        one_run += result_bytes(1, steps, warm, "series") + 8 * steps
    if req.series:
        signals = len(COMFORT_OUTPUTS if req.comfort else OUTPUTS) + 1  # and time
        signals += len(DAMPER_OUTPUTS) if req.damper.kind == "semi-active" else 0
        returned = runs * signals * min(steps, max_series_points) * _BYTES_PER_RETURNED_POINT
    return SMALL_REQUEST_BYTES + one_run + returned


def _refuse_ranges(req: VehicleFields) -> None:
    """A design is made on the nominal car: refuse mass ranges rather than ignore them."""
    for field in ("ms_range", "mu_range"):
        if getattr(req, field) is not None:
            raise RequestError("a design is made on the nominal car only and takes no mass "
                               "range; set the car with ms and mu", (field,))


def design_lqr(req: LQRDesignRequest) -> dict:
    """``suspensim design lqr --json``."""
    _refuse_ranges(req)
    with fields_of(LQRDesignRequest):
        return to_jsonable(lqr_design_summary(lqr_design(vehicle_of(req), req.weights)))


def design_fslqr(req: FSLQRDesignRequest) -> dict:
    """``suspensim design fslqr --json``."""
    _refuse_ranges(req)
    with fields_of(FSLQRDesignRequest):
        car = vehicle_of(req)
        d = fslqr_design(car, lower=req.lower, upper=req.upper, seed=req.seed,
                         starts=req.starts)
        return to_jsonable(fslqr_design_summary(d, car))


def analyze(req: AnalyzeRequest) -> dict:
    """``suspensim analyze --json``, plus the closed-loop poles; with a ``vehicle``,
    ``analyze --vehicle FILE --json`` (:func:`~suspensim.web.wholecar.analyze`)."""
    car = wholecar.body_of(req)
    if car is not None:
        return wholecar.analyze(req, car)
    wholecar.refuse_tracks(req)
    with fields_of(AnalyzeRequest):
        car = vehicle_of(req)
        ctrl = make_controller(req.controller, car, weights=req.weights, gains=req.gains)
        given = req.ms_range is not None or req.mu_range is not None
        return to_jsonable(analysis_summary(req.controller, ctrl,
                                            RandomRoad(req.road_class, req.speed_kmh),
                                            car=car, noise=noise_of(req), dt=req.dt,
                                            actuator=actuator_of(req), poles=True,
                                            ranges=ranges_of(req) if given else None))


def frequency(req: FrequencyRequest) -> dict:
    """``suspensim frequency --json``, each controller with the settings of the request;
    with a ``vehicle``, ``frequency --vehicle FILE --json``."""
    if not req.fmin < req.fmax:
        raise RequestError(f"fmax must be above fmin; got fmin {req.fmin!r}, fmax {req.fmax!r}",
                           ("fmax",))
    car = wholecar.body_of(req)
    if car is not None:
        return wholecar.frequency(req, car)
    wholecar.refuse_tracks(req)
    _distinct(req.controllers)
    with fields_of(FrequencyRequest):
        car = vehicle_of(req)
        ctrls = {s.controller: _controller(i, s, car) for i, s in enumerate(req.controllers)}
        f = np.logspace(np.log10(req.fmin), np.log10(req.fmax), req.points)
        responses = frequency_responses(ctrls, f, car=car, dt=req.dt,
                                        road_input=req.road_input)
        return to_jsonable(frequency_summary(responses, car))


def _controller(index: int, spec: ControllerSpec, car: QuarterCar):
    with fields_of(ControllerSpec, within=("controllers", index), label=f"{spec.controller}: ",
                    default=("controller",)):
        return make_controller(spec.controller, car, weights=spec.weights, gains=spec.gains)


def _run(spec: ControllerSpec, req: Scenario, car: QuarterCar, ctrl, *,
         max_series_points: int, progress: Callable[[int], None] | None) -> dict:
    actuator = actuator_of(req)
    # the passive car of a comparison is the reference: its own damper, the same limits
    damper = None if spec.controller == "passive" else damper_of(req)
    options = dict(car=car, duration=duration_of(req), dt=req.dt, seed=req.seed,
                   noise=noise_of(req), ranges=ranges_of(req), warmup=req.warmup,
                   start=req.start, allow_unstable=req.allow_unstable, progress=progress,
                   actuator=actuator, damper=damper, bump_stops=stops_of(req),
                   lift_off=req.lift_off)
    road = road_of(req)
    whole = req.series and req.samples == 1
    # only where the time step resolves the Wk band, so that a coarse dt is not refused
    comfort = req.comfort and req.dt <= WK_MAX_DT
    result = simulate(ctrl, road, samples=req.samples, record="series" if whole else "stats",
                      chunk_size=max(1, math.ceil(req.samples / _PROGRESS_STEPS)),
                      comfort=comfort, **options)
    payload = simulation_summary(spec.controller, ctrl, result, road=road,
                                 samples=req.samples, seed=req.seed,
                                 duration=duration_of(req), dt=req.dt, actuator=actuator,
                                 comfort=comfort, car=car)
    if req.series:
        # car 0 of the batch: its masses, road and noise depend on (seed, 0) only
        first = result if whole else simulate(ctrl, road, samples=1, record="series", **options)
        payload.update(series_payload(first, max_series_points))
    return payload


def compare_controllers(req: CompareRequest, *, max_series_points: int = 20_000,
                        progress: Callable[[int], None] | None = None) -> dict:
    """Every controller of ``req`` on the same cars, roads and noise, and Table 4.

    ``progress`` is called with the number of cars finished (the first car's time series
    counts as one more car per controller when ``samples > 1``). With a ``vehicle``:
    :func:`~suspensim.web.wholecar.compare_controllers`.
    """
    car = wholecar.body_of(req)
    if car is not None:
        return wholecar.compare_controllers(req, car, max_series_points=max_series_points,
                                            progress=progress)
    wholecar.refuse_tracks(req)
    with fields_of(CompareRequest):
        car = vehicle_of(req)
        ranges_of(req)
        specs, added = _specs(req)
        _needs_damper(req.controllers, req, within=True)
        damper_of(req), stops_of(req)
        # every design first, so that a bad one is refused before any simulation runs
        ctrls = [_controller(i, s, car) for i, s in enumerate(specs)]
        results = {s.controller: _run(s, req, car, c, max_series_points=max_series_points,
                                      progress=progress)
                   for s, c in zip(specs, ctrls)}
    base = results["passive"]["rms"]
    table = {name: {k: improvement(r["rms"][k], base[k]) for k in PERFORMANCE}
             for name, r in results.items()}
    return to_jsonable({"results": results, "improvement_over_passive": table,
                        "passive_baseline_added": added})


def simulate_one(req: SimulateRequest, *, max_series_points: int = 20_000) -> dict:
    """``suspensim simulate --json`` plus the first car's time series; with a ``vehicle``,
    ``simulate --vehicle FILE --json`` plus its first car's series by signal name."""
    car = wholecar.body_of(req)
    if car is not None:
        return wholecar.simulate_one(req, car, max_series_points=max_series_points)
    wholecar.refuse_tracks(req)
    with fields_of(SimulateRequest):
        car = vehicle_of(req)
        _needs_damper([req], req)
        damper_of(req), stops_of(req)
        ctrl = make_controller(req.controller, car, weights=req.weights, gains=req.gains)
        return to_jsonable(_run(req, req, car, ctrl, max_series_points=max_series_points,
                                progress=None))
