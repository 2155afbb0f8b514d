"""Each claim of the paper's section 4, what a rerun measures and whether the claim holds."""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..metrics import improvement
from ..paper import (
    ACC_CUT_ABOUT_PERCENT,
    METHODS,
    PAPER_CASE,
    PRINTED_BUMP_LENGTH_M,
    TABLE3,
    TABLE4,
    TABLE_CLASSES,
    table_column,
)
from ..roads import ROAD_CLASSES
from ..signals import PERFORMANCE
from ._format import METRIC_NAMES, fmt_number, fmt_percent
from .run import ReproductionRun
from .tables import ReproductionTables, ok_rms, pooled_rms, tables

__all__ = [
    "Verdict",
    "Finding",
    "FINDINGS",
    "findings",
    "limits",
    "swsc_raised",
    "acc_cut",
    "dtlc",
    "b_vs_c",
    "bump",
    "absolute_level",
    "published_tables",
    "fslqr_weights",
]

_ACTIVE = ("LQR", "FSLQR", "PID")
#: "Around 80 %" (section 4.2) read as within this many percentage points of it.
_ABOUT_TOLERANCE = 10.0
#: Our improvement of SWSc counts as the paper's size within this many points.
_SIZE_TOLERANCE = 5.0
#: "Similar" bump responses: every active law's mean peak within this factor of the others'.
_SIMILAR_FACTOR = 1.5
#: A cell of the paper's Table 4 follows its Table 3 within this many points.
_TABLE_TOLERANCE = 1.0
#: Table 3's RMS values count as reproduced, or partly, when every cell of ours is
#: within this fraction of the paper's.
_LEVEL_REPRODUCED, _LEVEL_PARTLY = 0.05, 0.5


class Verdict(enum.StrEnum):
    """Whether a claim of the paper holds in our rerun."""

    REPRODUCED = "reproduced"
    PARTLY = "partly reproduced"
    NOT = "not reproduced"


def _verdict(all_ok: bool, some_ok: bool = False) -> Verdict:
    return Verdict.REPRODUCED if all_ok else (Verdict.PARTLY if some_ok else Verdict.NOT)


@dataclass(frozen=True)
class Finding:
    """One claim of section 4 and what we find.

    Attributes
    ----------
    id : str
        Short name of the claim (the key in results.json).
    claim : str
        The paper's claim, with its numbers.
    ours : str
        Our numbers in words.
    verdict : Verdict
    why : str
        How the claim is read and, where it does not hold, what we know of the reason.
    """

    id: str
    claim: str
    ours: str
    verdict: Verdict
    why: str

    def to_dict(self) -> dict[str, str]:
        """The finding as results.json holds it."""
        return {**dataclasses.asdict(self), "verdict": self.verdict.value}


def _per_class(values: dict[str, list[float]]) -> str:
    """``"LQR C -28.1 %, B -28.3 %; FSLQR ..."`` from values by method, over the classes."""
    return "; ".join(f"{m} " + ", ".join(f"{c} {fmt_percent(v)}"
                                         for c, v in zip(TABLE_CLASSES, vals))
                     for m, vals in values.items())


def _ours(t4: dict[str, dict], metric: str) -> dict[str, list[float]]:
    """Our Table 4 improvements of ``metric`` by active method, over the classes."""
    return {m: [t4[m][f"{table_column(metric, c)}_ours"] for c in TABLE_CLASSES]
            for m in _ACTIVE}


def _paper_class_c(method: str, metric: str) -> float:
    return TABLE4[method][table_column(metric, TABLE_CLASSES[0])]


def _ideal(run: ReproductionRun) -> dict[str, dict[str, float]]:
    """Exact improvement over passive with ideal sensors, first road class."""
    noise_free = run.exact_noise_free[TABLE_CLASSES[0]]
    return {m: {k: improvement(noise_free[m][k], noise_free["Passive control"][k])
                for k in PERFORMANCE} for m in METHODS}


