"""The web layer's calls into the core for a half or a full car: the CLI's payloads of ``--vehicle FILE``."""

from __future__ import annotations

from collections.abc import Callable

from .._checks import SuspensionError, to_jsonable
from ..bodies import BodyMassRanges, FullCar, HalfCar, body_from_table
from ..bodyloop import WheelbaseDelay
from ..bodysim import BODY_CONTROLLERS
from ..controllers import make_controller
from ..frequency import frequency_grid
from ..metrics import improvement
from ..roads import Bump, RandomRoad
from ..signals import (
    ACCELEROMETERS,
    CORNERS,
    METRICS,
    metric_signals,
    model_outputs,
    model_states,
    signal,
)
from ..simulation import result_bytes, simulate
# the outputs that a whole car's analyze reports the improvement of, for compare's table
from ..summaries import _body_performance
from ..summaries import body_analysis_summary, body_frequency_summary, body_simulation_summary
from ..vehicle import PAPER_VEHICLE
from .errors import RequestError, fields_of
from .series import series_payload
from .settings import actuator_of, noise_of
from .models import (
    AnalyzeRequest,
    BodyFields,
    CompareRequest,
    ControllerSpec,
    FrequencyRequest,
    Scenario,
    SimulateRequest,
    VehicleFields,
)

__all__ = [
    "BODY_ROADS",
    "NOT_YET",
    "body_of",
    "refuse_tracks",
    "check_delay",
    "refuse_not_yet",
    "model_fields",
    "loop_states",
    "work_of",
    "bytes_of",
    "analyze",
    "frequency",
    "simulate_one",
    "compare_controllers",
]

#: The speed of a whole car's frequency response when the request gives none, km/h (the CLI's).
DEFAULT_FREQUENCY_SPEED_KMH = 100.0
#: What the quarter car's fields are in a request that gives a whole car: refused, as the
#: CLI refuses --ms with a whole-car file (the car's parameters are its vehicle's).
_QUARTER_FIELDS = tuple(VehicleFields.model_fields)
#: The roads a whole car runs on (the CLI's ``--road`` of ``--vehicle FILE``).
BODY_ROADS = ("random", "bump")
#: A whole car's loop runs without these so far: each is refused when a request gives it
#: other than this value (a value left at its default is the quarter car's, not asked for).
NOT_YET = {"force_limit": None, "rate_limit": None,
            "bump_stops": False, "lift_off": False,
            "profile": None, "track": None, "offset": None, "repeat": False}
#: The body's fields of the page and their units (those of the vehicle file, docs/vehicle.md).
_UNITS = {"ms": "kg", "iy": "kg m^2", "ix": "kg m^2", "a": "m", "b": "m", "track": "m",
          "mu": "kg", "ks": "N/m", "cs": "N s/m", "kt": "N/m", "ct": "N s/m", "z_max": "m",
          "anti_roll_front": "N m/rad", "anti_roll_rear": "N m/rad"}
_CORNER_FIELDS = ("mu", "ks", "cs", "kt", "ct", "z_max")
_MODELS = {"half": HalfCar, "full": FullCar}


def body_of(req) -> HalfCar | FullCar | None:
    """The request's half or full car (its ``vehicle``), None for the quarter car.

    Raises
    ------
    RequestError
        At the vehicle's field, in the core's words (a list of the wrong length, a model
        that is not a whole car, an unknown key), or at a quarter car's field that the
        request gives beside the vehicle.
    """
    v = getattr(req, "vehicle", None)
    if v is None:
        return None
    given = [f for f in _QUARTER_FIELDS if f in req.model_fields_set]
    if given:
        raise RequestError(f"{given[0]}: a whole car takes its parameters from vehicle only; "
                           f"drop {', '.join(given)} or set them in vehicle", (given[0],))
    table = {k: val for k, val in v.model_dump().items() if val is not None}
    try:
        return body_from_table(table, where="vehicle")
    except SuspensionError as exc:
        key = exc.argument if exc.argument in BodyFields.model_fields else None
        raise RequestError(str(exc), ("vehicle", key) if key else ("vehicle",)) from None


