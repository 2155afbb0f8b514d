"""Rerun the paper's section 4 and write Tables 3-4, Figures 3-9, results.json and report.md."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._markdown import markdown_table
from ._checks import SuspensionError, check_int, check_nonnegative, check_positive, to_jsonable
from .analysis import stationary_stats
from .controllers import FSLQR, fslqr_design, fslqr_objective
from .metrics import improvement
from .paper import (
    METHODS,
    PAPER_CASE,
    TABLE3,
    TABLE4,
    TABLE_CLASSES,
    PaperCase,
    table_column,
)
from .roads import ROAD_CLASSES
from .sensors import DEFAULT_NOISE, SensorNoise
from .signals import PERFORMANCE
from .simulation import SimulationResult, simulate
from .vehicle import VehicleBatch

__all__ = [
    "ReproductionSettings",
    "Study",
    "run_study",
    "table3_rows",
    "table4_rows",
    "findings",
    "pooled_rms",
    "reproduce",
    "markdown_table",
    "TABLE3_FIELDS",
    "TABLE4_FIELDS",
]

#: What each cell of Table 3 holds: Monte Carlo (pooled) RMS, the paper's, the exact stationary RMS
#: of the nominal car, and the spread over the sampled cars.
TABLE3_KINDS = ("ours", "paper", "exact", "std", "p05", "p95")
#: Each cell of Table 4: improvement of our Monte Carlo RMS, the paper's, of the exact RMS, and the
#: 5-95 % range of the per-car improvement (each car against passive on its own road).
TABLE4_KINDS = ("ours", "paper", "exact", "p05", "p95")
TABLE3_FIELDS = ("method",) + tuple(
    f"{table_column(m, c)}_{k}" for m in PERFORMANCE for c in TABLE_CLASSES for k in TABLE3_KINDS)
TABLE4_FIELDS = ("method",) + tuple(
    f"{table_column(m, c)}_{k}" for m in PERFORMANCE for c in TABLE_CLASSES for k in TABLE4_KINDS)

#: The paper's figure captions, for the titles of ours.
_CAPTIONS = {
    "swsc": "suspension dynamic travel coefficient responses of SWSc",
    "dtlc": "tire's loading coefficient responses of DTLc",
    "acc": "sprung mass's acceleration responses",
}
_METRIC_NAMES = {"swsc": "SWSc", "dtlc": "DTLc", "acc": "acceleration"}
_ACTIVE = ("LQR", "FSLQR", "PID")
#: "Around 80 %" (section 4.2) read as within this many percentage points of 80.
_ABOUT_TOLERANCE = 10.0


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
                f"got {self.plot_duration_s:g}")
        if not isinstance(self.noise, SensorNoise):
            raise SuspensionError(f"noise must be a SensorNoise; got {self.noise!r}")
        if not isinstance(self.case, PaperCase):
            raise SuspensionError(f"case must be a PaperCase; got {self.case!r}")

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


@dataclass(eq=False)
class Study:
    """The simulations and exact statistics of one rerun of section 4.

    Attributes
    ----------
    random, bump : dict
        Monte Carlo results (statistics only): ``random[road_class][method]``,
        ``bump[method]``.
    exact, exact_noise_free : dict
        Stationary RMS of the nominal car, ``exact[road_class][method][metric]``, with the
        settings' sensor noise and with ideal sensors.
    random_series, bump_series, bump_series_noise_free : dict
        Car 0's time series for the figures (same car, road and noise as car 0 of the
        Monte Carlo; the last one with ideal sensors).
    mass_corners : dict
        Exact RMS of the corner cars of the mass ranges,
        ``mass_corners[road_class][method][metric]`` = list over the corners.
    pid_leak : dict
        Exact RMS of the nominal car under PID with Table 2's gains and a ten times
        slower integrator leak, ``pid_leak[road_class][metric]``.
    optimised : dict
        FSLQR with the weights of :func:`~suspensim.controllers.fslqr_design`: its design
        and its Monte Carlo and exact RMS on each road.
    controllers : dict
        ``describe()`` of each row's controller, plus K3 + K4 and f(X) of eq. 16-17.
    timings : dict
        Wall-clock seconds of each stage.
    """

    settings: ReproductionSettings
    random: dict = field(default_factory=dict)
    bump: dict = field(default_factory=dict)
    exact: dict = field(default_factory=dict)
    exact_noise_free: dict = field(default_factory=dict)
    random_series: dict = field(default_factory=dict)
    bump_series: dict = field(default_factory=dict)
    bump_series_noise_free: dict = field(default_factory=dict)
    optimised: dict = field(default_factory=dict)
    mass_corners: dict = field(default_factory=dict)
    pid_leak: dict = field(default_factory=dict)
    controllers: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)


def _gain_summary(gain) -> dict:
    k = np.asarray(gain, dtype=float)
    return {"gain": k.tolist(), "k3_plus_k4": float(k[2] + k[3]),
            "objective": fslqr_objective(k)}  # eq. 16-17


def run_study(settings: ReproductionSettings,
              log: Callable[[str], None] | None = None) -> Study:
    """Run every simulation and exact analysis of the rerun (no files written).

    Parameters
    ----------
    settings : ReproductionSettings
    log : callable, optional
        Called with one line per stage.

    Returns
    -------
    Study
    """
    say = log or (lambda msg: None)
    case = settings.case
    study = Study(settings)
    controllers = case.controllers()
    for method, ctrl in controllers.items():
        info = ctrl.describe()
        if method in ("LQR", "FSLQR"):
            info.update(_gain_summary(ctrl.gain))
        study.controllers[method] = info

    corners = case.ranges.corners(case.car)
    corner_batch = VehicleBatch(case.car, np.array([c.ms for c in corners]),
                                np.array([c.mu for c in corners]))
    clock = time.perf_counter()
    for road_class in case.road_classes:
        road = case.random_road(road_class)
        study.mass_corners[road_class] = {}
        study.random[road_class] = {}
        study.exact[road_class] = {}
        study.exact_noise_free[road_class] = {}
        study.random_series[road_class] = {}
        for method, ctrl in controllers.items():
            say(f"class {road_class} road, {method}: {settings.samples} cars x "
                f"{settings.random_duration_s:g} s")
            study.random[road_class][method] = simulate(ctrl, road, **settings.random_options())
            study.exact[road_class][method] = stationary_stats(
                ctrl, road, car=case.car, noise=settings.noise, dt=case.dt).mean_rms()
            study.exact_noise_free[road_class][method] = stationary_stats(
                ctrl, road, car=case.car, noise=settings.noise.off(), dt=case.dt).mean_rms()
            at_corners = stationary_stats(ctrl, road, car=case.car, batch=corner_batch,
                                          noise=settings.noise, dt=case.dt).rms
            study.mass_corners[road_class][method] = {
                metric: at_corners[metric].tolist() for metric in PERFORMANCE}
            study.random_series[road_class][method] = simulate(
                ctrl, road, **{**settings.simulate_options(), "samples": 1,
                               "duration": settings.plot_duration_s,
                               "warmup": settings.warmup_s, "record": "series"})
        pid = controllers["PID"]
        slow = dataclasses.replace(pid, leak_hz=pid.leak_hz / 10)
        study.pid_leak[road_class] = {
            "leak_hz": slow.leak_hz, **stationary_stats(slow, road, car=case.car,
                                                        noise=settings.noise,
                                                        dt=case.dt).mean_rms()}
    study.timings["random_roads_s"] = time.perf_counter() - clock

    clock = time.perf_counter()
    bump = case.bump()
    for method, ctrl in controllers.items():
        say(f"bump, {method}: {settings.samples} cars x {settings.bump_duration_s:g} s")
        study.bump[method] = simulate(ctrl, bump, **settings.bump_options())
        single = {**settings.simulate_options(), "samples": 1,
                  "duration": settings.bump_duration_s, "record": "series"}
        study.bump_series[method] = simulate(ctrl, bump, **single)
        study.bump_series_noise_free[method] = simulate(
            ctrl, bump, **{**single, "noise": settings.noise.off()})
    study.timings["bump_s"] = time.perf_counter() - clock

    clock = time.perf_counter()
    say("optimising the FSLQR weights (eq. 15-18)")
    design = fslqr_design(case.car)
    fslqr = FSLQR(design.gain, case.car, design)
    study.optimised = {"weights": list(design.weights), **_gain_summary(design.gain),
                       "random": {}, "exact": {}}
    for road_class in case.road_classes:
        road = case.random_road(road_class)
        say(f"class {road_class} road, FSLQR with optimised weights")
        study.optimised["random"][road_class] = simulate(fslqr, road,
                                                         **settings.random_options())
        study.optimised["exact"][road_class] = stationary_stats(
            fslqr, road, car=case.car, noise=settings.noise, dt=case.dt).mean_rms()
    study.timings["optimised_fslqr_s"] = time.perf_counter() - clock
    return study


def _ok(result: SimulationResult, metric: str) -> np.ndarray:
    return result.rms[metric][result.ok]


def pooled_rms(values) -> float:
    """RMS over every sample of every car: sqrt of the mean of the cars' mean squares.

    Unlike the mean of the cars' RMS it has no bias from the square root, so it estimates
    the stationary RMS; the cars' own RMS scatter widely over a finite record.
    """
    values = np.asarray(values, dtype=float)
    return float(np.sqrt(np.mean(values * values))) if values.size else math.nan


def _spread(values: np.ndarray) -> dict[str, float]:
    if values.size == 0:
        return {"ours": math.nan, "std": math.nan, "p05": math.nan, "p95": math.nan}
    return {"ours": pooled_rms(values), "std": float(np.std(values, ddof=1))
            if values.size > 1 else 0.0,
            "p05": float(np.percentile(values, 5)), "p95": float(np.percentile(values, 95))}


def table3_rows(study: Study) -> list[dict]:
    """Table 3 with our numbers: one dict per method, keys :data:`TABLE3_FIELDS`."""
    rows = []
    for method in METHODS:
        row = {"method": method}
        for metric in PERFORMANCE:
            for road_class in TABLE_CLASSES:
                col = table_column(metric, road_class)
                cell = _spread(_ok(study.random[road_class][method], metric))
                cell["paper"] = TABLE3[method][col]
                cell["exact"] = study.exact[road_class][method][metric]
                row.update({f"{col}_{k}": cell[k] for k in TABLE3_KINDS})
        rows.append(row)
    return rows


def table4_rows(study: Study) -> list[dict]:
    """Table 4 with our numbers: improvement over passive, %, keys :data:`TABLE4_FIELDS`."""
    rows = []
    for method in METHODS:
        row = {"method": method}
        for metric in PERFORMANCE:
            for road_class in TABLE_CLASSES:
                col = table_column(metric, road_class)
                ours = study.random[road_class][method]
                base = study.random[road_class]["Passive control"]
                both = ours.ok & base.ok
                # each car against passive on the same road with the same noise
                per_car = improvement(ours.rms[metric][both], base.rms[metric][both])
                cell = {
                    "ours": improvement(pooled_rms(_ok(ours, metric)),
                                        pooled_rms(_ok(base, metric))),
                    "paper": TABLE4[method][col],
                    "exact": improvement(study.exact[road_class][method][metric],
                                         study.exact[road_class]["Passive control"][metric]),
                    "p05": float(np.percentile(per_car, 5)) if both.any() else math.nan,
                    "p95": float(np.percentile(per_car, 95)) if both.any() else math.nan,
                }
                row.update({f"{col}_{k}": cell[k] for k in TABLE4_KINDS})
        rows.append(row)
    return rows


def _bump_rows(study: Study) -> list[dict]:
    """Mean over the cars of the peak and RMS of each output under the bump."""
    rows = []
    for method in METHODS:
        result = study.bump[method]
        row = {"method": method}
        for metric in PERFORMANCE:
            row[f"{metric}_peak"] = float(np.mean(result.peak[metric][result.ok]))
            row[f"{metric}_peak_max"] = float(np.max(result.peak[metric][result.ok]))
            row[f"{metric}_rms"] = float(np.mean(result.rms[metric][result.ok]))
        row["force_peak"] = float(np.mean(result.peak["force"][result.ok]))
        rows.append(row)
    return rows


def _bump_phases(study: Study) -> dict[str, dict[str, float]]:
    """Car 0's largest |SWSc| and |DTLc| while the bump rises (t <= L/2V) and after it."""
    bump = study.settings.case.bump()
    out = {}
    for method, result in study.bump_series.items():
        t = result.time - bump.start_s
        phases = (("rise", t <= 0.5 * bump.duration_s), ("after", t > bump.duration_s))
        out[method] = {
            f"{metric}_{phase}": float(np.max(np.abs(result.signals[metric][0][mask])))
            for metric in ("swsc", "dtlc") for phase, mask in phases
        }
        clean = study.bump_series_noise_free[method].signals["acc"][0]
        # the part of the body acceleration that the sensor noise makes: how rough the curve is
        out[method]["acc_noise_rms"] = float(np.sqrt(np.mean(
            (result.signals["acc"][0] - clean) ** 2)))
    return out