def limits(run: ReproductionRun, tabs: ReproductionTables) -> Finding:
    """SWSc and DTLc below 1 (sections 4.1 and 4.2)."""
    worst = {}
    for method in METHODS:
        peaks = [run.random[c][method].peak[m][run.random[c][method].ok]
                 for c in TABLE_CLASSES for m in ("swsc", "dtlc")]
        peaks += [run.bump[method].peak[m][run.bump[method].ok] for m in ("swsc", "dtlc")]
        worst[method] = float(max(np.max(p) for p in peaks))
    below = all(v < 1.0 for v in worst.values())
    return Finding(
        "limits",
        "SWSc and DTLc stay below 1 under the bump and on the B and C roads "
        "(travel within z_max, the tyre keeps contact).",
        "largest |SWSc| or |DTLc| over every car, road and time step: " + ", ".join(
            f"{m} {fmt_number(v, 3)}" for m, v in worst.items()) + ".",
        _verdict(below),
        "" if below else "at least one car exceeds 1: see results.json, bump and table3.",
    )


def _paper_span(method: str, metric: str) -> str:
    """The paper's Table 4 improvements of one row over the classes, smaller first."""
    values = sorted({f"{TABLE4[method][table_column(metric, c)]:.1f}" for c in TABLE_CLASSES},
                    key=lambda v: abs(float(v)))
    return " to ".join(values)


def swsc_raised(run: ReproductionRun, tabs: ReproductionTables) -> Finding:
    """Active control raises SWSc (Table 4: about -26 %)."""
    t3, t4 = tabs.by_method("table3"), tabs.by_method("table4")
    swsc = _ours(t4, "swsc")
    raised = {m: all(v < 0 for v in vals) for m, vals in swsc.items()}
    cells = [(k, c) for k in PERFORMANCE for c in TABLE_CLASSES]
    design_ratio = [TABLE3[m][table_column(k, c)] / t3[m][f"{table_column(k, c)}_exact"]
                    for m in ("LQR", "FSLQR") for k, c in cells]
    passive_ratio = [TABLE3["Passive control"][table_column(k, c)]
                     / t3["Passive control"][f"{table_column(k, c)}_exact"] for k, c in cells]
    off_size = [m for m, vals in swsc.items()
                if any(abs(v - t4[m][f"swsc_{c}_paper"]) > _SIZE_TOLERANCE
                       for c, v in zip(TABLE_CLASSES, vals))]
    return Finding(
        "swsc_raised",
        "Active control makes SWSc larger than passive (Table 4: " + ", ".join(
            f"{m} {_paper_span(m, 'swsc')} %" for m in _ACTIVE) + ").",
        _per_class(swsc) + ".",
        _verdict(all(raised.values()) and not off_size, any(raised.values())),
        "Larger than passive for: " + (", ".join(m for m in _ACTIVE if raised[m]) or "none")
        + ". " + ("" if not off_size else
                  f"The size differs by more than {_SIZE_TOLERANCE:g} points for "
                  + ", ".join(off_size)
                  + ". The paper gives the designs only as weights; we recompute the "
                    "gains from Table 2 on the nominal car. The paper's LQR and FSLQR "
                    f"RMS (Table 3) are {min(design_ratio):.2f}-{max(design_ratio):.2f} "
                    "times our exact ones while its passive RMS is "
                    f"{min(passive_ratio):.2f}-{max(passive_ratio):.2f} times ours, so "
                    "its active loops are not the ones Table 2 gives us."),
    )


