"""The web layer's calls into the core: one request model in, one JSON-ready dict out."""

from __future__ import annotations

import math
import re
from collections.abc import Callable

from ..analysis import closed_loop_poles, stationary_stats
from ..controllers import FSLQR, fslqr_design, lqr_design, make_controller
from ..metrics import improvement, within_limits
from ..signals import METRICS, PERFORMANCE
from ..roads import Bump, RandomRoad
from ..sensors import SensorNoise
from ..comfort import WK_MAX_DT
from ..simulation import simulate
from ..vehicle import PAPER_VEHICLE, ParameterRanges, QuarterCar
from .._checks import SuspensionError, to_jsonable
from .models import (
    AnalyzeRequest,
    CompareRequest,
    ControllerSpec,
    FSLQRDesignRequest,
    LQRDesignRequest,
    NoiseFields,
    Scenario,
    SimulateRequest,
    VehicleFields,
)

__all__ = [
    "RequestError",
    "message_of",
    "loc_of",
    "vehicle_of",
    "ranges_of",
    "noise_of",
    "road_of",
    "duration_of",
    "steps_of",
    "cars_of",
    "work_of",
    "design_lqr",
    "design_fslqr",
    "analyze",
    "compare_controllers",
    "simulate_one",
]

class RequestError(SuspensionError):
    """A refused request that knows which field of it is at fault.

    Parameters
    ----------
    message : str
    loc : tuple
        Path of the field in the request body, e.g. ``("controllers", 1, "weights")``.
    """

    def __init__(self, message: str, loc: tuple = ()):
        super().__init__(message)
        self.loc = tuple(loc)


_FIELDS = (set(CompareRequest.model_fields) | set(ControllerSpec.model_fields)
           | set(FSLQRDesignRequest.model_fields))


def message_of(exc: ValueError) -> str:
    """What to tell the client: the core's message, or what failed numerically."""
    if isinstance(exc, SuspensionError):
        return str(exc)
    # e.g. LinAlgError: a request inside the model bounds that the numerics cannot take
    return f"the request could not be computed: {exc}"


def loc_of(exc: ValueError) -> tuple:
    """The request field at fault: a RequestError's own, or the one its message starts
    with ("speed_kmh must be > 0; ..."), else none."""
    if isinstance(exc, RequestError):
        return exc.loc
    match = re.match(r"[A-Za-z_]+", str(exc))
    return (match.group(0),) if match and match.group(0) in _FIELDS else ()


#: Metrics whose improvement over passive Table 4 reports (the force has none).
#: Progress updates per controller: enough for a smooth bar, few enough to cost nothing.
_PROGRESS_STEPS = 20


def vehicle_of(req: VehicleFields) -> QuarterCar:
    return PAPER_VEHICLE.replace(ms=req.ms, mu=req.mu, ks=req.ks, cs=req.cs, kt=req.kt,
                                 ct=req.ct, z_max=req.z_max)


def ranges_of(req: Scenario) -> ParameterRanges | None:
    """The mass ranges of the Monte Carlo, or None with ``no_uncertainty``."""
    if req.no_uncertainty:
        return None
    try:
        return ParameterRanges(ms=tuple(req.ms_range), mu=tuple(req.mu_range))
    except SuspensionError as exc:
        field = "mu_range" if str(exc).startswith("mu") else "ms_range"
        raise RequestError(f"{field}: {exc}", (field,)) from None


def noise_of(req: NoiseFields) -> SensorNoise:
    return SensorNoise(req.travel_noise, req.acc_noise, enabled=not req.no_noise)


def road_of(req: Scenario):
    if req.road == "bump":
        return Bump(height=req.bump_height, length=req.bump_length, speed_kmh=req.speed_kmh)
    return RandomRoad(req.road_class, req.speed_kmh)


def duration_of(req: Scenario) -> float:
    """The CLI's default: 3 s over the bump, 10 s on the random road."""
    if req.duration is not None:
        return req.duration
    return 3.0 if req.road == "bump" else 10.0


def steps_of(req: Scenario) -> int:
    """Time steps of one car, warm-up included."""
    return int(round((duration_of(req) + req.warmup) / req.dt))


def _specs(req: CompareRequest) -> tuple[list[ControllerSpec], bool]:
    names = [s.controller for s in req.controllers]
    for i, name in enumerate(names):
        if names.count(name) > 1:
            raise RequestError(f"controllers must be distinct; got {name!r} "
                               f"{names.count(name)} times", ("controllers", i, "controller"))
    specs = list(req.controllers)
    # improvement over passive needs the passive car on the same roads (Table 4)
    added = "passive" not in names
    if added:
        specs.append(ControllerSpec(controller="passive"))
    return specs, added


def cars_of(req: CompareRequest | SimulateRequest) -> int:
    """Cars a request simulates: samples per run, plus the first car's time series."""
    runs = len(_specs(req)[0]) if isinstance(req, CompareRequest) else 1
    extra = 1 if req.series and req.samples > 1 else 0
    return runs * (req.samples + extra)


def work_of(req: CompareRequest | SimulateRequest) -> int:
    """Car-steps a request costs, the quantity that the work cap limits."""
    return cars_of(req) * steps_of(req)


def _poles(poles) -> list[list[float]]:
    return [[float(p.real), float(p.imag)] for p in poles]