def _body_damping_ratio(car) -> float:
    """Damping ratio of the passive body mode, cs / (2 sqrt(ks ms))."""
    return car.cs / (2.0 * math.sqrt(car.ks * car.ms))


def _mass_effect(study: Study) -> float:
    """Largest relative change of an exact RMS between the nominal and a corner car."""
    return max(abs(v / study.exact[c][m][metric] - 1.0)
               for c, by_method in study.mass_corners.items()
               for m, by_metric in by_method.items()
               for metric, values in by_metric.items() for v in values)


def _mc_exact_gap(t3: list[dict]) -> float:
    return max(abs(r[f"{table_column(m, c)}_ours"] / r[f"{table_column(m, c)}_exact"] - 1.0)
               for r in t3 for m in PERFORMANCE for c in TABLE_CLASSES)


def _fmt(x: float, digits: int = 4) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def _pct(x: float) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:+.1f} %"


def _verdict(all_ok: bool, some_ok: bool = False) -> str:
    return "reproduced" if all_ok else ("partly reproduced" if some_ok else "not reproduced")


def findings(study: Study) -> list[dict]:
    """Each claim of section 4, what we measure and whether it holds.

    Returns
    -------
    list of dict
        Keys ``id``, ``claim`` (the paper's), ``ours`` (our numbers in words),
        ``verdict`` ("reproduced", "partly reproduced", "not reproduced") and ``why``.
    """
    t3 = {r["method"]: r for r in table3_rows(study)}
    t4 = {r["method"]: r for r in table4_rows(study)}
    bump = {r["method"]: r for r in _bump_rows(study)}
    phases = _bump_phases(study)
    classes = TABLE_CLASSES
    out = []

    # 1: SWSc and DTLc below 1 (sections 4.1 and 4.2)
    worst = {}
    for method in METHODS:
        peaks = [study.random[c][method].peak[m][study.random[c][method].ok]
                 for c in classes for m in ("swsc", "dtlc")]
        peaks += [study.bump[method].peak[m][study.bump[method].ok] for m in ("swsc", "dtlc")]
        worst[method] = float(max(np.max(p) for p in peaks))
    below = all(v < 1.0 for v in worst.values())
    out.append({
        "id": "limits",
        "claim": "SWSc and DTLc stay below 1 under the bump and on the B and C roads "
                 "(travel within z_max, the tyre keeps contact).",
        "ours": "largest |SWSc| or |DTLc| over every car, road and time step: " + ", ".join(
            f"{m} {_fmt(v, 3)}" for m, v in worst.items()) + ".",
        "verdict": _verdict(below),
        "why": "" if below else "at least one car exceeds 1: see results.json, bump and table3.",
    })

    # 2a: active control raises SWSc (Table 4: about -26 %)
    swsc = {m: [t4[m][f"swsc_{c}_ours"] for c in classes] for m in _ACTIVE}
    raised = {m: all(v < 0 for v in vals) for m, vals in swsc.items()}
    design_ratio = [TABLE3[m][table_column(k, c)] / t3[m][f"{table_column(k, c)}_exact"]
                    for m in ("LQR", "FSLQR") for k in PERFORMANCE for c in classes]
    passive_ratio = [TABLE3["Passive control"][table_column(k, c)]
                     / t3["Passive control"][f"{table_column(k, c)}_exact"]
                     for k in PERFORMANCE for c in classes]
    off_size = [m for m, vals in swsc.items()
                if any(abs(v - t4[m][f"swsc_{c}_paper"]) > 5 for c, v in zip(classes, vals))]
    out.append({
        "id": "swsc_raised",
        "claim": "Active control makes SWSc larger than passive (Table 4: LQR -28.8 %, FSLQR "
                 "-26.0 to -26.7 %, PID -25.4 to -25.8 %).",
        "ours": "; ".join(f"{m} " + ", ".join(f"{c} {_pct(v)}" for c, v in zip(classes, vals))
                          for m, vals in swsc.items()) + ".",
        "verdict": _verdict(all(raised.values()) and not off_size,
                            any(raised.values())),
        "why": ("Larger than passive for: " + (", ".join(m for m in _ACTIVE if raised[m])
                                               or "none") + ". "
                + ("" if not off_size else
                   "The size differs by more than 5 points for " + ", ".join(off_size)
                   + ". The paper gives the designs only as weights; we recompute the "
                     "gains from Table 2 on the nominal car. The paper's LQR and FSLQR "
                     f"RMS (Table 3) are {min(design_ratio):.2f}-{max(design_ratio):.2f} "
                     "times our exact ones while its passive RMS is "
                     f"{min(passive_ratio):.2f}-{max(passive_ratio):.2f} times ours, so "
                     "its active loops are not the ones Table 2 gives us.")),
    })

    # 2b: acceleration cut by around 80 %
    acc = {m: [t4[m][f"acc_{c}_ours"] for c in classes] for m in _ACTIVE}
    near = {m: all(abs(v - 80.0) <= _ABOUT_TOLERANCE for v in vals) for m, vals in acc.items()}
    passive_ideal = study.exact_noise_free[classes[0]]["Passive control"]
    ideal = {m: {k: improvement(study.exact_noise_free[classes[0]][m][k], passive_ideal[k])
                 for k in PERFORMANCE} for m in METHODS}
    order_ours = sorted(_ACTIVE, key=lambda m: -np.mean(acc[m]))
    order_paper = sorted(_ACTIVE, key=lambda m: -np.mean([t4[m][f"acc_{c}_paper"]
                                                          for c in classes]))
    out.append({
        "id": "acc_cut",
        "claim": "LQR, FSLQR and PID cut the sprung-mass acceleration by around 80 % "
                 "(Table 4: 83.0, 81.0, 79.9 %); numerically LQR is slightly better than "
                 "FSLQR and FSLQR slightly better than PID.",
        "ours": "; ".join(f"{m} " + ", ".join(f"{c} {_pct(v)}" for c, v in zip(classes, vals))
                          for m, vals in acc.items())
        + f". Best to worst: {', '.join(order_ours)} (paper: {', '.join(order_paper)}).",
        "verdict": _verdict(all(near.values()) and order_ours == order_paper,
                            any(near.values())),
        "why": f"'Around 80 %' is read as within {_ABOUT_TOLERANCE:g} points of 80 %. "
        + ("" if order_ours == order_paper else
           "The ranking differs, and not because of our sensor noise: with ideal sensors "
           "(exact, class C) the improvements are " + ", ".join(
               f"{m} {_pct(ideal[m]['acc'])}" for m in _ACTIVE)
           + ". The gap between FSLQR and PID is small in the paper too "
             f"({abs(TABLE4['FSLQR']['acc_C'] - TABLE4['PID']['acc_C']):.1f} points)."),
    })

    # 3: FSLQR improves DTLc; LQR and PID worsen it, LQR most
    dtlc = {m: [t4[m][f"dtlc_{c}_ours"] for c in classes] for m in _ACTIVE}
    fs_better = all(v > 0 for v in dtlc["FSLQR"])
    lqr_worse = all(v < 0 for v in dtlc["LQR"])
    pid_worse = all(v < 0 for v in dtlc["PID"])
    lqr_worst = np.mean(dtlc["LQR"]) < min(np.mean(dtlc["PID"]), np.mean(dtlc["FSLQR"]))
    holds = [fs_better, lqr_worse, pid_worse, lqr_worst]
    out.append({
        "id": "dtlc",
        "claim": "FSLQR improves DTLc (Table 4: +16.7 %) while full-state LQR (-81.5 %) and "
                 "PID (-1.5 %) worsen it, LQR most.",
        "ours": "; ".join(f"{m} " + ", ".join(f"{c} {_pct(v)}" for c, v in zip(classes, vals))
                          for m, vals in dtlc.items()) + ".",
        "verdict": _verdict(all(holds), any(holds)),
        "why": ("" if all(holds) else
                "Holds: " + ", ".join(name for name, ok in zip(
                    ("FSLQR improves DTLc", "LQR worsens DTLc", "PID worsens DTLc",
                     "LQR worsens it most"), holds) if ok)
                + ". Fails: " + ", ".join(name for name, ok in zip(
                    ("FSLQR improves DTLc", "LQR worsens DTLc", "PID worsens DTLc",
                     "LQR worsens it most"), holds) if not ok)
                + ". The paper's PID changes DTLc by only -1.5 %, ours by "
                f"{_pct(dtlc['PID'][0])}: a small effect either way. It is not our sensor "
                f"noise (ideal sensors, exact: {_pct(ideal['PID']['dtlc'])}) nor our "
                f"integrator leak (leak {study.pid_leak[classes[0]]['leak_hz']:g} Hz, "
                "exact: " + _pct(improvement(
                    study.pid_leak[classes[0]]["dtlc"],
                    study.exact[classes[0]]["Passive control"]["dtlc"]))
                + "); the paper does not say how its Simulink PID was discretised or "
                  "what it read."),
    })

    # 4: B versus C
    ratio = {m: {metric: t3[m][f"{metric}_B_ours"] / t3[m][f"{metric}_C_ours"]
                 for metric in PERFORMANCE} for m in METHODS}
    ratio_paper = {m: {metric: TABLE3[m][f"{metric}_B"] / TABLE3[m][f"{metric}_C"]
                       for metric in PERFORMANCE} for m in METHODS}
    linear = math.sqrt(ROAD_CLASSES["B"] / ROAD_CLASSES["C"])
    gap = max(abs(t4[m][f"{metric}_B_ours"] - t4[m][f"{metric}_C_ours"])
              for m in _ACTIVE for metric in PERFORMANCE)
    gap_paper = max(abs(TABLE4[m][f"{metric}_B"] - TABLE4[m][f"{metric}_C"])
                    for m in _ACTIVE for metric in PERFORMANCE)
    span = [v for m in METHODS for v in ratio[m].values()]
    span_paper = [v for m in METHODS if m != "PID" for v in ratio_paper[m].values()]
    out.append({
        "id": "b_vs_c",
        "claim": "The B road gives smaller responses than C, with the same improvements over "
                 "passive on both (Table 4's B and C columns agree within "
                 f"{gap_paper:.2f} points).",
        "ours": f"B/C RMS ratio {min(span):.3f} to {max(span):.3f} over every method and "
                f"metric (linear theory without noise: sqrt(64/256) = {linear:.3f}); paper "
                f"{min(span_paper):.3f} to {max(span_paper):.3f} without PID, PID "
                + ", ".join(f"{metric} {ratio_paper['PID'][metric]:.3f}"
                            for metric in PERFORMANCE)
                + f". Improvements on B and C agree within {gap:.2f} points.",
        "verdict": _verdict(max(span) < 1.0 and gap <= max(2.0, 2 * gap_paper),
                            max(span) < 1.0),
        "why": "The car, the controllers and the road filter are linear, so without sensor "
               f"noise every RMS scales with sqrt(Gq): B/C = {linear:.3f} exactly; the noise, "
               "which is the same on both roads, lifts the ratio a little for the laws that "
               "read sensors. The paper's ratio of about 0.6 for LQR, FSLQR and passive "
               "fits neither sqrt(Gq) nor Gq; its PID ratios (SWSc, DTLc near 1, "
               "acceleration near 0.4) are impossible for a linear loop, and its Table 3 "
               "PID class C entries disagree with its own Table 4 (finding "
               "'published tables').",
    })

    # 5: the bump
    smaller = {m: phases[m]["swsc_after"] < phases["Passive control"]["swsc_after"]
               and phases[m]["dtlc_after"] < phases["Passive control"]["dtlc_after"]
               for m in _ACTIVE}
    early = {m: phases[m]["swsc_rise"] > phases["Passive control"]["swsc_rise"]
             for m in _ACTIVE}
    acc_small = {m: bump[m]["acc_peak"] < 0.5 * bump["Passive control"]["acc_peak"]
                 for m in _ACTIVE}
    rough = {m: phases[m]["acc_noise_rms"] for m in _ACTIVE}
    smoothest = sorted(_ACTIVE, key=lambda m: rough[m])
    fs_roughest = smoothest[-1] == "FSLQR"
    # "similar": every active law's mean peak within a factor 1.5 of the others'
    similar = {metric: max(bump[m][f"{metric}_peak"] for m in _ACTIVE)
               / min(bump[m][f"{metric}_peak"] for m in _ACTIVE) for metric in PERFORMANCE}
    alike = all(v <= 1.5 for v in similar.values())
    holds = [all(smaller.values()), all(early.values()), all(acc_small.values()), alike,
             fs_roughest]
    out.append({
        "id": "bump",
        "claim": "Under the bump, LQR, FSLQR and PID give much smaller SWSc and DTLc than "
                 "passive except that SWSc is larger at the beginning, a much smaller "
                 "acceleration, similar responses to each other, and LQR and PID curves "
                 "slightly smoother than FSLQR's.",
        "ours": "car 0, largest |SWSc| while the bump rises / after the bump: " + ", ".join(
            f"{m} {phases[m]['swsc_rise']:.3f} / {phases[m]['swsc_after']:.3f}"
            for m in METHODS)
        + "; largest |DTLc| while it rises / after it: " + ", ".join(
            f"{m} {phases[m]['dtlc_rise']:.3f} / {phases[m]['dtlc_after']:.3f}"
            for m in METHODS)
        + "; mean peak acceleration over the cars: " + ", ".join(
            f"{m} {bump[m]['acc_peak']:.3f} m/s²" for m in METHODS)
        + "; largest / smallest mean peak among LQR, FSLQR, PID: " + ", ".join(
            f"{_METRIC_NAMES[k]} {v:.2f}" for k, v in similar.items())
        + "; acceleration RMS caused by the sensor noise: " + ", ".join(
            f"{m} {rough[m]:.4f} m/s²" for m in _ACTIVE) + ".",
        "verdict": _verdict(all(holds), any(holds)),
        "why": "'At the beginning' is read as while the bump rises (the first L/2V = "
               f"{0.5 * study.settings.case.bump().duration_s:.2f} s), 'much smaller' "
               "acceleration as less than half of passive's peak, "
               "'similar' as mean peaks within a factor 1.5 of each other. Smoothness is "
               "the RMS difference between car 0's acceleration with and without sensor "
               "noise (full-state LQR reads the ideal state, so its curve has none). "
               + ("" if all(smaller.values()) else
                  "Smaller SWSc and DTLc than passive after the bump only for: "
                  + (", ".join(m for m in _ACTIVE if smaller[m]) or "none") + ". ")
               + ("" if all(early.values()) else
                  "Larger SWSc than passive while the bump rises only for: "
                  + (", ".join(m for m in _ACTIVE if early[m]) or "none") + ". ")
               + ("" if all(acc_small.values()) else
                  "Not every active law halves the peak acceleration. ")
               + ("" if alike else "The active laws' peaks are not alike. ")
               + ("" if fs_roughest else "FSLQR is not the roughest curve. ")
               + "The paper's L = 6 mm is read as 6 m (a 0.6 ms bump is shorter than one "
                 "time step).",
    })

    # 6: absolute level of the passive car
    passive_ratio = {c: {metric: TABLE3["Passive control"][f"{metric}_{c}"]
                         / t3["Passive control"][f"{metric}_{c}_exact"]
                         for metric in PERFORMANCE} for c in classes}
    err = max(abs(t3[m][f"{metric}_{c}_ours"] / t3[m][f"{metric}_{c}_paper"] - 1)
              for m in METHODS for metric in PERFORMANCE for c in classes)
    out.append({
        "id": "absolute_level",
        "claim": "Table 3's RMS values.",
        "ours": "paper / ours (exact) for the passive car: " + "; ".join(
            f"class {c}: " + ", ".join(f"{_METRIC_NAMES[k]} {v:.3f}" for k, v in r.items())
            for c, r in passive_ratio.items())
        + f"; over all cells our RMS differs from the paper's by up to {100 * err:.0f} %.",
        "verdict": _verdict(err <= 0.05, err <= 0.5),
        "why": "The passive car has no controller, so its RMS depends only on Table 1 and "
               "the road: a paper/ours ratio that is the same for SWSc, DTLc and "
               "acceleration points to a road of a different amplitude, not to the car, and "
               "a ratio that differs between B and C to roads whose Gq ratio is not ISO "
               "8608's 1:4 (finding 'b_vs_c'). "
               "Eq. 24 as printed (sqrt(Gq) V) would make our roads sqrt(V) = "
               f"{math.sqrt(study.settings.case.speed_kmh / 3.6):.2f} times rougher, far "
               "more than this; the paper does not say what power its Simulink white-noise "
               "block had. The improvements of Table 4 do not depend on the road's "
               "amplitude.",
    })

    # 7: the paper's Table 4 against its own Table 3
    recomputed = {m: {col: improvement(TABLE3[m][col], TABLE3["Passive control"][col])
                      for col in TABLE3[m]} for m in METHODS}
    off = [(m, col, recomputed[m][col], TABLE4[m][col]) for m in METHODS for col in TABLE3[m]
           if abs(recomputed[m][col] - TABLE4[m][col]) > 1.0]
    out.append({
        "id": "published_tables",
        "claim": "Table 4 is Table 3 relative to passive.",
        "ours": ("every cell agrees within 1 point" if not off else
                 "cells more than 1 point off: " + "; ".join(
                     f"{m} {col}: from Table 3 {a:+.2f} %, Table 4 {b:+.2f} %"
                     for m, col, a, b in off)) + ".",
        "verdict": _verdict(not off, len(off) < 6),
        "why": "Table 4's PID class C entries match its class B ones, as a linear loop "
               "predicts, so Table 3's PID class C entries are the likely misprint."
        if off and all(m == "PID" and col.endswith("_C") for m, col, _, _ in off) else "",
    })

    # 8: the paper's FSLQR weights against eq. 17
    paper_k = study.controllers["FSLQR"]
    opt = study.optimised
    gain_mc = {c: {metric: improvement(pooled_rms(_ok(opt["random"][c], metric)),
                                       pooled_rms(_ok(study.random[c]["Passive control"],
                                                      metric)))
                   for metric in PERFORMANCE} for c in classes}
    out.append({
        "id": "fslqr_weights",
        "claim": "Table 2's FSLQR weights (1, 9990, 2197, 0) solve eq. 15-18: K3 + K4 = 0 "
                 "and K2 close to 0.",
        "ours": f"they give K = [{', '.join(f'{k:.1f}' for k in paper_k['gain'])}], "
                f"K3 + K4 = {paper_k['k3_plus_k4']:.2f} N s/m and f(X) = "
                f"{paper_k['objective']:.3f}; our optimum (fslqr_design, seed 0) has weights "
                f"({', '.join(f'{q:.4g}' for q in opt['weights'])}), K3 + K4 = "
                f"{opt['k3_plus_k4']:.2g} N s/m and f(X) = {opt['objective']:.3f}. "
                "With it, improvements over passive: " + "; ".join(
                    f"{c}: " + ", ".join(f"{_METRIC_NAMES[k]} {_pct(v)}"
                                         for k, v in gain_mc[c].items()) for c in classes)
                + ".",
        "verdict": _verdict(abs(paper_k["k3_plus_k4"]) < 1e-6 * abs(paper_k["gain"][2]),
                            abs(paper_k["k3_plus_k4"]) < 0.05 * abs(paper_k["gain"][2])
                            and paper_k["objective"] < 1.2 * opt["objective"]),
        "why": f"K3 + K4 is {100 * abs(paper_k['k3_plus_k4'] / paper_k['gain'][2]):.1f} % of "
               f"|K3|, and |K2| is {paper_k['objective']:.1f} times the smallest of |K1|, "
               "|K3|, |K4| (eq. 16), not close to 0 (neither is it at our optimum). "
               "The eq. 22 law assumes K4 = -K3 and drops K2, so with Table 2's weights it "
               "is not exactly the LQR it comes from; both versions run from the noisy "
               "sensors with the one-step delay of eq. 19, and Tables 3-4 use Table 2's.",
    })
    return out