def acc_cut(run: ReproductionRun, tabs: ReproductionTables) -> Finding:
    """Acceleration cut by around 80 %, LQR best, then FSLQR, then PID (section 4.2)."""
    t4 = tabs.by_method("table4")
    acc = _ours(t4, "acc")
    near = {m: all(abs(v - ACC_CUT_ABOUT_PERCENT) <= _ABOUT_TOLERANCE for v in vals)
            for m, vals in acc.items()}
    ideal = _ideal(run)
    order_ours = sorted(_ACTIVE, key=lambda m: -np.mean(acc[m]))
    order_paper = sorted(_ACTIVE, key=lambda m: -np.mean([t4[m][f"acc_{c}_paper"]
                                                          for c in TABLE_CLASSES]))
    return Finding(
        "acc_cut",
        f"LQR, FSLQR and PID cut the sprung-mass acceleration by around "
        f"{ACC_CUT_ABOUT_PERCENT:g} % (Table 4: "
        + ", ".join(f"{_paper_class_c(m, 'acc'):.1f}" for m in _ACTIVE)
        + " %); numerically LQR is slightly better than FSLQR and FSLQR slightly better "
          "than PID.",
        _per_class(acc)
        + f". Best to worst: {', '.join(order_ours)} (paper: {', '.join(order_paper)}).",
        _verdict(all(near.values()) and order_ours == order_paper, any(near.values())),
        f"'Around {ACC_CUT_ABOUT_PERCENT:g} %' is read as within {_ABOUT_TOLERANCE:g} points "
        f"of {ACC_CUT_ABOUT_PERCENT:g} %. "
        + ("" if order_ours == order_paper else
           "The ranking differs, and not because of our sensor noise: with ideal sensors "
           "(exact, class C) the improvements are " + ", ".join(
               f"{m} {fmt_percent(ideal[m]['acc'])}" for m in _ACTIVE)
           + ". The gap between FSLQR and PID is small in the paper too "
             f"({abs(_paper_class_c('FSLQR', 'acc') - _paper_class_c('PID', 'acc')):.1f} "
             "points)."),
    )


def dtlc(run: ReproductionRun, tabs: ReproductionTables) -> Finding:
    """FSLQR improves DTLc; LQR and PID worsen it, LQR most (Table 4)."""
    values = _ours(tabs.by_method("table4"), "dtlc")
    means = {m: np.mean(v) for m, v in values.items()}
    checks = {
        "FSLQR improves DTLc": all(v > 0 for v in values["FSLQR"]),
        "LQR worsens DTLc": all(v < 0 for v in values["LQR"]),
        "PID worsens DTLc": all(v < 0 for v in values["PID"]),
        "LQR worsens it most": means["LQR"] < min(means["PID"], means["FSLQR"]),
    }
    first = TABLE_CLASSES[0]
    leak = run.pid_leak[first]
    return Finding(
        "dtlc",
        f"FSLQR improves DTLc (Table 4: {fmt_percent(_paper_class_c('FSLQR', 'dtlc'))}) "
        f"while full-state LQR ({fmt_percent(_paper_class_c('LQR', 'dtlc'))}) and "
        f"PID ({fmt_percent(_paper_class_c('PID', 'dtlc'))}) worsen it, LQR most.",
        _per_class(values) + ".",
        _verdict(all(checks.values()), any(checks.values())),
        "" if all(checks.values()) else
        "Holds: " + ", ".join(name for name, ok in checks.items() if ok)
        + ". Fails: " + ", ".join(name for name, ok in checks.items() if not ok)
        + f". The paper's PID changes DTLc by only "
          f"{fmt_percent(_paper_class_c('PID', 'dtlc'))}, ours by "
          f"{fmt_percent(values['PID'][0])}: a small effect either way. It is not our sensor "
          f"noise (ideal sensors, exact: {fmt_percent(_ideal(run)['PID']['dtlc'])}) nor our "
          f"integrator leak (leak {leak['leak_hz']:g} Hz, exact: "
        + fmt_percent(improvement(leak["dtlc"], run.exact[first]["Passive control"]["dtlc"]))
        + "); the paper does not say how its Simulink PID was discretised or what it read.",
    )


