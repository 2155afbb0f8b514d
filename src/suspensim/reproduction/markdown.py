"""report.md of a rerun: its settings, tables, findings and figures in Markdown."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._markdown import markdown_table
from ..paper import METHODS, PRINTED_BUMP_LENGTH_M, TABLE_CLASSES
from ..roads import ROAD_CLASSES
from ..signals import PERFORMANCE
from ..vehicle import QuarterCar
from ._format import METRIC_NAMES, fmt_number
from .findings import Finding
from .run import ReproductionRun
from .tables import (
    ReproductionTables,
    improvement_halfwidth,
    mass_effect,
    mc_exact_gap,
    mean_halfwidth,
    optimised_rms,
)

__all__ = ["report_markdown", "FINDING_TITLES"]

#: Each finding's heading in words (its id is the key in results.json).
FINDING_TITLES = {
    "limits": "SWSc and DTLc stay below their limits",
    "swsc_raised": "Active control raises the suspension travel (SWSc)",
    "acc_cut": "Active control cuts the body acceleration by about 80 %",
    "dtlc": "FSLQR improves the tyre load (DTLc), LQR and PID worsen it",
    "b_vs_c": "Road B gives smaller responses than road C, with the same improvements",
    "bump": "Over the bump the active laws are smaller than passive and alike",
    "absolute_level": "Table 3's absolute RMS values",
    "published_tables": "Table 4 follows from Table 3",
    "fslqr_weights": "Table 2's FSLQR weights solve eq. 15-18",
}
_ACTIVE = ("LQR", "FSLQR", "PID")

_CELLS = [(m, c) for m in PERFORMANCE for c in TABLE_CLASSES]
_HEAD = ["Method"] + [f"{METRIC_NAMES[m]} {c}" for m, c in _CELLS]


def _body_damping_ratio(car: QuarterCar) -> float:
    """Damping ratio of the passive body mode, cs / (2 sqrt(ks ms))."""
    return car.cs / (2.0 * math.sqrt(car.ks * car.ms))


def _settings(run: ReproductionRun) -> list[str]:
    s = run.settings
    case = s.case
    car = case.car
    road = case.random_road(case.road_classes[0])
    printed = dataclasses.replace(case, bump_length_m=PRINTED_BUMP_LENGTH_M).bump()
    return [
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
                     f"({case.bump().duration:.3f} s on the bump), {s.bump_duration_s:g} s "
                     "recorded",
             f"eq. 23; L printed as {1000 * PRINTED_BUMP_LENGTH_M:g} mm, read as "
             f"{case.bump_length_m:g} m ({1000 * printed.duration:.1f} ms is shorter than "
             "one step); duration ours"],
            ["Random roads", "ISO 8608 classes " + ", ".join(
                f"{c} (Gq = {ROAD_CLASSES[c] * 1e6:g}e-6 m³)" for c in case.road_classes)
             + f", f0 {road.f0:g} Hz, n0 {road.n0:g} 1/m, one realisation per car",
             "eq. 24; B's Gq from ISO 8608"],
            ["Road filter gain", "2 pi n0 sqrt(Gq(n0) V)", "ours: eq. 24 prints sqrt(Gq) V, "
             "which is not dimensionally consistent; this form has the ISO 8608 PSD "
             "(roads.RandomRoad)"],
            ["White noise", "one-sided PSD 1 (autocorrelation 0.5 delta)", "eq. 24 'power "
             "spectrum 1', read as one-sided"],
            ["Random-road runs", f"{s.random_duration_s:g} s recorded after "
                                 f"{s.warmup_s:g} s warm-up", "ours (not stated)"],
            ["Sensor noise", f"travel {1000 * s.noise.std[0]:g} mm, acceleration "
                             f"{s.noise.std[1]:g} m/s² RMS: densities "
                             f"{s.noise.travel_density:.3g} m/√Hz, "
                             f"{s.noise.acc_density:.3g} (m/s²)/√Hz through each sensor's "
                             f"{s.noise.bandwidth_hz:g} Hz first-order low-pass",
             "ours (sensors.SensorNoise; the paper cites [23] without values)"],
            ["What each law reads", "LQR: the ideal state x; FSLQR: noisy sensors and its "
             "last force, applied one step later (eq. 19-22); PID: the noisy accelerometer; "
             "passive: nothing", "LQR as in the paper ('full state')"],
            ["Same cars, roads, noise", "every controller meets the same sampled cars, "
                                        "road realisations and sensor noise (one seed)",
             "ours"],
        ]),
        "",
    ]


def _exact_and_monte_carlo(run: ReproductionRun, table3: list[dict]) -> list[str]:
    s = run.settings
    return [
        "Exact values are the stationary RMS of the nominal car from the discrete "
        "Lyapunov equation (analysis.stationary_stats, with the same sensor noise), with "
        "no sampling error. Monte Carlo values pool every sample of every car (the square "
        "root of the mean of the cars' mean squares); ± is the standard deviation of the "
        "cars' own RMS, which mixes the mass uncertainty with the scatter of a finite "
        f"{s.random_duration_s:g} s record (the passive body mode has only "
        f"{100 * _body_damping_ratio(s.case.car):.1f} % damping, so its RMS varies a lot from "
        "one road realisation to the next). The mass ranges alone move the exact RMS by at "
        f"most {100 * mass_effect(run):.1f} % (exact RMS of the four corner cars of "
        "Table 1's ranges). Largest difference between the Monte Carlo and the exact RMS "
        f"over Table 3: {100 * mc_exact_gap(table3):.1f} %.",
        "",
    ]


def _tables(run: ReproductionRun, tabs: ReproductionTables) -> list[str]:
    return [
        "## Table 3: RMS of the random-road responses",
        "",
        "Ours (Monte Carlo RMS ± std of the cars' RMS) / exact / paper.",
        "",
        markdown_table(_HEAD, [[r["method"]] + [
            f"{fmt_number(r[f'{m}_{c}_ours'])} ± {fmt_number(r[f'{m}_{c}_std'], 2)} / "
            f"{fmt_number(r[f'{m}_{c}_exact'])} / {fmt_number(r[f'{m}_{c}_paper'])}"
            for m, c in _CELLS] for r in tabs.table3]),
        "",
        "## Table 4: improvement over passive under random excitation, %",
        "",
        "Ours (from the Monte Carlo RMS; 5-95 % range of the per-car improvement, each car "
        "against passive on its own road) / exact / paper.",
        "",
        markdown_table(_HEAD, [[r["method"]] + [
            f"{r[f'{m}_{c}_ours']:+.2f} ({r[f'{m}_{c}_p05']:+.1f}..{r[f'{m}_{c}_p95']:+.1f}) "
            f"/ {r[f'{m}_{c}_exact']:+.2f} / {r[f'{m}_{c}_paper']:+.2f}" for m, c in _CELLS]
            for r in tabs.table4]),
        "",
        "## Bump (no table in the paper)",
        "",
        "Mean over the cars of each car's peak |value| (largest over the cars in brackets), "
        f"over the {run.settings.bump_duration_s:g} s from the wheel reaching the bump.",
        "",
        markdown_table(["Method", "SWSc peak", "DTLc peak", "acceleration peak (m/s²)",
                        "force peak (N)"],
                       [[r["method"], f"{r['swsc_peak']:.4f} ({r['swsc_peak_max']:.4f})",
                         f"{r['dtlc_peak']:.4f} ({r['dtlc_peak_max']:.4f})",
                         f"{r['acc_peak']:.3f} ({r['acc_peak_max']:.3f})",
                         f"{r['force_peak']:.0f}"] for r in tabs.bump]),
        "",
        "## FSLQR with our optimised weights (for comparison)",
        "",
        markdown_table(["Road", "SWSc", "DTLc", "acceleration (m/s²)"], [
            [c] + [f"{rms[m]:.4f} (exact {run.optimised['exact'][c][m]:.4f})"
                   for m in PERFORMANCE]
            for c, rms in optimised_rms(run).items()]),
        "",
    ]


def _improvement_interval(run: ReproductionRun, metrics: Sequence[str]) -> tuple[str, str]:
    width = max(improvement_halfwidth(run, m, k, c) for m in _ACTIVE for k in metrics
                for c in TABLE_CLASSES)
    return (f"Monte Carlo improvements (Table 4, {', '.join(METRIC_NAMES[k] for k in metrics)})",
            f"± {width:.1f} points at most")


def _basis(run: ReproductionRun, finding_id: str) -> tuple[str, str]:
    """What decides a finding's verdict, and the 95 % sampling interval of those numbers."""
    classes = run.settings.case.road_classes
    if finding_id == "limits":
        return ("the largest value over every car", "none: more cars can only raise a maximum")
    if finding_id in ("swsc_raised", "acc_cut", "dtlc"):
        return _improvement_interval(run, (finding_id.split("_")[0],))
    if finding_id == "b_vs_c":
        return _improvement_interval(run, PERFORMANCE)
    if finding_id == "bump":
        width = max(mean_halfwidth(run.bump[m].peak[k][run.bump[m].ok])
                    / np.mean(run.bump[m].peak[k][run.bump[m].ok])
                    for m in METHODS for k in PERFORMANCE)
        return ("Monte Carlo mean peaks under the bump", f"± {100 * width:.1f} % at most")
    if finding_id == "absolute_level":
        width = max(mean_halfwidth(run.random[c][m].rms[k][run.random[c][m].ok])
                    / np.sqrt(np.mean(run.random[c][m].rms[k][run.random[c][m].ok] ** 2))
                    for c in classes for m in METHODS for k in PERFORMANCE)
        return ("Monte Carlo RMS (Table 3) against the paper's", f"± {100 * width:.1f} % at most")
    if finding_id == "published_tables":
        return ("the paper's Tables 3 and 4 alone", "none (no simulation)")
    return ("the LQR design of Table 2's weights (Riccati)", "none (no simulation)")