def _settings_record(settings: ReproductionSettings, study: Study) -> dict:
    case = settings.case
    road = case.random_road(case.road_classes[0])
    pid = case.controller("PID")
    return {
        "samples": settings.samples,
        "seed": settings.seed,
        "dt_s": case.dt,
        "speed_kmh": case.speed_kmh,
        "vehicle": case.car.to_dict(),
        "ranges": {"ms": list(case.ranges.ms or ()), "mu": list(case.ranges.mu or ())},
        "lqr_weights": list(case.lqr_weights),
        "fslqr_weights": list(case.fslqr_weights),
        "pid_gains": list(case.pid_gains),
        "pid_leak_hz": pid.leak_hz,
        "bump": {"height_m": case.bump_height_m, "length_m": case.bump_length_m,
                 "duration_on_bump_s": case.bump().duration_s,
                 "recorded_s": settings.bump_duration_s},
        "random_road": {"classes": list(case.road_classes),
                        "gq_m3": {c: ROAD_CLASSES[c] for c in case.road_classes},
                        "f0_hz": road.f0, "n0_per_m": road.n0,
                        "gain_form": "2 pi n0 sqrt(Gq(n0) V)",
                        "white_noise_one_sided_psd": 1.0,
                        "recorded_s": settings.random_duration_s,
                        "warmup_s": settings.warmup_s},
        "sensor_noise": {"travel_std_m": settings.noise.std[0],
                         "acc_std_m_s2": settings.noise.std[1]},
        "lqr_reads": "the ideal plant state x (no noise, no delay)",
        "fslqr_reads": "noisy travel and acceleration sensors and its last output (eq. 22), "
                       "force applied one step later",
        "pid_reads": "the noisy accelerometer (set-point 0)",
        "controllers": study.controllers,
    }