def b_vs_c(run: ReproductionRun, tabs: ReproductionTables) -> Finding:
    """Road B against road C: smaller responses, the same improvements."""
    t3, t4 = tabs.by_method("table3"), tabs.by_method("table4")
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
    return Finding(
        "b_vs_c",
        "The B road gives smaller responses than C, with the same improvements over "
        f"passive on both (Table 4's B and C columns agree within {gap_paper:.2f} points).",
        f"B/C RMS ratio {min(span):.3f} to {max(span):.3f} over every method and metric "
        f"(linear theory without noise: sqrt({ROAD_CLASSES['B'] * 1e6:g}/"
        f"{ROAD_CLASSES['C'] * 1e6:g}) = {linear:.3f}); paper "
        f"{min(span_paper):.3f} to {max(span_paper):.3f} without PID, PID "
        + ", ".join(f"{metric} {ratio_paper['PID'][metric]:.3f}" for metric in PERFORMANCE)
        + f". Improvements on B and C agree within {gap:.2f} points.",
        _verdict(max(span) < 1.0 and gap <= max(2.0, 2 * gap_paper), max(span) < 1.0),
        "The car, the controllers and the road filter are linear, so without sensor "
        f"noise every RMS scales with sqrt(Gq): B/C = {linear:.3f} exactly; the noise, "
        "which is the same on both roads, lifts the ratio a little for the laws that "
        f"read sensors. The paper's ratio of about {np.mean(span_paper):.1f} for LQR, FSLQR "
        "and passive fits neither sqrt(Gq) nor Gq; its PID ratios (SWSc, DTLc near 1, "
        f"acceleration near {ratio_paper['PID']['acc']:.1f}) are impossible for a linear "
        "loop, and its Table 3 PID class C entries disagree with its own Table 4 (finding "
        "'published tables').",
    )


def bump(run: ReproductionRun, tabs: ReproductionTables) -> Finding:
    """Under the bump: smaller SWSc and DTLc than passive after a larger start (section 4.1)."""
    peaks, phases = tabs.by_method("bump"), tabs.bump_car0
    passive = phases["Passive control"]
    smaller = {m: phases[m]["swsc_after"] < passive["swsc_after"]
               and phases[m]["dtlc_after"] < passive["dtlc_after"] for m in _ACTIVE}
    early = {m: phases[m]["swsc_rise"] > passive["swsc_rise"] for m in _ACTIVE}
    acc_small = {m: peaks[m]["acc_peak"] < 0.5 * peaks["Passive control"]["acc_peak"]
                 for m in _ACTIVE}
    rough = {m: phases[m]["acc_noise_rms"] for m in _ACTIVE}
    fs_roughest = sorted(_ACTIVE, key=lambda m: rough[m])[-1] == "FSLQR"
    similar = {metric: max(peaks[m][f"{metric}_peak"] for m in _ACTIVE)
               / min(peaks[m][f"{metric}_peak"] for m in _ACTIVE) for metric in PERFORMANCE}
    alike = all(v <= _SIMILAR_FACTOR for v in similar.values())
    holds = [all(smaller.values()), all(early.values()), all(acc_small.values()), alike,
             fs_roughest]
    case = run.settings.case
    printed = dataclasses.replace(case, bump_length_m=PRINTED_BUMP_LENGTH_M).bump()
    return Finding(
        "bump",
        "Under the bump, LQR, FSLQR and PID give much smaller SWSc and DTLc than "
        "passive except that SWSc is larger at the beginning, a much smaller "
        "acceleration, similar responses to each other, and LQR and PID curves "
        "slightly smoother than FSLQR's.",
        "car 0, largest |SWSc| while the bump rises / after the bump: " + ", ".join(
            f"{m} {phases[m]['swsc_rise']:.3f} / {phases[m]['swsc_after']:.3f}"
            for m in METHODS)
        + "; largest |DTLc| while it rises / after it: " + ", ".join(
            f"{m} {phases[m]['dtlc_rise']:.3f} / {phases[m]['dtlc_after']:.3f}"
            for m in METHODS)
        + "; mean peak acceleration over the cars: " + ", ".join(
            f"{m} {peaks[m]['acc_peak']:.3f} m/s²" for m in METHODS)
        + "; largest / smallest mean peak among LQR, FSLQR, PID: " + ", ".join(
            f"{METRIC_NAMES[k]} {v:.2f}" for k, v in similar.items())
        + "; acceleration RMS caused by the sensor noise: " + ", ".join(
            f"{m} {rough[m]:.4f} m/s²" for m in _ACTIVE) + ".",
        _verdict(all(holds), any(holds)),
        "'At the beginning' is read as while the bump rises (the first L/2V = "
        f"{0.5 * case.bump().duration:.2f} s), 'much smaller' acceleration as less than "
        f"half of passive's peak, 'similar' as mean peaks within a factor {_SIMILAR_FACTOR:g} "
        "of each other. Smoothness is the RMS difference between car 0's acceleration with "
        "and without sensor noise (full-state LQR reads the ideal state, so its curve has "
        "none). "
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
        + f"The paper's L = {1000 * PRINTED_BUMP_LENGTH_M:g} mm is read as "
          f"{case.bump_length_m:g} m (a {1000 * printed.duration:.1f} ms bump is shorter "
          "than one time step).",
    )


