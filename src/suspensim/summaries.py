"""The summaries of designs, analyses, simulations and frequency responses that the faces print.

The command line (``--json``) and the web app return the same payloads; this module
builds them once. Values are plain Python and NumPy numbers, NaN where a car diverged:
pass them through :func:`suspensim._checks.to_jsonable` to serialise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from ._checks import SuspensionError, UnstableDesignError
from .actuator import Actuator
from .dampers import SemiActiveDamper
from .analysis import closed_loop_poles, discrete_poles, stationary_stats
from .bodies import FullCar, HalfCar, model_of, state_space
from .bodyloop import WheelbaseDelay, body_closed_loop, check_tracks, stationary_rms
from .bodyloop import frequency_response as frequency_response_of_car
from .bodysim import body_description, body_law, exact_body_rms
from .controllers import CONTROLLER_NAMES, FSLQR, make_controller
from .controllers.base import Controller
from .controllers.h2 import H2Design, H2FSLQR, StaticOutputFeedback
from .controllers.robust import RobustFSLQR, worst_case_margin
from .frequency import FrequencyResponse, frequency_response, invariant_frequencies
from .metrics import improvement, within_limits
from .modes import modes
from .roads import Bump, RandomRoad
from .sensors import NO_NOISE, SensorNoise
from .signals import DAMPER_OUTPUTS, LIMIT_EVENTS, METRICS, PERFORMANCE
from .vehicle import ParameterRanges, QuarterCar, RelativeRanges, VehicleBatch, resolve_ranges

__all__ = [
    "pole_pairs",
    "discrete_pole_records",
    "lqr_design_summary",
    "body_lqr_design_summary", "fslqr_design_summary",
    "h2_controller",
    "h2_design_summary",
    "robust_margins",
    "analysis_summary",
    "simulation_summary",
    "frequency_responses",
    "frequency_summary",
    "modes_summary",
    "body_analysis_summary",
    "body_simulation_summary",
    "body_frequency_summary",
]

_IDEAL = Actuator()


def pole_pairs(poles) -> list[list[float]]:
    """Complex poles as ``[[real, imag], ...]``, 1/s."""
    return [[float(p.real), float(p.imag)] for p in poles]


def discrete_pole_records(z, dt: float) -> list[dict]:
    """Discrete poles ``z`` as a reader needs them: z, |z|, angle and what the mode does.

    Parameters
    ----------
    z : array_like of complex
        Discrete poles of a loop sampled every ``dt`` s.
    dt : float

    Returns
    -------
    list of dict
        Per pole ``z`` (``[re, im]``), ``magnitude``, ``angle_deg``, ``frequency_hz`` (the
        mode's oscillation frequency, ``|angle| / (2 pi dt)``, never above ``1 / (2 dt)``),
        ``decay_rate`` (``-ln|z| / dt``, 1/s; None at z = 0), ``damping`` (the damping ratio
        of ``ln(z) / dt``; None where no continuous pole pair corresponds), ``kind``
        ("oscillatory", "real", "alternating" or "deadbeat") and a ``note`` in words
        (None for the first two kinds).
    """
    nyquist = 0.5 / dt
    records = []
    for p in np.asarray(z, dtype=complex):
        magnitude, angle = abs(p), float(np.angle(p))
        if magnitude == 0.0:
            kind, damping, decay = "deadbeat", None, None
            note = "z = 0: the mode is gone after one step (a pure delay of the law)"
        elif p.real < 0.0 and abs(p.imag) <= 1e-12 * magnitude:
            kind, damping, decay = "alternating", None, -np.log(magnitude) / dt
            angle = np.pi  # exactly: the mode is at half the sampling frequency
            angle = np.pi
            note = (f"negative real z: the mode changes sign every step, an oscillation at "
                    f"half the sampling frequency ({nyquist:.4g} Hz) that shrinks to "
                    f"{magnitude:.3g} of itself per step; no continuous-time pole pair "
                    f"corresponds, ln(z)/dt is {np.log(magnitude) / dt:.4g} + j pi/dt")
        else:
            sigma, omega = np.log(magnitude), abs(angle)
            kind = "oscillatory" if omega > 0.0 else "real"
            radius = np.hypot(sigma, omega)  # 0 only for an integrator at z = 1
            damping = -sigma / radius if radius > 0.0 else None
            decay, note = -sigma / dt, None
        records.append({
            "z": [float(p.real), float(p.imag)], "magnitude": float(magnitude),
            "angle_deg": float(np.degrees(angle)),
            "frequency_hz": float(abs(angle) / (2.0 * np.pi * dt)),
            "decay_rate": None if decay is None else float(decay),
            "damping": None if damping is None else float(damping),
            "kind": kind, "note": note,
        })
    return records


def _loop_poles(controller: Controller, car: QuarterCar, dt: float) -> list[list[float]]:
    return pole_pairs(closed_loop_poles(controller, car=car, dt=dt))


def _loop_discrete_poles(controller: Controller, car: QuarterCar, dt: float) -> list[dict]:
    return discrete_pole_records(discrete_poles(controller, car=car, dt=dt), dt)


def lqr_design_summary(design) -> dict:
    """``design lqr``: the weights, the gain (eq. 12) and the poles of the full-state loop.

    Parameters
    ----------
    design : LQRDesign
        From :func:`suspensim.controllers.lqr_design`.
    """
    return {"controller": "lqr", "weights": list(design.weights), "gain": design.gain.tolist(),
            "closed_loop_poles": pole_pairs(design.poles)}


def body_lqr_design_summary(design, car: HalfCar | FullCar) -> dict:
    """``design lqr`` of a half or a full car: the weights and the gain by name.

    ``gain[force][state]`` is the force at that corner (N) per unit of that state
    (:func:`~suspensim.bodies.state_space`'s names; ``u = -K x``), ``weights`` every output
    that has one, ``closed_loop_poles`` the full-state loop's (the full car's road-warp
    integrator, which no force moves, left out).

    Parameters
    ----------
    design : BodyLQRDesign
        From :func:`suspensim.controllers.body_lqr.body_lqr_design` on ``car``.
    """
    ss = state_space(car)
    return {"controller": "lqr", "model": car.model, "weights": dict(design.weights),
            "gain": {force: dict(zip(ss.states, row.tolist()))
                     for force, row in zip(ss.inputs, design.gain)},
            "closed_loop_poles": pole_pairs(design.poles)}


def fslqr_design_summary(design, car: QuarterCar) -> dict:
    """``design fslqr``: the optimised weights (eq. 15-18) and the poles of the eq. 22 law.

    ``law_poles`` are ln(z)/dt at 1 ms, ``discrete_poles`` the same poles as z
    (:func:`discrete_pole_records`).

    Parameters
    ----------
    design : FSLQRDesign
        From :func:`suspensim.controllers.fslqr_design` on ``car``.
    car : QuarterCar
        The car of the design, on which the law's poles are computed (at 1 ms).
    """
    return {
        "controller": "fslqr", "weights": list(design.weights), "gain": design.gain.tolist(),
        "closed_loop_poles": pole_pairs(design.poles), "objective": design.objective,
        "constraint_residual": design.constraint_residual,
        "law_poles": _loop_poles(FSLQR(design.gain, car), car, 1e-3),
        "discrete_poles": _loop_discrete_poles(FSLQR(design.gain, car), car, 1e-3),
        "lower": list(design.lower), "upper": list(design.upper), "seed": design.seed,
        "starts": design.starts, "feasible_starts": design.feasible_starts,
    }


def h2_controller(design: H2Design, car: QuarterCar, *, robust: bool = False) -> Controller:
    """The law of an H2 (or, with ``robust``, a robust) design on ``car``."""
    if design.structure == "output":
        return StaticOutputFeedback(design.gains, design.gain_names, design)
    return (RobustFSLQR if robust else H2FSLQR)(design.gain, car, design)


def h2_design_summary(name: str, design: H2Design, car: QuarterCar, *,
                      robust: bool = False) -> dict:
    """``design h2`` / ``design robust``: the design's record and its closed-loop poles.

    ``closed_loop_poles`` are ln(z)/dt at 1 ms, ``discrete_poles`` the same poles as z.

    Parameters
    ----------
    name : {"h2", "robust"}
    design : H2Design
    car : QuarterCar
        The nominal car of the design, on which the poles are computed (at 1 ms).
    robust : bool
        Whether the law is the robust family's.
    """
    ctrl = h2_controller(design, car, robust=robust)
    return {"controller": name, "weights": list(design.weights), "gain": design.gain.tolist(),
            "closed_loop_poles": _loop_poles(ctrl, car, 1e-3),
            "discrete_poles": _loop_discrete_poles(ctrl, car, 1e-3), **design.to_dict()}


def robust_margins(controller: Controller, car: QuarterCar, ranges: ParameterRanges, *,
                   grid: int, dt: float) -> dict[str, dict]:
    """Worst-case stability margin over the ranges of ``controller`` (as ``"robust"``) and
    of every other registered controller at its default design for ``car``."""
    margins = {"robust": worst_case_margin(controller, car, ranges, grid=grid, dt=dt).to_dict()}
    for name in CONTROLLER_NAMES:
        if name != "robust":
            margins[name] = worst_case_margin(make_controller(name, car), car, ranges,
                                              grid=grid, dt=dt).to_dict()
    return margins


def _describe_into(payload: dict, controller: Controller) -> None:
    """Add the controller's description to ``payload`` without overwriting its own keys.

    A description key the payload already has with another value becomes ``design_<key>``:
    LQG's ``noise`` (the sensor noise std it was designed for) is ``design_noise``, and
    ``noise`` stays the payload's flag (whether the sensors were noisy).
    """
    _merge_description(payload, controller.describe())


def _merge_description(payload: dict, description: dict) -> None:
    """:func:`_describe_into` of a description already made (a whole car's)."""
    for key, value in description.items():
        if key not in payload:
            payload[key] = value
        elif payload[key] != value:
            payload[f"design_{key}"] = value


def analysis_summary(name: str, controller: Controller, road: RandomRoad, *,
                     car: QuarterCar, noise: SensorNoise, dt: float,
                     actuator: Actuator = _IDEAL, poles: bool = False,
                     ranges: ParameterRanges | RelativeRanges | None = None,
                     damper: SemiActiveDamper | None = None) -> dict:
    """``analyze``: exact stationary RMS and the improvement over passive on the same road.

    Parameters
    ----------
    name : str
        The controller's name as the request gave it.
    controller : Controller
    road : RandomRoad
    car, noise, dt, actuator
        As :func:`suspensim.analysis.stationary_stats`; the passive baseline runs on the
        same car, road, noise and time step with an ideal actuator.
    poles : bool
        Add ``closed_loop_poles`` (car and controller, ln(z)/dt, 1/s) and
        ``discrete_poles`` (the same poles as z, :func:`discrete_pole_records`).
    ranges : ParameterRanges or RelativeRanges, optional
        Mass ranges about ``car``: add the exact RMS of each corner car of the ranges
        (the law designed on ``car``) and the worst corner of each metric.

    Returns
    -------
    dict
        ``controller``, ``road_class``, ``speed_kmh``, ``noise``, ``rms`` (of
        :data:`~suspensim.signals.METRICS`, the nominal car), ``improvement_over_passive``
        (of :data:`~suspensim.signals.PERFORMANCE`, %), the controller's description,
        ``actuator`` when it is not ideal; with ``ranges``, ``ranges`` (kg), ``corners``
        (``ms``, ``mu``, ``rms`` of each corner car) and ``worst_corner`` (per metric the
        largest RMS over the corners and its car).

    Raises
    ------
    SuspensionError
        For a nonlinear setting (a ``damper``, a semi-active law, a force or rate limit):
        the exact statistics are those of a linear loop.
    """
    if damper is not None:
        raise SuspensionError("a semi-active damper makes the closed loop nonlinear, so the "
                              "exact stationary statistics do not apply; simulate it",
                              argument="damper")
    exact = stationary_stats(controller, road, car=car, noise=noise, dt=dt,
                             actuator=actuator)
    stats = exact.mean_rms()
    at_samples = {k: float(np.mean(v)) for k, v in exact.rms_samples.items()}
    passive = stationary_stats(make_controller("passive", car), road, car=car, noise=noise,
                               dt=dt).mean_rms()
    payload = {
        "controller": name, "road_class": road.road_class, "speed_kmh": road.speed_kmh,
        "noise": noise.enabled, "rms": {k: stats[k] for k in METRICS},
        "rms_instant": exact.instant, "rms_at_samples": {k: at_samples[k] for k in METRICS},
        "improvement_over_passive": {k: improvement(stats[k], passive[k]) for k in PERFORMANCE},
    }
    _describe_into(payload, controller)
    if not actuator.ideal:  # the paper's ideal actuator keeps the payload as it was
        payload["actuator"] = actuator.describe()
    if poles:
        payload["closed_loop_poles"] = _loop_poles(controller, car, dt)
        payload["discrete_poles"] = _loop_discrete_poles(controller, car, dt)
    resolved = resolve_ranges(ranges, car)
    if resolved is not None:
        payload.update(_corner_summary(controller, road, car, resolved, noise=noise, dt=dt,
                                       actuator=actuator))
    return payload


def _ranges_dict(ranges: ParameterRanges | None) -> dict | None:
    """The mass ranges in kg, None for a mass (or a Monte Carlo) kept nominal."""
    if ranges is None:
        return None
    return {m: None if getattr(ranges, m) is None else list(getattr(ranges, m))
            for m in ("ms", "mu")}


def _corner_summary(controller: Controller, road: RandomRoad, car: QuarterCar,
                    ranges: ParameterRanges, *, noise: SensorNoise, dt: float,
                    actuator: Actuator) -> dict:
    """The exact RMS of the law designed on ``car`` on each corner car of ``ranges``."""
    corners = []
    for corner in ranges.corners(car):
        stats = stationary_stats(controller, road, car=corner, noise=noise, dt=dt,
                                 actuator=actuator).mean_rms()
        corners.append({"ms": corner.ms, "mu": corner.mu,
                        "rms": {k: stats[k] for k in METRICS}})
    worst = {k: max(corners, key=lambda c, k=k: c["rms"][k]) for k in METRICS}
    return {"ranges": _ranges_dict(ranges), "corners": corners,
            "worst_corner": {k: {"rms": c["rms"][k], "ms": c["ms"], "mu": c["mu"]}
                             for k, c in worst.items()}}


def simulation_summary(name: str, controller: Controller, result, *, road, samples: int,
                       seed: int, duration: float, dt: float, actuator: Actuator = _IDEAL,
                       comfort: bool, car: QuarterCar | None = None) -> dict:
    """``simulate``: mean RMS and peaks over the cars, limits, divergence and comfort.

    Parameters
    ----------
    name, controller
        As for :func:`analysis_summary`.
    result : SimulationResult
        Of ``controller`` on ``road`` (a Bump or a RandomRoad) with the settings
        ``samples``, ``seed``, ``duration``, ``dt``, ``actuator`` and ``comfort``.
    car : QuarterCar, optional
        With it, add ``closed_loop_poles`` and ``discrete_poles`` of the nominal car at
        ``dt``.

    Returns
    -------
    dict
        ``controller``, ``road``, ``samples``, ``seed``, ``duration``, ``dt``, ``rms`` and
        ``peak`` (of :data:`~suspensim.signals.METRICS`, means over the cars that did not
        diverge, NaN when none is left; the RMS over all time, the peaks at the samples),
        ``rms_instant``, ``rms_at_samples``, ``within_limits`` (no car diverged, and SWSc and
        DTLc below 1 on every car), ``diverged`` (cars whose signals left the floating-point
        range), ``unstable`` (cars whose closed loop has spectral radius >= 1, simulated
        with ``allow_unstable``), ``cars_in_mean`` (cars the means are over), ``ranges``
        (kg, None when the masses stay nominal), the controller's description, ``start``
        ("stationary" or "rest"); on a random road ``road_class``, ``speed_kmh``, and, when
        the loop is linear and stable for every car, ``exact_rms`` (the mean over the same
        cars of their exact stationary RMS) and ``relative_error`` (``rms / exact_rms - 1``:
        the Monte Carlo's sampling error, plus the warm-up bias of a start at rest);
        ``actuator`` when not ideal,
        ``comfort`` (ISO 2631-1) when computed; with a semi-active damper ``damper``
        (its settings) and ``damper_rms``, ``damper_peak`` of
        :data:`~suspensim.signals.DAMPER_OUTPUTS`; with bump stops or tyre lift-off
        ``bump_stop_hits`` (over all the cars), ``peak_stop_force`` (N, the largest),
        ``lift_off_fraction`` (share of the samples with the wheel off the ground, mean
        over the cars) and ``longest_flight`` (s, the longest), ``bump_stops`` (their
        settings); ``lift_off`` always (whether the tyre could leave the road).
    """
    rms, peak = result.mean_rms(), result.mean_peak()
    diverged = int((~result.ok).sum())
    payload = {
        "controller": name, "road": road.kind, "samples": samples, "seed": seed,
        "duration": duration, "dt": dt, "start": result.settings.get("start", "rest"),
        "rms": {k: rms[k] for k in METRICS}, "peak": {k: peak[k] for k in METRICS},
        "rms_instant": result.instant,
        "rms_at_samples": {k: float(np.mean(result.rms_samples[k][result.ok]))
                           if result.ok.any() else math.nan for k in METRICS},
        # a diverged car left every limit behind: it is never within them
        "within_limits": diverged == 0 and within_limits(result.peak["swsc"],
                                                         result.peak["dtlc"]),
        "diverged": diverged,
        "unstable": int(np.sum(~(result.spectral_radius < 1.0))),
        "cars_in_mean": len(result.ok) - diverged,
        "ranges": _ranges_dict(result.settings["ranges"]),
    }
    _describe_into(payload, controller)
    if isinstance(road, RandomRoad):
        payload.update(road_class=road.road_class, speed_kmh=road.speed_kmh)
        if not road.rational:
            payload["waviness"] = road.waviness
        exact = _exact_rms(controller, result, road)
        if exact is not None:
            payload["exact_rms"] = {k: exact[k] for k in METRICS}
            payload["relative_error"] = {k: rms[k] / exact[k] - 1.0 if exact[k] > 0 else 0.0
                                         for k in METRICS}
    if not actuator.ideal:
        payload["actuator"] = actuator.describe()
    payload.update(_nonlinear_summary(result))
    if comfort:
        payload["comfort"] = result.comfort().summary(result.ok)
    if car is not None:
        payload["closed_loop_poles"] = _loop_poles(controller, car, dt)
        payload["discrete_poles"] = _loop_discrete_poles(controller, car, dt)
    return payload


def _nonlinear_summary(result) -> dict:
    """The damper's and the hard limits' part of :func:`simulation_summary`."""
    s, ok = result.settings, result.ok
    out = {"lift_off": s.get("lift_off", False)}
    if s.get("damper") is not None:
        out["damper"] = s["damper"].describe()
        out["damper_rms"] = {k: float(np.mean(result.rms[k][ok])) if ok.any() else math.nan
                             for k in DAMPER_OUTPUTS}
        out["damper_peak"] = {k: float(np.max(result.peak[k][ok])) if ok.any() else math.nan
                              for k in DAMPER_OUTPUTS}
    if result.limits is not None:
        events = {k: v[ok] for k, v in result.limits.items()}
        reduce = {"bump_stop_hits": np.sum, "peak_stop_force": np.max,
                  "lift_off_fraction": np.mean, "longest_flight": np.max}
        for k in LIMIT_EVENTS:
            v = reduce[k](events[k]) if ok.any() else math.nan
            out[k] = int(v) if k == "bump_stop_hits" and ok.any() else float(v)
        out["bump_stops"] = None if s["bump_stops"] is None else s["bump_stops"].describe()
    return out


def _exact_rms(controller: Controller, result, road: RandomRoad) -> dict[str, float] | None:
    """Mean over the simulated cars of their exact stationary RMS, where one exists.

    None when the loop is not linear (a force limit) or some car is not stable: then the
    Monte Carlo estimate has nothing exact to be compared with; so for a road of waviness
    other than 2 (no rational shaping filter, docs/roads.md).
    """
    s = result.settings
    if not road.rational or not s["actuator"].linear or not np.all(result.spectral_radius < 1.0):
        return None
    # a car that met a stop or left the road was not the linear car
    if s.get("damper") is not None or (result.limits is not None and (
            np.any(result.limits["bump_stop_hits"] > 0)
            or np.any(result.limits["lift_off_fraction"] > 0))):
        return None
    if result.exact_rms is not None:
        # what the stationary start drew from: no second Lyapunov solve
        return {k: float(np.mean(v)) for k, v in result.exact_rms.items()}
    batch = VehicleBatch(s["car"], result.ms, result.mu)
    return stationary_stats(controller, road, car=s["car"], batch=batch, noise=s["noise"],
                            dt=s["dt"], actuator=s["actuator"]).mean_rms()


def frequency_responses(controllers: Sequence[str] | Mapping[str, Controller], frequency_hz, *,
                        car: QuarterCar, dt: float, road_input: str,
                        instant: str = "continuous") -> dict[str, FrequencyResponse]:
    """The closed-loop response of each controller: of each name at its default design for
    ``car``, or of each controller of a mapping from its name; the continuous output's
    fundamental or the samples' (``instant``)."""
    if not isinstance(controllers, Mapping):
        controllers = {n: make_controller(n, car) for n in controllers}
    return {n: frequency_response(c, frequency_hz, car=car, dt=dt, road_input=road_input,
                                  instant=instant)
            for n, c in controllers.items()}


def frequency_summary(responses: Mapping[str, FrequencyResponse], car: QuarterCar) -> dict:
    """``frequency``: the magnitudes of every response and the car's invariant points.

    Parameters
    ----------
    responses : dict of str to FrequencyResponse
        On one frequency grid and one road input.
    car : QuarterCar
    """
    first = next(iter(responses.values()))
    return {"frequency_hz": first.frequency_hz, "road_input": first.road_input,
            "invariant_frequencies_hz": invariant_frequencies(car),
            "instant": first.instant,
            "magnitude": {n: {k: np.abs(v) for k, v in r.response.items()}
                          for n, r in responses.items()}}


def modes_summary(car) -> dict:
    """``modes``: the passive car's modes, sorted by frequency (:func:`~suspensim.modes.modes`).

    ``{"model": ..., "modes": [{"name", "frequency_hz", "damping_ratio",
    "undamped_frequency_hz"}, ...]}`` for a quarter, half or full car.
    """
    return {"model": model_of(car), "modes": [m.to_dict() for m in modes(car)]}


def _body_performance(names) -> list[str]:
    """The whole car's outputs whose improvement over passive is reported: every output
    but the forces, the sensors' copies and the road heights."""
    skip = ("force", "travel_measured", "acc_measured", "road_height")
    return [k for k in names if not any(k == p or k.startswith(p + "_") for p in skip)]


def _body_outputs(names) -> list[str]:
    """The whole car's outputs that the payloads report (not the road under the wheels)."""
    return [k for k in names if not k.startswith("road_height")]


def body_analysis_summary(name: str, controller: Controller, road: RandomRoad, *,
                          car: HalfCar | FullCar, dt: float, tracks: str = "independent",
                          noise: SensorNoise = NO_NOISE, actuator: Actuator = _IDEAL
                          ) -> dict:
    """``analyze`` of a half or a full car: exact stationary RMS over all time and at the
    samples, keyed by signal name, and the improvement over passive on the same road.

    The law is :func:`~suspensim.bodysim.body_law`'s, on the loop of
    :func:`~suspensim.bodyloop.body_closed_loop` with ``noise`` on every sensor and
    ``actuator``; the passive baseline runs on the same car, road and noise with an ideal
    actuator.

    Returns
    -------
    dict
        ``controller``, ``model``, ``road_class``, ``speed_kmh``, ``tracks``, ``dt``,
        ``noise``, ``rms`` (every output of the car: ``swsc_fl``, ..., ``acc``,
        ``pitch_acc``, ..., the measured signals; over all time), ``rms_instant``
        ("continuous"), ``rms_at_samples`` (the same at the samples),
        ``improvement_over_passive`` (%, every output but the forces and the sensors'
        copies), ``wheelbase_delay`` (``steps`` of dt and the interpolated
        ``fraction``), ``actuator`` when it is not ideal, and the controller's description.
    """
    law = body_law(controller, car, dt)
    loop = body_closed_loop(car, road, dt=dt, law=law, noise=noise, actuator=actuator,
                            tracks=tracks)
    exact, at_samples = stationary_rms(loop), stationary_rms(loop, "samples")
    passive = stationary_rms(body_closed_loop(car, road, dt=dt, noise=noise, tracks=tracks))
    delay = WheelbaseDelay.of(car.wheelbase, road.speed, dt)
    payload = {
        "controller": name, "model": car.model, "road_class": road.road_class,
        "speed_kmh": road.speed_kmh, "tracks": check_tracks(tracks), "dt": dt,
        "noise": noise.enabled, "rms": {k: exact[k] for k in _body_outputs(exact)},
        "rms_instant": "continuous",
        "rms_at_samples": {k: at_samples[k] for k in _body_outputs(exact)},
        "improvement_over_passive": {k: improvement(exact[k], passive[k])
                                     for k in _body_performance(exact)},
        "wheelbase_delay": {"steps": delay.steps, "fraction": delay.fraction},
    }
    _merge_description(payload, body_description(controller, car, dt))
    if not actuator.ideal:
        payload["actuator"] = actuator.describe()
    return payload


def body_simulation_summary(name: str, controller: Controller, result, *,
                            road: RandomRoad | Bump, samples: int, seed: int,
                            duration: float, dt: float) -> dict:
    """``simulate`` of a half or a full car: the mean RMS and peaks over the cars, keyed by
    signal name, beside the exact RMS of the same cars.

    Returns
    -------
    dict
        ``controller``, ``model``, ``road``, ``road_class`` (a random road) or
        ``bump_height``, ``bump_length``, ``bump_side`` (a bump), ``speed_kmh``,
        ``tracks``, ``samples``, ``seed``, ``duration``, ``dt``, ``start``, ``noise``,
        ``rms`` (means over the cars that did not diverge, at ``rms_instant``: over all
        time by default), ``rms_at_samples``, ``peak`` (at the samples), ``exact_rms``
        (mean over the same cars of their exact RMS at the same instant) and
        ``relative_error`` on a random road when every car is stable, ``within_limits``
        (no car diverged, and every corner's SWSc and DTLc peak below 1 on every car),
        ``diverged``, ``unstable``, ``cars_in_mean``, ``actuator`` when not ideal,
        ``comfort`` (ISO 2631-1 of ``acc_weighted``, the heave at the CG) when computed,
        the controller's description.
    """
    s = result.settings
    names = _body_outputs(result.rms)
    rms, peak = result.mean_rms(), result.mean_peak()
    diverged = int((~result.ok).sum())
    corners = s["car"].corners
    limits = all(within_limits(result.peak[f"swsc_{c}"], result.peak[f"dtlc_{c}"])
                 for c in corners)
    ok = result.ok
    payload = {
        "controller": name, "model": s["car"].model, "road": road.kind,
        **({"road_class": road.road_class} if isinstance(road, RandomRoad) else {
            "bump_height": road.height, "bump_length": road.length, "bump_side": road.side}),
        "speed_kmh": road.speed_kmh, "tracks": check_tracks(s["tracks"]),
        "samples": samples, "seed": seed, "duration": duration, "dt": dt,
        "start": s["start"], "noise": s["noise"].enabled, "rms": {k: rms[k] for k in names},
        "rms_instant": result.instant,
        "rms_at_samples": {k: float(np.mean(result.rms_samples[k][ok])) if ok.any()
                           else math.nan for k in names},
        "peak": {k: peak[k] for k in names},
        "within_limits": diverged == 0 and limits, "diverged": diverged,
        "unstable": int(np.sum(~(result.spectral_radius < 1.0))),
        "cars_in_mean": len(result.ok) - diverged,
    }
    if isinstance(road, RandomRoad) and np.all(result.spectral_radius < 1.0):
        if result.exact_rms is not None:
            # what the stationary start drew from: no second Lyapunov solve
            pick = ok if ok.any() else slice(None)
            exact = {k: float(np.mean(v[pick])) for k, v in result.exact_rms.items()}
        else:
            exact = exact_body_rms([c for c, good in zip(s["cars"], ok) if good]
                                   or s["cars"], s["law"], road, dt=dt, tracks=s["tracks"],
                                   noise=s["noise"], actuator=s["actuator"],
                                   comfort=s["comfort"], instant=result.instant)
        payload["exact_rms"] = {k: exact[k] for k in names}
        payload["relative_error"] = {k: rms[k] / exact[k] - 1.0 if exact[k] > 0 else 0.0
                                     for k in names}
    if not s["actuator"].ideal:
        payload["actuator"] = s["actuator"].describe()
    if s["comfort"]:
        payload["comfort"] = result.comfort().summary(ok)
    _merge_description(payload, body_description(controller, s["car"], dt))
    return payload


def body_frequency_summary(controllers: Mapping[str, Controller], frequency_hz, *,
                           car: HalfCar | FullCar, speed_kmh: float,
                           tracks: str = "independent", dt: float = 1e-3,
                           instant: str = "continuous",
                           actuator: Actuator = _IDEAL) -> dict:
    """``frequency`` of a half or a full car: the magnitude of each output per m of road
    height under the front wheel of the left track (the half car's one track), the rear
    wheel meeting it ``(a + b) / V`` later exactly, keyed by controller and signal name.

    Each controller runs its law on the car (:func:`~suspensim.bodysim.body_law`, sampled
    every ``dt``): :func:`~suspensim.bodyloop.frequency_response`, the continuous
    output's fundamental (``instant="continuous"``) or the samples' response."""
    f = np.asarray(frequency_hz, dtype=float)
    speed = speed_kmh / 3.6
    magnitude = {}
    for name, controller in controllers.items():
        try:
            response = frequency_response_of_car(car, body_law(controller, car, dt), speed,
                                                 f, dt=dt, tracks=tracks, actuator=actuator,
                                                 instant=instant)
        except UnstableDesignError as exc:
            if exc.argument != "law":
                raise
            raise UnstableDesignError(f"controller {name!r}: {exc}",
                                      argument="controller") from None
        magnitude[name] = {k: np.abs(response[k]) for k in _body_outputs(response)}
    payload = {"model": car.model, "frequency_hz": f, "road_input": "height",
               "speed_kmh": speed_kmh, "tracks": check_tracks(tracks), "dt": dt,
               "instant": instant, "magnitude": magnitude}
    if not actuator.ideal:
        payload["actuator"] = actuator.describe()
    return payload