def _summary(run: ReproductionRun, found: Sequence[Finding]) -> list[str]:
    rows = []
    for i, f in enumerate(found, 1):
        basis, interval = _basis(run, f.id)
        rows.append([str(i), FINDING_TITLES.get(f.id, f.id), f"**{f.verdict}**", basis,
                     interval])
    n = run.settings.samples
    return [
        "## Summary of the findings",
        "",
        markdown_table(["#", "Claim of the paper", "Verdict", "Decided on",
                        "95 % sampling interval"], rows),
        "",
        f"A sampling interval is that of a Monte Carlo mean over the {n} cars, 1.96 times "
        "the cars' standard deviation over sqrt(cars), the largest over the cells a verdict "
        "reads. A verdict whose margin to its threshold (stated under each finding) is "
        "smaller than this interval can change with `--samples` or `--seed`; one that "
        "rests on no simulation cannot.",
        "",
    ]


def _findings(found: Sequence[Finding]) -> list[str]:
    md = ["## Findings", ""]
    for i, f in enumerate(found, 1):
        md += [f"### {i}. {FINDING_TITLES.get(f.id, f.id)}: {f.verdict}", "",
               f"- Key in results.json: `{f.id}`", f"- Paper: {f.claim}", f"- Ours: {f.ours}"]
        if f.why:
            md.append(f"- Why: {f.why}")
        md.append("")
    return md