def absolute_level(run: ReproductionRun, tabs: ReproductionTables) -> Finding:
    """Table 3's RMS values, the passive car's above all."""
    t3 = tabs.by_method("table3")
    passive_ratio = {c: {metric: TABLE3["Passive control"][f"{metric}_{c}"]
                         / t3["Passive control"][f"{metric}_{c}_exact"]
                         for metric in PERFORMANCE} for c in TABLE_CLASSES}
    err = max(abs(t3[m][f"{metric}_{c}_ours"] / t3[m][f"{metric}_{c}_paper"] - 1)
              for m in METHODS for metric in PERFORMANCE for c in TABLE_CLASSES)
    return Finding(
        "absolute_level",
        "Table 3's RMS values.",
        "paper / ours (exact) for the passive car: " + "; ".join(
            f"class {c}: " + ", ".join(f"{METRIC_NAMES[k]} {v:.3f}" for k, v in r.items())
            for c, r in passive_ratio.items())
        + f"; over all cells our RMS differs from the paper's by up to {100 * err:.1f} %"
        + _level_margin(err) + ".",
        _verdict(err <= _LEVEL_REPRODUCED, err <= _LEVEL_PARTLY),
        "The passive car has no controller, so its RMS depends only on Table 1 and "
        "the road: a paper/ours ratio that is the same for SWSc, DTLc and "
        "acceleration points to a road of a different amplitude, not to the car, and "
        "a ratio that differs between B and C to roads whose Gq ratio is not ISO "
        f"8608's 1:{ROAD_CLASSES['C'] / ROAD_CLASSES['B']:g} (finding 'b_vs_c'). "
        "Eq. 24 as printed (sqrt(Gq) V) would make our roads sqrt(V) = "
        f"{math.sqrt(run.settings.case.speed_kmh / 3.6):.2f} times rougher, far "
        "more than this; the paper does not say what power its Simulink white-noise "
        "block had. The improvements of Table 4 do not depend on the road's amplitude.",
    )


def _level_margin(err: float) -> str:
    """How far ``err`` is from the nearer threshold of :func:`absolute_level`'s verdict."""
    nearer = min((_LEVEL_REPRODUCED, "reproduced"), (_LEVEL_PARTLY, "partly reproduced"),
                 key=lambda t: abs(err - t[0]))
    points = 100 * abs(err - nearer[0])
    side = "within" if err <= nearer[0] else "beyond"
    return (f", {points:.1f} point{'s' if round(points, 1) != 1 else ''} {side} the "
            f"{100 * nearer[0]:g} % threshold of '{nearer[1]}' (the verdict's margin; "
            "compare it with the sampling interval of the summary)")


def published_tables(run: ReproductionRun, tabs: ReproductionTables) -> Finding:
    """The paper's Table 4 against its own Table 3."""
    recomputed = {m: {col: improvement(TABLE3[m][col], TABLE3["Passive control"][col])
                      for col in TABLE3[m]} for m in METHODS}
    off = [(m, col, recomputed[m][col], TABLE4[m][col]) for m in METHODS for col in TABLE3[m]
           if abs(recomputed[m][col] - TABLE4[m][col]) > _TABLE_TOLERANCE]
    return Finding(
        "published_tables",
        "Table 4 is Table 3 relative to passive.",
        (f"every cell agrees within {_TABLE_TOLERANCE:g} point" if not off else
         f"cells more than {_TABLE_TOLERANCE:g} point off: " + "; ".join(
             f"{m} {col}: from Table 3 {a:+.2f} %, Table 4 {b:+.2f} %"
             for m, col, a, b in off)) + ".",
        _verdict(not off, len(off) < 6),
        "Table 4's PID class C entries match its class B ones, as a linear loop "
        "predicts, so Table 3's PID class C entries are the likely misprint."
        if off and all(m == "PID" and col.endswith("_C") for m, col, _, _ in off) else "",
    )