def refuse_tracks(req) -> None:
    """A quarter car has one track and no wheelbase: refuse ``tracks`` (and a frequency
    response's ``speed_kmh``) when the request gives them without a vehicle; and
    ``instant`` "samples" (the quarter car's ``rms`` is over all time here, its
    ``rms_at_samples`` the samples')."""
    if getattr(req, "instant", "continuous") != "continuous":
        raise RequestError(f"instant: {req.instant!r} is for a half or full car (vehicle); "
                           "a quarter car's rms is over all time ('continuous') and its "
                           "rms_at_samples the RMS at the samples", ("instant",))
    if "tracks" in req.model_fields_set:
        raise RequestError("tracks: a quarter car has one track; tracks is for a half or "
                           "full car (vehicle)", ("tracks",))
    if isinstance(req, FrequencyRequest) and "speed_kmh" in req.model_fields_set:
        raise RequestError("speed_kmh: a quarter car has no wheelbase; speed_kmh is for a "
                           "half or full car (vehicle)", ("speed_kmh",))


def check_delay(req, car: HalfCar | FullCar, max_delay_steps: int) -> None:
    """Refuse a wheelbase delay line longer than ``max_delay_steps`` steps of ``dt``: its
    loop has a state per step and track, and the exact statistics cost their cube."""
    if isinstance(req, FrequencyRequest):
        return  # the continuous car: the delay is a phase, no state
    with fields_of(type(req)):
        steps = WheelbaseDelay.of(car.wheelbase, req.speed_kmh / 3.6, req.dt).steps
    if steps > max_delay_steps:
        raise RequestError(
            f"speed_kmh: the rear wheels meet the front wheels' road {steps:,} time steps "
            f"later ((a + b) / V / dt), more than the limit of {max_delay_steps:,}; raise "
            "speed_kmh or dt", ("speed_kmh",))


def model_fields() -> dict[str, dict]:
    """What the page needs to ask for each model: the body's fields and the per-corner
    fields with their units and defaults (the example cars), and the corners."""
    out: dict[str, dict] = {"quarter": {"corners": [], "body": [], "corner_fields": []}}
    for model, cls in _MODELS.items():
        car = cls()
        names = [n for n in BodyFields.model_fields if n not in ("model", "g")
                 and hasattr(car, n)]
        described = {n: BodyFields.model_fields[n].description for n in names}
        out[model] = {
            "corners": list(CORNERS[model]),
            "body": [{"name": n, "unit": _UNITS[n], "default": _listed(getattr(car, n)),
                      "description": described[n],
                      **({"labels": ["front", "rear"]} if n == "track" else {})}
                     for n in names if n not in _CORNER_FIELDS],
            "corner_fields": [{"name": n, "unit": _UNITS[n], "default": list(getattr(car, n)),
                               "description": described[n]} for n in _CORNER_FIELDS],
            "outputs": [k for k in model_outputs(model) if not k.startswith("road_height")],
            "states": list(model_states(model)),
            # what each of the page's four time plots can show: the metric's signals
            "series": {m: [{"name": k, "unit": signal(k).unit,
                            "description": signal(k).description}
                           for k in metric_signals((m,), model)] for m in METRICS},
        }
    return out


def _listed(value):
    return list(value) if isinstance(value, tuple) else value


def refuse_not_yet(req: Scenario, car) -> None:
    given = req.model_fields_set
    for name, off in NOT_YET.items():
        if name in given and getattr(req, name) != off:
            raise RequestError(f"{name}: not on a {car.model} car yet (a random road or a "
                               "bump, an actuator without limits)", (name,))
    if req.road not in BODY_ROADS:
        raise RequestError(f"road: a {car.model} car runs on road "
                           f"{' or '.join(map(repr, BODY_ROADS))} so far; got {req.road!r}",
                           ("road",))
    if req.damper.kind != "passive":
        raise RequestError(f"damper: not on a {car.model} car yet (its dampers are the "
                           "vehicle's cs)", ("damper", "kind"))


def _controller(spec: ControllerSpec, car, where: tuple = ()):
    """The controller of a whole car, as the CLI makes it: only the LQR's weights are
    used, the gain being designed on the whole car."""
    if spec.controller not in BODY_CONTROLLERS:
        raise RequestError(f"controller {spec.controller!r} does not run on a {car.model} car "
                           f"yet; give one of {', '.join(BODY_CONTROLLERS)}",
                           (*where, "controller"))
    with fields_of(ControllerSpec, within=where, default=("controller",)):
        return make_controller(spec.controller, PAPER_VEHICLE, weights=spec.weights,
                               gains=spec.gains)


