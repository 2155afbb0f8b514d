"""The settings of the rerun of section 4 and the simulations and exact statistics it makes."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._checks import SuspensionError, check_int, check_nonnegative, check_positive
from ..analysis import stationary_stats
from ..controllers import FSLQR, Controller, fslqr_design, fslqr_objective
from ..paper import PAPER_CASE, PaperCase
from ..sensors import DEFAULT_NOISE, SensorNoise
from ..signals import PERFORMANCE
from ..simulation import simulate
from ..vehicle import VehicleBatch

__all__ = ["ReproductionSettings", "ReproductionRun", "run_reproduction"]


@dataclass(frozen=True)
class ReproductionSettings:
    """Everything the rerun of section 4 depends on, including what the paper leaves open.

    Parameters
    ----------
    samples : int
        Sampled cars of the Monte Carlo over Table 1's mass ranges.
    seed : int
        Monte Carlo seed; every controller meets the same cars, roads and noise.
    random_duration_s, warmup_s : float
        Recorded time and the time simulated before it on the random roads, s (not stated
        in the paper). The warm-up lets the car, the controllers and PID's leaky
        integrator forget their zero initial state; the road starts stationary.
    bump_duration_s : float
        Recorded time of the bump runs, from the wheel reaching the bump, s.
    plot_duration_s : float
        Window of the random-road figures, s (the first seconds of car 0's run).
    noise : SensorNoise
        Noise of the travel sensor and the accelerometer (read by FSLQR and PID).
    case : PaperCase
        Vehicle, ranges, Table 2 designs, time step, speed and bump.
    """

    samples: int = 200
    seed: int = 0
    random_duration_s: float = 30.0
    warmup_s: float = 5.0
    bump_duration_s: float = 3.0
    plot_duration_s: float = 5.0
    noise: SensorNoise = DEFAULT_NOISE
    case: PaperCase = PAPER_CASE

    def __post_init__(self):
        object.__setattr__(self, "samples", check_int("samples", self.samples, minimum=1))
        object.__setattr__(self, "seed", check_int("seed", self.seed))
        for name in ("random_duration_s", "bump_duration_s", "plot_duration_s"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "warmup_s", check_nonnegative("warmup_s", self.warmup_s))
        if self.plot_duration_s > self.random_duration_s:
            raise SuspensionError(
                f"plot_duration_s must be <= random_duration_s = {self.random_duration_s:g}; "
                f"got {self.plot_duration_s:g}", argument="plot_duration_s")
        if not isinstance(self.noise, SensorNoise):
            raise SuspensionError(f"noise must be a SensorNoise; got {self.noise!r}",
                                  argument="noise")
        if not isinstance(self.case, PaperCase):
            raise SuspensionError(f"case must be a PaperCase; got {self.case!r}",
                                  argument="case")

    def simulate_options(self) -> dict:
        """The options of :func:`~suspensim.simulation.simulate` shared by every run."""
        return {"car": self.case.car, "dt": self.case.dt, "seed": self.seed,
                "noise": self.noise, "ranges": self.case.ranges}

    def random_options(self) -> dict:
        """The options of the random-road Monte Carlo runs."""
        return {**self.simulate_options(), "duration": self.random_duration_s,
                "warmup": self.warmup_s, "samples": self.samples, "record": "stats"}

    def bump_options(self) -> dict:
        """The options of the bump Monte Carlo runs."""
        return {**self.simulate_options(), "duration": self.bump_duration_s,
                "samples": self.samples, "record": "stats"}


@dataclass(frozen=True, eq=False)
class ReproductionRun:
    """What one rerun of section 4 simulated and computed exactly.

    Attributes
    ----------
    settings : ReproductionSettings
    random, bump : dict
        Monte Carlo results (statistics only): ``random[road_class][method]``,
        ``bump[method]``.
    exact, exact_noise_free : dict
        Stationary RMS of the nominal car, ``exact[road_class][method][metric]``, with the
        settings' sensor noise and with ideal sensors.
    random_series, bump_series, bump_series_noise_free : dict
        Car 0's time series for the figures (same car, road and noise as car 0 of the
        Monte Carlo; the last one with ideal sensors).
    optimised : dict
        FSLQR with the weights of :func:`~suspensim.controllers.fslqr_design`: its design
        and its Monte Carlo and exact RMS on each road.
    mass_corners : dict
        Exact RMS of the corner cars of the mass ranges,
        ``mass_corners[road_class][method][metric]`` = list over the corners.
    pid_leak : dict
        Exact RMS of the nominal car under PID with Table 2's gains and a ten times
        slower integrator leak, ``pid_leak[road_class][metric]``.
    controllers : dict
        ``describe()`` of each row's controller, plus K3 + K4 and f(X) of eq. 16-17.
    timings : dict
        Wall-clock seconds of each stage.
    """

    settings: ReproductionSettings
    random: dict
    bump: dict
    exact: dict
    exact_noise_free: dict
    random_series: dict
    bump_series: dict
    bump_series_noise_free: dict
    optimised: dict
    mass_corners: dict
    pid_leak: dict
    controllers: dict
    timings: dict


def _gain_summary(gain) -> dict:
    k = np.asarray(gain, dtype=float)
    return {"gain": k.tolist(), "k3_plus_k4": float(k[2] + k[3]),
            "objective": fslqr_objective(k)}  # eq. 16-17


def _describe(controllers: dict[str, Controller]) -> dict:
    described = {}
    for method, ctrl in controllers.items():
        info = ctrl.describe()
        if method in ("LQR", "FSLQR"):
            info.update(_gain_summary(ctrl.gain))
        described[method] = info
    return described


def _random_roads(settings: ReproductionSettings, controllers: dict[str, Controller],
                  say: Callable[[str], None]) -> dict:
    """The Monte Carlo, exact and corner-car statistics and car 0's series on each road."""
    case = settings.case
    corners = case.ranges.corners(case.car)
    corner_batch = VehicleBatch(case.car, np.array([c.ms for c in corners]),
                                np.array([c.mu for c in corners]))
    out = {name: {} for name in ("mass_corners", "random", "exact", "exact_noise_free",
                                 "random_series", "pid_leak")}
    for road_class in case.road_classes:
        road = case.random_road(road_class)
        for name in ("mass_corners", "random", "exact", "exact_noise_free", "random_series"):
            out[name][road_class] = {}
        for method, ctrl in controllers.items():
            say(f"class {road_class} road, {method}: {settings.samples} cars x "
                f"{settings.random_duration_s:g} s")
            out["random"][road_class][method] = simulate(ctrl, road,
                                                         **settings.random_options())
            out["exact"][road_class][method] = stationary_stats(
                ctrl, road, car=case.car, noise=settings.noise, dt=case.dt).mean_rms()
            out["exact_noise_free"][road_class][method] = stationary_stats(
                ctrl, road, car=case.car, noise=settings.noise.off(), dt=case.dt).mean_rms()
            at_corners = stationary_stats(ctrl, road, car=case.car, batch=corner_batch,
                                          noise=settings.noise, dt=case.dt).rms
            out["mass_corners"][road_class][method] = {
                metric: at_corners[metric].tolist() for metric in PERFORMANCE}
            out["random_series"][road_class][method] = simulate(
                ctrl, road, **{**settings.simulate_options(), "samples": 1,
                               "duration": settings.plot_duration_s,
                               "warmup": settings.warmup_s, "record": "series"})
        pid = controllers["PID"]
        slow = dataclasses.replace(pid, leak_hz=pid.leak_hz / 10)
        out["pid_leak"][road_class] = {
            "leak_hz": slow.leak_hz, **stationary_stats(slow, road, car=case.car,
                                                        noise=settings.noise,
                                                        dt=case.dt).mean_rms()}
    return out