def _write_csv(path: Path, fields, rows) -> Path:
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(fields))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v)
                             for k, v in row.items()})
    return path


def _figures(study: Study, out_dir: Path) -> list[Path]:
    from .plots import new_figure, plot_comparison, plot_signal

    settings = study.settings
    case = settings.case
    car0 = study.bump_series["Passive control"]
    who = (f"car 0: ms = {car0.ms[0]:.1f} kg, mu = {car0.mu[0]:.1f} kg, "
           f"{'with' if any(settings.noise.std) else 'without'} sensor noise")
    bump = case.bump()
    paths = []
    for number, metric in ((3, "swsc"), (4, "dtlc"), (5, "acc")):
        fig, axes = new_figure(1, 1, row_height=3.4)
        ax = plot_comparison(study.bump_series, metric, axes[0, 0],
                             title=f"Figure {number}. The {_CAPTIONS[metric]} under the "
                                   f"impulse excitation\n({1000 * bump.height_m:g} mm x "
                                   f"{bump.length_m:g} m bump at {bump.speed_kmh:g} km/h; "
                                   f"{who})")
        ax.axvspan(bump.start_s, bump.start_s + bump.duration_s, color="0.9", zorder=0,
                   label="wheel on the bump")
        ax.legend(loc="upper right", fontsize="small", ncols=3)
        path = out_dir / f"fig{number}_bump_{metric}.png"
        fig.savefig(path, dpi=120)
        paths.append(path)

    letters = dict(zip(case.road_classes, "abcdefgh"))
    fig, axes = new_figure(len(case.road_classes), 1)
    for ax, road_class in zip(axes[:, 0], case.road_classes):
        plot_signal(study.random_series[road_class]["Passive control"], "road_height", ax,
                    color="black", label="_road", linestyle="-", linewidth=0.8)
        ax.set_title(f"({letters[road_class]}) Road pavement under the national standard "
                     f"{road_class}-grade road surface (Gq = "
                     f"{ROAD_CLASSES[road_class] * 1e6:g}e-6 m³, {case.speed_kmh:g} km/h)",
                     fontsize="medium")
    fig.suptitle("Figure 6. The simulation curve of road pavement (car 0's road, after "
                 f"{settings.warmup_s:g} s warm-up)", fontsize="medium")
    path = out_dir / "fig6_road_profiles.png"
    fig.savefig(path, dpi=120)
    paths.append(path)

    for number, metric in ((7, "swsc"), (8, "dtlc"), (9, "acc")):
        fig, axes = new_figure(len(case.road_classes), 1)
        for ax, road_class in zip(axes[:, 0], case.road_classes):
            plot_comparison(study.random_series[road_class], metric, ax,
                            title=f"({letters[road_class]}) under the national standard "
                                  f"{road_class}-grade road surface")
        fig.suptitle(f"Figure {number}. The {_CAPTIONS[metric]} under random excitation\n"
                     f"({who}, after {settings.warmup_s:g} s warm-up)", fontsize="medium")
        path = out_dir / f"fig{number}_random_{metric}.png"
        fig.savefig(path, dpi=120)
        paths.append(path)
    return paths