def fslqr_weights(run: ReproductionRun, tabs: ReproductionTables) -> Finding:
    """Table 2's FSLQR weights against eq. 15-18."""
    paper_k = run.controllers["FSLQR"]
    opt = run.optimised
    passive = {c: {metric: pooled_rms(ok_rms(run.random[c]["Passive control"], metric))
                   for metric in PERFORMANCE} for c in TABLE_CLASSES}
    gain_mc = {c: {metric: improvement(pooled_rms(ok_rms(opt["random"][c], metric)),
                                       passive[c][metric])
                   for metric in PERFORMANCE} for c in TABLE_CLASSES}
    k3 = abs(paper_k["gain"][2])
    return Finding(
        "fslqr_weights",
        "Table 2's FSLQR weights ("
        + ", ".join(f"{q:g}" for q in PAPER_CASE.fslqr_weights)
        + ") solve eq. 15-18: K3 + K4 = 0 and K2 close to 0.",
        f"they give K = [{', '.join(f'{k:.1f}' for k in paper_k['gain'])}], "
        f"K3 + K4 = {paper_k['k3_plus_k4']:.2f} N s/m and f(X) = "
        f"{paper_k['objective']:.3f}; our optimum (fslqr_design, seed 0) has weights "
        f"({', '.join(f'{q:.4g}' for q in opt['weights'])}), K3 + K4 = "
        f"{_residual(opt['k3_plus_k4'], opt['gain'][2])} N s/m and f(X) = "
        f"{opt['objective']:.3f}. "
        "With it, improvements over passive: " + "; ".join(
            f"{c}: " + ", ".join(f"{METRIC_NAMES[k]} {fmt_percent(v)}"
                                 for k, v in gain_mc[c].items()) for c in TABLE_CLASSES)
        + ".",
        _verdict(abs(paper_k["k3_plus_k4"]) < 1e-6 * k3,
                 abs(paper_k["k3_plus_k4"]) < 0.05 * k3
                 and paper_k["objective"] < 1.2 * opt["objective"]),
        f"K3 + K4 is {100 * abs(paper_k['k3_plus_k4'] / paper_k['gain'][2]):.1f} % of "
        f"|K3|, and |K2| is {paper_k['objective']:.1f} times the smallest of |K1|, "
        "|K3|, |K4| (eq. 16), not close to 0 (neither is it at our optimum). "
        "The eq. 22 law assumes K4 = -K3 and drops K2, so with Table 2's weights it "
        "is not exactly the LQR it comes from; both versions run from the noisy "
        "sensors with the one-step delay of eq. 19, and Tables 3-4 use Table 2's.",
    )


#: Every finding, in the order report.md and results.json give them.
FINDINGS: tuple[Callable[[ReproductionRun, ReproductionTables], Finding], ...] = (
    limits, swsc_raised, acc_cut, dtlc, b_vs_c, bump, absolute_level, published_tables,
    fslqr_weights)


def findings(run: ReproductionRun, tabs: ReproductionTables | None = None) -> list[Finding]:
    """Each claim of section 4, what we measure and whether it holds.

    Parameters
    ----------
    run : ReproductionRun
    tabs : ReproductionTables, optional
        The run's tables, if already made.

    Returns
    -------
    list of Finding
        In the order of :data:`FINDINGS`.
    """
    tabs = tables(run) if tabs is None else tabs
    return [finding(run, tabs) for finding in FINDINGS]


def _residual(value: float, scale: float) -> str:
    """``value``, a sum that is zero but for rounding (K3 + K4 of an optimum), as ``0 (to
    rounding)`` when it is below 1e-9 of ``scale`` (its last digits are the libraries'
    rounding, which their releases move), else its value."""
    return "0 (to rounding)" if abs(value) < 1e-9 * abs(scale) else f"{value:.2g}"
