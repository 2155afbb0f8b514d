"""The summaries of designs, analyses, simulations and frequency responses that the faces print.

The command line (``--json``) and the web app return the same payloads; this module
builds them once. Values are plain Python and NumPy numbers, NaN where a car diverged:
pass them through :func:`suspensim._checks.to_jsonable` to serialise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .actuator import Actuator
from .analysis import closed_loop_poles, stationary_stats
from .controllers import CONTROLLER_NAMES, FSLQR, make_controller
from .controllers.base import Controller
from .controllers.h2 import H2Design, H2FSLQR, StaticOutputFeedback
from .controllers.robust import RobustFSLQR, worst_case_margin
from .frequency import FrequencyResponse, frequency_response, invariant_frequencies
from .metrics import improvement, within_limits
from .roads import RandomRoad
from .sensors import SensorNoise
from .signals import METRICS, PERFORMANCE
from .vehicle import ParameterRanges, QuarterCar

__all__ = [
    "pole_pairs",
    "lqr_design_summary",
    "fslqr_design_summary",
    "h2_controller",
    "h2_design_summary",
    "robust_margins",
    "analysis_summary",
    "simulation_summary",
    "frequency_responses",
    "frequency_summary",
]

_IDEAL = Actuator()


def pole_pairs(poles) -> list[list[float]]:
    """Complex poles as ``[[real, imag], ...]``, 1/s."""
    return [[float(p.real), float(p.imag)] for p in poles]


def _loop_poles(controller: Controller, car: QuarterCar, dt: float) -> list[list[float]]:
    return pole_pairs(closed_loop_poles(controller, car=car, dt=dt))


def lqr_design_summary(design) -> dict:
    """``design lqr``: the weights, the gain (eq. 12) and the poles of the full-state loop.

    Parameters
    ----------
    design : LQRDesign
        From :func:`suspensim.controllers.lqr_design`.
    """
    return {"controller": "lqr", "weights": list(design.weights), "gain": design.gain.tolist(),
            "closed_loop_poles": pole_pairs(design.poles)}


def fslqr_design_summary(design, car: QuarterCar) -> dict:
    """``design fslqr``: the optimised weights (eq. 15-18) and the poles of the eq. 22 law.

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
            "closed_loop_poles": _loop_poles(ctrl, car, 1e-3), **design.to_dict()}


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


def analysis_summary(name: str, controller: Controller, road: RandomRoad, *,
                     car: QuarterCar, noise: SensorNoise, dt: float,
                     actuator: Actuator = _IDEAL, poles: bool = False) -> dict:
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
        Add ``closed_loop_poles`` (car and controller, 1/s).

    Returns
    -------
    dict
        ``controller``, ``road_class``, ``speed_kmh``, ``noise``, ``rms`` (of
        :data:`~suspensim.signals.METRICS`, over all time), ``rms_instant``
        ("continuous"), ``rms_at_samples``, ``improvement_over_passive`` (of
        :data:`~suspensim.signals.PERFORMANCE`, %), the controller's description, and
        ``actuator`` when it is not ideal.
    """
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
        **controller.describe(),
    }
    if not actuator.ideal:  # the paper's ideal actuator keeps the payload as it was
        payload["actuator"] = actuator.describe()
    if poles:
        payload["closed_loop_poles"] = _loop_poles(controller, car, dt)
    return payload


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
        With it, add ``closed_loop_poles`` of the nominal car at ``dt``.

    Returns
    -------
    dict
        ``controller``, ``road``, ``samples``, ``seed``, ``duration``, ``dt``, ``rms`` and
        ``peak`` (of :data:`~suspensim.signals.METRICS`; the RMS over all time, the peaks
        at the samples), ``rms_instant``, ``rms_at_samples``, ``within_limits`` (SWSc and DTLc
        below 1 on every car that did not diverge), ``diverged``, the controller's
        description; ``road_class`` and ``speed_kmh`` on a random road, ``actuator`` when
        not ideal, ``comfort`` (ISO 2631-1) when computed.
    """
    rms, peak = result.mean_rms(), result.mean_peak()
    payload = {
        "controller": name, "road": road.kind, "samples": samples, "seed": seed,
        "duration": duration, "dt": dt,
        "rms": {k: rms[k] for k in METRICS}, "peak": {k: peak[k] for k in METRICS},
        "rms_instant": result.instant,
        "rms_at_samples": {k: float(np.mean(result.rms_samples[k][result.ok]))
                           if result.ok.any() else math.nan for k in METRICS},
        "within_limits": within_limits(result.peak["swsc"][result.ok],
                                       result.peak["dtlc"][result.ok]),
        "diverged": int((~result.ok).sum()),
        **controller.describe(),
    }
    if isinstance(road, RandomRoad):
        payload.update(road_class=road.road_class, speed_kmh=road.speed_kmh)
    if not actuator.ideal:
        payload["actuator"] = actuator.describe()
    if comfort:
        payload["comfort"] = result.comfort().summary(result.ok)
    if car is not None:
        payload["closed_loop_poles"] = _loop_poles(controller, car, dt)
    return payload


def frequency_responses(names: Sequence[str], frequency_hz, *, car: QuarterCar, dt: float,
                        road_input: str) -> dict[str, FrequencyResponse]:
    """The closed-loop response of each named controller, at its default design for ``car``."""
    return {n: frequency_response(make_controller(n, car), frequency_hz, car=car, dt=dt,
                                  road_input=road_input) for n in names}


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
