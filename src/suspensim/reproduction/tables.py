"""Tables 3-4 and the bump table of a rerun, with the pooled RMS and the spread over the cars."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..metrics import improvement
from ..paper import METHODS, TABLE3, TABLE4, TABLE_CLASSES, table_column
from ..signals import PERFORMANCE
from ..simulation import SimulationResult
from .run import ReproductionRun

__all__ = [
    "TABLE3_KINDS",
    "TABLE4_KINDS",
    "TABLE3_FIELDS",
    "TABLE4_FIELDS",
    "ReproductionTables",
    "tables",
    "pooled_rms",
    "ok_rms",
    "spread",
    "table3_rows",
    "table4_rows",
    "bump_rows",
    "bump_phases",
    "optimised_rms",
    "mass_effect",
    "mc_exact_gap",
    "Z95",
    "mean_halfwidth",
    "improvement_halfwidth",
]

#: The two-sided 95 % point of the normal distribution: a Monte Carlo mean of n cars lies
#: within Z95 std / sqrt(n) of the value an infinite fleet gives, 19 times in 20.
Z95 = 1.959963984540054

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


def ok_rms(result: SimulationResult, metric: str) -> np.ndarray:
    """The RMS of ``metric`` of the cars that finished."""
    return result.rms[metric][result.ok]


def pooled_rms(values) -> float:
    """RMS over every sample of every car: sqrt of the mean of the cars' mean squares.

    Unlike the mean of the cars' RMS it has no bias from the square root, so it estimates
    the stationary RMS; the cars' own RMS scatter widely over a finite record.
    """
    values = np.asarray(values, dtype=float)
    return float(np.sqrt(np.mean(values * values))) if values.size else math.nan


def spread(values: np.ndarray) -> dict[str, float]:
    """Pooled RMS (``ours``), standard deviation and 5th/95th percentiles of the cars' RMS."""
    if values.size == 0:
        return {"ours": math.nan, "std": math.nan, "p05": math.nan, "p95": math.nan}
    return {"ours": pooled_rms(values), "std": float(np.std(values, ddof=1))
            if values.size > 1 else 0.0,
            "p05": float(np.percentile(values, 5)), "p95": float(np.percentile(values, 95))}


def _rows(run: ReproductionRun, kinds: tuple[str, ...],
          cell: Callable[[ReproductionRun, str, str, str], dict]) -> list[dict]:
    """One row per method of the cells ``cell(run, method, metric, road_class)``."""
    rows = []
    for method in METHODS:
        row = {"method": method}
        for metric in PERFORMANCE:
            for road_class in TABLE_CLASSES:
                values = cell(run, method, metric, road_class)
                col = table_column(metric, road_class)
                row.update({f"{col}_{k}": values[k] for k in kinds})
        rows.append(row)
    return rows


def _table3_cell(run: ReproductionRun, method: str, metric: str, road_class: str) -> dict:
    cell = spread(ok_rms(run.random[road_class][method], metric))
    cell["paper"] = TABLE3[method][table_column(metric, road_class)]
    cell["exact"] = run.exact[road_class][method][metric]
    return cell


def _table4_cell(run: ReproductionRun, method: str, metric: str, road_class: str) -> dict:
    ours = run.random[road_class][method]
    base = run.random[road_class]["Passive control"]
    both = ours.ok & base.ok
    # each car against passive on the same road with the same noise
    per_car = improvement(ours.rms[metric][both], base.rms[metric][both])
    return {
        "ours": improvement(pooled_rms(ok_rms(ours, metric)), pooled_rms(ok_rms(base, metric))),
        "paper": TABLE4[method][table_column(metric, road_class)],
        "exact": improvement(run.exact[road_class][method][metric],
                             run.exact[road_class]["Passive control"][metric]),
        "p05": float(np.percentile(per_car, 5)) if both.any() else math.nan,
        "p95": float(np.percentile(per_car, 95)) if both.any() else math.nan,
    }


def table3_rows(run: ReproductionRun) -> list[dict]:
    """Table 3 with our numbers: one dict per method, keys :data:`TABLE3_FIELDS`."""
    return _rows(run, TABLE3_KINDS, _table3_cell)


def table4_rows(run: ReproductionRun) -> list[dict]:
    """Table 4 with our numbers: improvement over passive, %, keys :data:`TABLE4_FIELDS`."""
    return _rows(run, TABLE4_KINDS, _table4_cell)