def _report_markdown(study: Study, t3, t4, bump_rows, found, figures) -> str:
    s = study.settings
    case = s.case
    sim = study.random[case.road_classes[0]]["Passive control"]
    car = case.car
    cols = [(m, c) for m in PERFORMANCE for c in TABLE_CLASSES]
    head = ["Method"] + [f"{_METRIC_NAMES[m]} {c}" for m, c in cols]
    md = [
        "# Reproduction of Fu et al. (2023), section 4",
        "",
        "Fu, Wu, Yu, Feng, Zhang, Zhang, \"Linear Quadratic Optimal Control with the Finite "
        "State for Suspension System\", *Machines* 2023, 11, 127. Every number below except "
        "the paper's own was computed by this run of `suspensim reproduce` "
        f"({s.samples} sampled cars, seed {s.seed}).",
        "",
        "## Settings",
        "",
        markdown_table(["Setting", "Value", "Source"], [
            ["Vehicle", f"ms {car.ms:g} kg, mu {car.mu:g} kg, kt {car.kt:g} N/m, ct "
                        f"{car.ct:g} N s/m, ks {car.ks:g} N/m, cs {car.cs:g} N s/m, z_max "
                        f"{1000 * car.z_max:g} mm", "Table 1 (masses at the midpoints)"],
            ["Mass uncertainty", f"ms uniform on {case.ranges.ms}, mu uniform on "
                                 f"{case.ranges.mu} kg, {s.samples} cars", "Table 1; number "
                                 "of cars ours"],
            ["LQR weights q1..q4", ", ".join(f"{q:g}" for q in case.lqr_weights), "Table 2"],
            ["FSLQR weights", ", ".join(f"{q:g}" for q in case.fslqr_weights), "Table 2"],
            ["PID Kp, Ki, Kd", ", ".join(f"{q:g}" for q in case.pid_gains), "Table 2"],
            ["PID integrator leak", f"{case.controller('PID').leak_hz:g} Hz", "ours: a pure "
             "integrator of a noisy accelerometer drifts without bound and has no "
             "stationary RMS"],
            ["Time step", f"{1000 * case.dt:g} ms", "Table 2"],
            ["Speed", f"{case.speed_kmh:g} km/h", "section 4"],
            ["Bump", f"A_b {1000 * case.bump_height_m:g} mm, L {case.bump_length_m:g} m "
                     f"({case.bump().duration_s:.3f} s on the bump), {s.bump_duration_s:g} s "
                     "recorded", "eq. 23; L printed as 6 mm, read as 6 m (0.6 ms is shorter "
                                 "than one step); duration ours"],
            ["Random roads", "ISO 8608 classes " + ", ".join(
                f"{c} (Gq = {ROAD_CLASSES[c] * 1e6:g}e-6 m³)" for c in case.road_classes)
             + ", f0 0.0628 Hz, n0 0.1 1/m, one realisation per car", "eq. 24; B's Gq "
                                                                     "from ISO 8608"],
            ["Road filter gain", "2 pi n0 sqrt(Gq(n0) V)", "ours: eq. 24 prints sqrt(Gq) V, "
             "which is not dimensionally consistent; this form has the ISO 8608 PSD "
             "(roads.RandomRoad)"],
            ["White noise", "one-sided PSD 1 (autocorrelation 0.5 delta)", "eq. 24 'power "
             "spectrum 1', read as one-sided"],
            ["Random-road runs", f"{s.random_duration_s:g} s recorded after "
                                 f"{s.warmup_s:g} s warm-up", "ours (not stated)"],
            ["Sensor noise", f"travel {1000 * s.noise.std[0]:g} mm, acceleration "
                             f"{s.noise.std[1]:g} m/s² (white, std per 1 ms sample)",
             "ours (sensors.SensorNoise; the paper cites [23] without values)"],
            ["What each law reads", "LQR: the ideal state x; FSLQR: noisy sensors and its "
             "last force, applied one step later (eq. 19-22); PID: the noisy accelerometer; "
             "passive: nothing", "LQR as in the paper ('full state')"],
            ["Same cars, roads, noise", "every controller meets the same sampled cars, "
                                        "road realisations and sensor noise (one seed)",
             "ours"],
        ]),
        "",
        "Exact values are the stationary RMS of the nominal car from the discrete "
        "Lyapunov equation (analysis.stationary_stats, with the same sensor noise), with "
        "no sampling error. Monte Carlo values pool every sample of every car (the square "
        "root of the mean of the cars' mean squares); ± is the standard deviation of the "
        "cars' own RMS, which mixes the mass uncertainty with the scatter of a finite "
        f"{s.random_duration_s:g} s record (the passive body mode has only "
        f"{100 * _body_damping_ratio(case.car):.1f} % damping, so its RMS varies a lot from "
        "one road realisation to the next). The mass ranges alone move the exact RMS by at "
        f"most {100 * _mass_effect(study):.1f} % (exact RMS of the four corner cars of "
        "Table 1's ranges). Largest difference between the Monte Carlo and the exact RMS "
        f"over Table 3: {100 * _mc_exact_gap(t3):.1f} %.",
        "",
        "## Table 3: RMS of the random-road responses",
        "",
        "Ours (Monte Carlo RMS ± std of the cars' RMS) / exact / paper.",
        "",
        markdown_table(head, [[r["method"]] + [
            f"{_fmt(r[f'{m}_{c}_ours'])} ± {_fmt(r[f'{m}_{c}_std'], 2)} / "
            f"{_fmt(r[f'{m}_{c}_exact'])} / {_fmt(r[f'{m}_{c}_paper'])}" for m, c in cols]
            for r in t3]),
        "",
        "## Table 4: improvement over passive under random excitation, %",
        "",
        "Ours (from the Monte Carlo RMS; 5-95 % range of the per-car improvement, each car "
        "against passive on its own road) / exact "
        "/ paper.",
        "",
        markdown_table(head, [[r["method"]] + [
            f"{r[f'{m}_{c}_ours']:+.2f} ({r[f'{m}_{c}_p05']:+.1f}..{r[f'{m}_{c}_p95']:+.1f}) "
            f"/ {r[f'{m}_{c}_exact']:+.2f} / {r[f'{m}_{c}_paper']:+.2f}" for m, c in cols]
            for r in t4]),
        "",
        "## Bump (no table in the paper)",
        "",
        "Mean over the cars of each car's peak |value| (largest over the cars in brackets), "
        f"over the {s.bump_duration_s:g} s from the wheel reaching the bump.",
        "",
        markdown_table(["Method", "SWSc peak", "DTLc peak", "acceleration peak (m/s²)",
                   "force peak (N)"],
                  [[r["method"], f"{r['swsc_peak']:.4f} ({r['swsc_peak_max']:.4f})",
                    f"{r['dtlc_peak']:.4f} ({r['dtlc_peak_max']:.4f})",
                    f"{r['acc_peak']:.3f} ({r['acc_peak_max']:.3f})",
                    f"{r['force_peak']:.0f}"] for r in bump_rows]),
        "",
        "## FSLQR with our optimised weights (for comparison)",
        "",
        markdown_table(["Road", "SWSc", "DTLc", "acceleration (m/s²)"], [
            [c] + [f"{pooled_rms(_ok(study.optimised['random'][c], m)):.4f} (exact "
                   f"{study.optimised['exact'][c][m]:.4f})" for m in PERFORMANCE]
            for c in case.road_classes]),
        "",
        "## Findings",
        "",
    ]
    for i, f in enumerate(found, 1):
        md += [f"### {i}. {f['id']}: {f['verdict']}", "",
               f"- Paper: {f['claim']}", f"- Ours: {f['ours']}"]
        if f["why"]:
            md.append(f"- Why: {f['why']}")
        md.append("")
    diverged = {f"{c} {m}": int((~study.random[c][m].ok).sum())
                for c in case.road_classes for m in METHODS}
    diverged.update({f"bump {m}": int((~study.bump[m].ok).sum()) for m in METHODS})
    n_div = sum(diverged.values())
    md += ["## Runs", "",
           f"Cars that diverged: {n_div}" + ("" if not n_div else " (" + ", ".join(
               f"{k}: {v}" for k, v in diverged.items() if v) + ")") + ". "
           f"Wall-clock: random roads {study.timings['random_roads_s']:.1f} s, bump "
           f"{study.timings['bump_s']:.1f} s, optimised FSLQR "
           f"{study.timings['optimised_fslqr_s']:.1f} s. Car 0 of the figures has ms = "
           f"{sim.ms[0]:.1f} kg, mu = {sim.mu[0]:.1f} kg.", "",
           "## Figures", ""]
    md += [f"![{p.stem}]({p.name})" for p in figures]
    md.append("")
    return "\n".join(md)