def design_lqr(req: LQRDesignRequest) -> dict:
    """``suspensim design lqr --json``."""
    d = lqr_design(vehicle_of(req), req.weights)
    return to_jsonable({"controller": "lqr", "weights": list(d.weights), "gain": d.gain,
                        "closed_loop_poles": _poles(d.poles)})


def design_fslqr(req: FSLQRDesignRequest) -> dict:
    """``suspensim design fslqr --json``."""
    car = vehicle_of(req)
    d = fslqr_design(car, lower=req.lower, upper=req.upper, seed=req.seed, starts=req.starts)
    return to_jsonable({
        "controller": "fslqr", "weights": list(d.weights), "gain": d.gain,
        "closed_loop_poles": _poles(d.poles), "objective": d.objective,
        "constraint_residual": d.constraint_residual,
        "law_poles": _poles(closed_loop_poles(FSLQR(d.gain, car), car=car)),
        "lower": list(d.lower), "upper": list(d.upper), "seed": d.seed,
        "starts": d.starts, "feasible_starts": d.feasible_starts,
    })


def analyze(req: AnalyzeRequest) -> dict:
    """``suspensim analyze --json``, plus the closed-loop poles."""
    car = vehicle_of(req)
    ctrl = make_controller(req.controller, car, weights=req.weights, gains=req.gains)
    road = RandomRoad(req.road_class, req.speed_kmh)
    noise = noise_of(req)
    stats = stationary_stats(ctrl, road, car=car, noise=noise, dt=req.dt).mean_rms()
    passive = stationary_stats(make_controller("passive", car), road, car=car, noise=noise,
                               dt=req.dt).mean_rms()
    return to_jsonable({
        "controller": req.controller, "road_class": req.road_class,
        "speed_kmh": req.speed_kmh, "noise": noise.enabled,
        "rms": {k: stats[k] for k in METRICS},
        "improvement_over_passive": {k: improvement(stats[k], passive[k]) for k in PERFORMANCE},
        **ctrl.describe(),
        "closed_loop_poles": _poles(closed_loop_poles(ctrl, car=car, dt=req.dt)),
    })


def _controller(index: int, spec: ControllerSpec, car: QuarterCar):
    try:
        return make_controller(spec.controller, car, weights=spec.weights, gains=spec.gains)
    except SuspensionError as exc:
        field = next((f for f in ("weights", "gains") if str(exc).startswith(f)), "controller")
        raise RequestError(f"{spec.controller}: {exc}", ("controllers", index, field)) from None


def _run(spec: ControllerSpec, req: Scenario, car: QuarterCar, ctrl, *,
         max_series_points: int, progress: Callable[[int], None] | None) -> dict:
    options = dict(car=car, duration=duration_of(req), dt=req.dt, seed=req.seed,
                   noise=noise_of(req), ranges=ranges_of(req), warmup=req.warmup,
                   allow_unstable=req.allow_unstable, progress=progress)
    road = road_of(req)
    whole = req.series and req.samples == 1
    # as the CLI's default, where the time step resolves the Wk band
    comfort = req.dt <= WK_MAX_DT
    result = simulate(ctrl, road, samples=req.samples, record="series" if whole else "stats",
                      chunk_size=max(1, math.ceil(req.samples / _PROGRESS_STEPS)),
                      comfort=comfort, **options)
    rms, peak = result.mean_rms(), result.mean_peak()
    payload = {
        "controller": spec.controller, "road": req.road, "samples": req.samples,
        "seed": req.seed, "duration": duration_of(req), "dt": req.dt,
        "rms": {k: rms[k] for k in METRICS}, "peak": {k: peak[k] for k in METRICS},
        "within_limits": within_limits(result.peak["swsc"][result.ok],
                                       result.peak["dtlc"][result.ok]),
        "diverged": int((~result.ok).sum()),
        **ctrl.describe(),
    }
    if req.road == "random":
        payload.update(road_class=req.road_class, speed_kmh=req.speed_kmh)
    if comfort:
        payload["comfort"] = result.comfort().summary(result.ok)
    payload["closed_loop_poles"] = _poles(closed_loop_poles(ctrl, car=car, dt=req.dt))
    if req.series:
        # car 0 of the batch: its masses, road and noise depend on (seed, 0) only
        first = result if whole else simulate(ctrl, road, samples=1, record="series", **options)
        stride = max(1, math.ceil(first.time.shape[0] / max_series_points))
        payload["time"] = first.time[::stride]
        payload["series"] = {k: v[0, ::stride] for k, v in first.signals.items()}
        payload["series_stride"] = stride
    return payload


def compare_controllers(req: CompareRequest, *, max_series_points: int = 20_000,
                        progress: Callable[[int], None] | None = None) -> dict:
    """Every controller of ``req`` on the same cars, roads and noise, and Table 4.

    ``progress`` is called with the number of cars finished (the first car's time series
    counts as one more car per controller when ``samples > 1``).
    """
    car = vehicle_of(req)
    ranges_of(req)
    specs, added = _specs(req)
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
    """``suspensim simulate --json`` plus the first car's time series."""
    car = vehicle_of(req)
    ctrl = make_controller(req.controller, car, weights=req.weights, gains=req.gains)
    return to_jsonable(_run(req, req, car, ctrl, max_series_points=max_series_points,
                            progress=None))