def loop_states(req, car: HalfCar | FullCar) -> int:
    """About the number of states of the request's whole-car loop, an upper bound to a
    few: the car's; per track its road and the wheelbase delay line (a state per step of
    dt, two more for the interpolation and the road; a coherent pair's six road states);
    per corner the held force or the lag's and a law's memory; a noise state per sensor
    (travel at every corner, the accelerometers) and the Wk filter's eight."""
    with fields_of(type(req)):
        steps = WheelbaseDelay.of(car.wheelbase, req.speed_kmh / 3.6, req.dt).steps
    tracks = 2 if car.model == "full" else 1
    corners = len(CORNERS[car.model])
    sources = 6 if getattr(req, "tracks", None) == "coherent" and tracks == 2 else tracks
    noise = 0 if getattr(req, "no_noise", False) else corners + len(ACCELEROMETERS[car.model])
    comfort = 8 if getattr(req, "comfort", False) else 0
    return (len(model_states(car.model)) + sources + tracks * (steps + 1) + 2 * corners
            + noise + comfort)


# What one whole car costs in the simulator, in the work cap's unit (a quarter car's time
# step), measured on a 2-core machine: a stationary start solves the loop's Lyapunov
# equation (1.5 s for the full car's 572 states at 35 km/h and 1 ms, about 6 M
# quarter-car steps: n^3 / 30), building the loop costs about n^2 / 2, and each time
# step about n / 40 (the delay line's shifts), never less than one.
def _car_cost(req, n: int, steps: int) -> float:
    # a deterministic road starts at rest: no Lyapunov equation
    stationary = n**3 / 30 if req.start == "stationary" and req.road == "random" else 0.0
    return steps * max(1.0, n / 40) + n**2 / 2 + stationary


def _duration(req) -> float:
    """The CLI's default: 3 s over the bump, 10 s on the random road."""
    if req.duration is not None:
        return req.duration
    return 3.0 if req.road == "bump" else 10.0


def _road(req):
    """As ``--road``, ``--road-class``, ``--bump-height``, ``--bump-length`` and
    ``--bump-side`` of ``simulate --vehicle FILE``."""
    with fields_of(type(req)):
        if req.road == "bump":
            return Bump(height=req.bump_height, length=req.bump_length,
                        speed_kmh=req.speed_kmh, side=req.bump_side)
        return RandomRoad(req.road_class, req.speed_kmh)


def _reruns(req) -> bool:
    """Whether car 0 runs again for its time series: a batch of more than one car keeps
    statistics only (the series of every car would cost memory for nothing)."""
    return req.series and req.samples > 1


def work_of(req, car: HalfCar | FullCar, runs: int) -> int:
    """Work of a whole-car simulation in quarter-car steps (the work cap's unit), car 0's
    second run for its series included."""
    steps = round((_duration(req) + req.warmup) / req.dt)
    cars = req.samples + (1 if _reruns(req) else 0)
    return int(runs * cars * _car_cost(req, loop_states(req, car), steps))


#: Bytes of one chunk's loop matrices and stationary covariances, at most: the chunk's
#: cars are as many as fit (at least one).
_CHUNK_BYTES = 64 * 2**20