def bump_rows(run: ReproductionRun) -> list[dict]:
    """Mean over the cars of the peak and RMS of each output under the bump."""
    rows = []
    for method in METHODS:
        result = run.bump[method]
        row = {"method": method}
        for metric in PERFORMANCE:
            row[f"{metric}_peak"] = float(np.mean(result.peak[metric][result.ok]))
            row[f"{metric}_peak_max"] = float(np.max(result.peak[metric][result.ok]))
            row[f"{metric}_rms"] = float(np.mean(result.rms[metric][result.ok]))
        row["force_peak"] = float(np.mean(result.peak["force"][result.ok]))
        rows.append(row)
    return rows


def bump_phases(run: ReproductionRun) -> dict[str, dict[str, float]]:
    """Car 0's largest |SWSc| and |DTLc| while the bump rises (t <= L/2V) and after it."""
    bump = run.settings.case.bump()
    out = {}
    for method, result in run.bump_series.items():
        t = result.time - bump.start
        phases = (("rise", t <= 0.5 * bump.duration), ("after", t > bump.duration))
        out[method] = {
            f"{metric}_{phase}": float(np.max(np.abs(result.signals[metric][0][mask])))
            for metric in ("swsc", "dtlc") for phase, mask in phases
        }
        clean = run.bump_series_noise_free[method].signals["acc"][0]
        # the part of the body acceleration that the sensor noise makes: how rough the curve is
        out[method]["acc_noise_rms"] = float(np.sqrt(np.mean(
            (result.signals["acc"][0] - clean) ** 2)))
    return out


def optimised_rms(run: ReproductionRun) -> dict[str, dict[str, float]]:
    """Pooled Monte Carlo RMS of FSLQR with the optimised weights, ``[road_class][metric]``."""
    return {c: {m: pooled_rms(ok_rms(r, m)) for m in PERFORMANCE}
            for c, r in run.optimised["random"].items()}


def mass_effect(run: ReproductionRun) -> float:
    """Largest relative change of an exact RMS between the nominal and a corner car."""
    return max(abs(v / run.exact[c][m][metric] - 1.0)
               for c, by_method in run.mass_corners.items()
               for m, by_metric in by_method.items()
               for metric, values in by_metric.items() for v in values)


def mc_exact_gap(table3: list[dict]) -> float:
    """Largest relative difference between a Monte Carlo and an exact RMS of Table 3."""
    return max(abs(r[f"{table_column(m, c)}_ours"] / r[f"{table_column(m, c)}_exact"] - 1.0)
               for r in table3 for m in PERFORMANCE for c in TABLE_CLASSES)


def mean_halfwidth(values) -> float:
    """Half-width of the 95 % interval of the mean of ``values``, ``Z95 std / sqrt(n)``."""
    values = np.asarray(values, dtype=float)
    if values.size < 2:
        return math.nan
    return float(Z95 * np.std(values, ddof=1) / math.sqrt(values.size))


def improvement_halfwidth(run: ReproductionRun, method: str, metric: str,
                          road_class: str) -> float:
    """95 % half-width, in points, of the mean per-car improvement over passive (Table 4).

    Each car is set against passive on its own road with its own noise, as for Table 4's
    5-95 % range; the interval is that of the mean over the cars, the sampling error of
    the ``_ours`` value.
    """
    ours = run.random[road_class][method]
    base = run.random[road_class]["Passive control"]
    both = ours.ok & base.ok
    return mean_halfwidth(improvement(ours.rms[metric][both], base.rms[metric][both]))


@dataclass(frozen=True)
class ReproductionTables:
    """The tables of one rerun: Table 3, Table 4, the bump table and car 0's bump phases."""

    table3: list[dict]
    table4: list[dict]
    bump: list[dict]
    bump_car0: dict[str, dict[str, float]]

    def by_method(self, table: str) -> dict[str, dict]:
        """The rows of ``table`` ("table3", "table4" or "bump") by method."""
        return {r["method"]: r for r in getattr(self, table)}


def tables(run: ReproductionRun) -> ReproductionTables:
    """Every table of ``run``."""
    return ReproductionTables(table3_rows(run), table4_rows(run), bump_rows(run),
                              bump_phases(run))