def reproduce(out_dir: Path, *, samples: int = 200, seed: int = 0,
              log: Callable[[str], None] | None = None, **options) -> list[Path]:
    """Rerun the paper's section 4 and write its tables, figures and a report.

    Parameters
    ----------
    out_dir : Path
        Directory to write into (created if missing).
    samples, seed : int
        Monte Carlo cars and seed.
    log : callable, optional
        Called with one line per stage (progress).
    **options
        Further :class:`ReproductionSettings` fields (e.g. ``random_duration_s``).

    Returns
    -------
    list of Path
        The files written: table3.csv, table4.csv, bump.csv, results.json, the figures
        fig3..fig9 (PNG) and report.md.

    Raises
    ------
    SuspensionError
        Bad settings, or ``out_dir`` is a file.
    """
    allowed = set(ReproductionSettings.__dataclass_fields__) - {"samples", "seed"}
    unknown = set(options) - allowed
    if unknown:
        raise SuspensionError(f"unknown reproduction option(s) {sorted(unknown)}; allowed: "
                              f"{', '.join(sorted(allowed))}")
    settings = ReproductionSettings(samples=samples, seed=seed, **options)
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise SuspensionError(f"out_dir must be a directory; {str(out_dir)!r} is a file")
    say = log or (lambda msg: None)
    clock = time.perf_counter()
    study = run_study(settings, say)
    t3, t4, bump_rows = table3_rows(study), table4_rows(study), _bump_rows(study)
    found = findings(study)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = [_write_csv(out_dir / "table3.csv", TABLE3_FIELDS, t3),
               _write_csv(out_dir / "table4.csv", TABLE4_FIELDS, t4),
               _write_csv(out_dir / "bump.csv", bump_rows[0].keys(), bump_rows)]
    say("drawing Figures 3-9")
    figure_clock = time.perf_counter()
    figures = _figures(study, out_dir)
    study.timings["figures_s"] = time.perf_counter() - figure_clock
    study.timings["total_s"] = time.perf_counter() - clock
    results = {
        "settings": _settings_record(settings, study),
        "table3": t3,
        "table4": t4,
        "bump": bump_rows,
        "bump_car0": _bump_phases(study),
        "exact_noise_free": study.exact_noise_free,
        "exact_mass_corners": study.mass_corners,
        "exact_pid_slow_leak": study.pid_leak,
        "fslqr_optimised": {
            "weights": study.optimised["weights"], "gain": study.optimised["gain"],
            "k3_plus_k4": study.optimised["k3_plus_k4"],
            "objective": study.optimised["objective"],
            "rms": {c: {m: pooled_rms(_ok(r, m)) for m in PERFORMANCE}
                    for c, r in study.optimised["random"].items()},
            "exact": {c: {m: v[m] for m in PERFORMANCE}
                      for c, v in study.optimised["exact"].items()},
        },
        "findings": found,
        "timings_s": study.timings,
        "files": [p.name for p in written + figures] + ["results.json", "report.md"],
    }
    path = out_dir / "results.json"
    path.write_text(json.dumps(to_jsonable(results), indent=2, allow_nan=False) + "\n")
    written.append(path)
    written += figures
    path = out_dir / "report.md"
    path.write_text(_report_markdown(study, t3, t4, bump_rows, found, figures))
    written.append(path)
    say(f"done in {study.timings['total_s']:.1f} s")
    return written