def _chunk(req, car) -> int:
    n = loop_states(req, car)
    return max(1, min(req.samples, 256, _CHUNK_BYTES // (3 * 8 * n * n)))


def bytes_of(req, car: HalfCar | FullCar, runs: int, small: int) -> int:
    """Memory a whole-car simulation needs at its peak: a chunk's loop matrices and
    stationary covariances (three n x n matrices per car), every car's statistics and,
    with ``series``, the full series of car 0 (the caller adds the returned copies)."""
    n = loop_states(req, car)
    recorded = 0
    if req.series:
        steps = round(_duration(req) / req.dt)
        recorded = result_bytes(1, steps, round(req.warmup / req.dt), "series",
                                model=car.model) + 8 * steps
    return small + _chunk(req, car) * 3 * 8 * n * n + runs * req.samples * 1024 + recorded


def analyze(req: AnalyzeRequest, car: HalfCar | FullCar) -> dict:
    """``suspensim analyze --vehicle FILE --json``."""
    ctrl = _controller(req, car)
    noise, actuator = noise_of(req), actuator_of(req)
    with fields_of(AnalyzeRequest):
        return to_jsonable(body_analysis_summary(
            req.controller, ctrl, RandomRoad(req.road_class, req.speed_kmh), car=car,
            dt=req.dt, tracks=req.tracks, noise=noise, actuator=actuator))


def frequency(req: FrequencyRequest, car: HalfCar | FullCar) -> dict:
    """``suspensim frequency --vehicle FILE --json``, each controller with its settings."""
    if req.road_input != "height":
        raise RequestError(f"road_input: a {car.model} car's response is per m of road height",
                           ("road_input",))
    specs = req.controllers
    if "controllers" not in req.model_fields_set:
        # the default ones that run on a whole car (the CLI's passive and lqr so far)
        specs = [s for s in specs if s.controller in BODY_CONTROLLERS]
    ctrls = {}
    for i, spec in enumerate(specs):
        if spec.controller in ctrls:
            raise RequestError(f"controllers must be distinct; got {spec.controller!r} twice",
                               ("controllers", i, "controller"))
        ctrls[spec.controller] = _controller(spec, car, ("controllers", i))
    speed = DEFAULT_FREQUENCY_SPEED_KMH if req.speed_kmh is None else req.speed_kmh
    with fields_of(FrequencyRequest):
        f = frequency_grid(req.fmin, req.fmax, req.points)
        return to_jsonable(body_frequency_summary(ctrls, f, car=car, speed_kmh=speed,
                                                  tracks=req.tracks, dt=req.dt))


def _run(name: str, ctrl, req: Scenario, car, progress, max_series_points: int) -> dict:
    """``simulate --vehicle FILE --json`` and, with ``series``, the series of car 0 by
    signal name: of the batch itself when it is one car, else of car 0 run again (the
    same car, road and noise: they depend on the seed and the car's index only)."""
    road = _road(req)
    duration = _duration(req)
    noise, actuator = noise_of(req), actuator_of(req)
    options = dict(car=car, duration=duration, dt=req.dt, noise=noise, actuator=actuator,
                   comfort=req.comfort, seed=req.seed, instant=req.instant,
                   ranges=None if req.no_uncertainty else BodyMassRanges(),
                   warmup=req.warmup, allow_unstable=req.allow_unstable, start=req.start,
                   tracks=req.tracks, chunk_size=_chunk(req, car), progress=progress)
    whole = req.series and not _reruns(req)
    with fields_of(type(req)):
        result = simulate(ctrl, road, samples=req.samples,
                          record="series" if whole else "stats", **options)
        payload = body_simulation_summary(name, ctrl, result, road=road, samples=req.samples,
                                          seed=req.seed, duration=duration, dt=req.dt)
        if req.series:
            first = result if whole else simulate(ctrl, road, samples=1, record="series",
                                                  **options)
            payload.update(series_payload(first, max_series_points))
    return payload


def simulate_one(req: SimulateRequest, car: HalfCar | FullCar, *,
                 max_series_points: int = 20_000) -> dict:
    """``suspensim simulate --vehicle FILE --json``, with ``series`` (the default) plus
    ``time``, ``series`` (car 0's, every signal by name, decimated to
    ``max_series_points``) and ``series_stride``, as the quarter car's."""
    refuse_not_yet(req, car)
    ctrl = _controller(req, car)
    return to_jsonable(_run(req.controller, ctrl, req, car, None, max_series_points))


def compare_controllers(req: CompareRequest, car: HalfCar | FullCar, *,
                        max_series_points: int = 20_000,
                        progress: Callable[[int], None] | None = None) -> dict:
    """Every controller of ``req`` on the same whole cars and roads (same seed), with the
    improvement over passive of every output that ``analyze`` reports it for."""
    refuse_not_yet(req, car)
    names = [s.controller for s in req.controllers]
    for i, name in enumerate(names):
        if names.count(name) > 1:
            raise RequestError(f"controllers must be distinct; got {name!r} "
                               f"{names.count(name)} times", ("controllers", i, "controller"))
    specs = list(req.controllers)
    added = "passive" not in names
    if added:
        specs.append(ControllerSpec(controller="passive"))
    ctrls = [_controller(s, car, ("controllers", i)) for i, s in enumerate(specs)]
    results = {s.controller: _run(s.controller, c, req, car, progress, max_series_points)
               for s, c in zip(specs, ctrls)}
    base = results["passive"]
    keys = _body_performance(base["rms"])
    table = {name: {k: improvement(r["rms"][k], base["rms"][k]) for k in keys}
             for name, r in results.items()}
    return to_jsonable({"results": results, "improvement_over_passive": table,
                        "passive_baseline_added": added})