def _bump_runs(settings: ReproductionSettings, controllers: dict[str, Controller],
               say: Callable[[str], None]) -> dict:
    """The bump Monte Carlo and car 0's series with and without sensor noise."""
    bump = settings.case.bump()
    out = {"bump": {}, "bump_series": {}, "bump_series_noise_free": {}}
    for method, ctrl in controllers.items():
        say(f"bump, {method}: {settings.samples} cars x {settings.bump_duration_s:g} s")
        out["bump"][method] = simulate(ctrl, bump, **settings.bump_options())
        single = {**settings.simulate_options(), "samples": 1,
                  "duration": settings.bump_duration_s, "record": "series"}
        out["bump_series"][method] = simulate(ctrl, bump, **single)
        out["bump_series_noise_free"][method] = simulate(
            ctrl, bump, **{**single, "noise": settings.noise.off()})
    return out


def _optimised(settings: ReproductionSettings, say: Callable[[str], None]) -> dict:
    """FSLQR with the weights that solve eq. 15-18, on each road."""
    case = settings.case
    say("optimising the FSLQR weights (eq. 15-18)")
    design = fslqr_design(case.car)
    fslqr = FSLQR(design.gain, case.car, design)
    optimised = {"weights": list(design.weights), **_gain_summary(design.gain),
                 "random": {}, "exact": {}}
    for road_class in case.road_classes:
        road = case.random_road(road_class)
        say(f"class {road_class} road, FSLQR with optimised weights")
        optimised["random"][road_class] = simulate(fslqr, road, **settings.random_options())
        optimised["exact"][road_class] = stationary_stats(
            fslqr, road, car=case.car, noise=settings.noise, dt=case.dt).mean_rms()
    return optimised


def run_reproduction(settings: ReproductionSettings,
                     log: Callable[[str], None] | None = None) -> ReproductionRun:
    """Run every simulation and exact analysis of the rerun (no files written).

    Parameters
    ----------
    settings : ReproductionSettings
    log : callable, optional
        Called with one line per stage.

    Returns
    -------
    ReproductionRun
    """
    say = log or (lambda msg: None)
    controllers = settings.case.controllers()
    timings = {}
    clock = time.perf_counter()
    random = _random_roads(settings, controllers, say)
    timings["random_roads_s"] = time.perf_counter() - clock
    clock = time.perf_counter()
    bump = _bump_runs(settings, controllers, say)
    timings["bump_s"] = time.perf_counter() - clock
    clock = time.perf_counter()
    optimised = _optimised(settings, say)
    timings["optimised_fslqr_s"] = time.perf_counter() - clock
    return ReproductionRun(settings=settings, **random, **bump, optimised=optimised,
                           controllers=_describe(controllers), timings=timings)