def _runs(run: ReproductionRun) -> list[str]:
    classes = run.settings.case.road_classes
    diverged = {f"{c} {m}": int((~run.random[c][m].ok).sum()) for c in classes for m in METHODS}
    diverged.update({f"bump {m}": int((~run.bump[m].ok).sum()) for m in METHODS})
    n_div = sum(diverged.values())
    car0 = run.random[classes[0]]["Passive control"]
    timings = run.timings
    return [
        "## Runs",
        "",
        f"Cars that diverged: {n_div}" + ("" if not n_div else " (" + ", ".join(
            f"{k}: {v}" for k, v in diverged.items() if v) + ")") + ". "
        f"Wall-clock: random roads {timings['random_roads_s']:.1f} s, bump "
        f"{timings['bump_s']:.1f} s, optimised FSLQR {timings['optimised_fslqr_s']:.1f} s. "
        f"Car 0 of the figures has ms = {car0.ms[0]:.1f} kg, mu = {car0.mu[0]:.1f} kg.",
        "",
    ]


def report_markdown(run: ReproductionRun, tabs: ReproductionTables, found: Sequence[Finding],
                    figures: Sequence[Path]) -> str:
    """The text of report.md.

    Parameters
    ----------
    run : ReproductionRun
    tabs : ReproductionTables
        The run's tables.
    found : sequence of Finding
        The run's findings, in order.
    figures : sequence of Path
        The figure files, linked by name (report.md sits beside them).

    Returns
    -------
    str
    """
    s = run.settings
    md = [
        "# Reproduction of Fu et al. (2023), section 4",
        "",
        "Fu, Wu, Yu, Feng, Zhang, Zhang, \"Linear Quadratic Optimal Control with the Finite "
        "State for Suspension System\", *Machines* 2023, 11, 127. Every number below except "
        "the paper's own was computed by this run of `suspensim reproduce` "
        f"({s.samples} sampled cars, seed {s.seed}).",
        "",
    ]
    md += _summary(run, found)
    md += _settings(run)
    md += _exact_and_monte_carlo(run, tabs.table3)
    md += _tables(run, tabs)
    md += _findings(found)
    md += _runs(run)
    md += ["## Figures", ""]
    md += [f"![{p.stem}]({p.name})" for p in figures]
    md.append("")
    return "\n".join(md)
