"""A study's summary: statistics per scenario and quantity, the overview table, study.md."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .._checks import SuspensionError
from .._markdown import markdown_table
from ..signals import BODY_ACCELERATION, CORNERS, Status, metric_signals
from .scenarios import Study
from .store import need_pandas, read_results, study_status

__all__ = ["summarise", "run_summary", "overview", "problems", "write_study_md",
           "worst_corner_metrics", "headline", "WORST"]

#: The suffix of a whole car's worst-corner quantities (``rms_swsc_worst``).
WORST = "worst"


def worst_corner_metrics(study: Study) -> tuple[str, ...]:
    """The study's metrics reported at every corner of its half or full car (``swsc``,
    ``dtlc``, ``force``); none on a quarter car."""
    if study.spec.model == "quarter":
        return ()
    return tuple(m for m in study.spec.outputs.metrics if m != "acc")


def headline(study: Study) -> tuple[str, ...]:
    """What the overview of a study shows: its metrics on a quarter car; on a half or full
    car the body's accelerations and the worst corner of the others (``swsc_worst``, ...)."""
    spec = study.spec
    if spec.model == "quarter":
        return spec.outputs.metrics
    return (tuple(m for m in BODY_ACCELERATION.values() if m in spec.signals)
            + tuple(f"{m}_{WORST}" for m in worst_corner_metrics(study)))


def _with_worst(table, study: Study):
    """``table`` with, per car, the largest over the corners of each corner metric's RMS,
    peak and exact RMS (``rms_swsc_worst``, ...): the worst corner of that car."""
    metrics = worst_corner_metrics(study)
    if not metrics:
        return table
    table = table.copy()
    model = study.spec.model
    for m in metrics:
        for kind in ("rms", "peak", "exact_rms"):
            columns = [f"{kind}_{m}_{c}" for c in CORNERS[model]]
            if all(c in table for c in columns):
                # skipna=False: a car without an exact value has no worst one either
                table[f"{kind}_{m}_{WORST}"] = table[columns].max(axis=1, skipna=False)
    return table


def _quantities(study: Study) -> list[str]:
    signals = study.spec.signals + tuple(f"{m}_{WORST}" for m in worst_corner_metrics(study))
    return ([f"rms_{m}" for m in signals] + [f"peak_{m}" for m in signals]
            + (["aw", "vdv"] if study.spec.outputs.comfort else []))


def summarise(table, study: Study):
    """Per scenario and metric: cars, mean, std and the study's percentiles.

    Statistics are over the cars with status ``ok``; ``unstable`` and ``diverged`` count
    them apart. ``lift_off_pct`` is the mean share of the samples with the wheel off the
    ground (%), ``bump_stop_hits`` the mean hits per car and ``peak_stop_force`` the
    largest stop force of any car (N). ``improvement_pct`` compares the mean RMS with the first passive
    controller's on the same road, sensors and uncertainty (Table 4's sign: positive is better).
    Where an exact value exists (an RMS on a random road: the loop is linear), ``exact``
    is the mean over the same cars of their exact stationary RMS (the Lyapunov
    covariance each car's stationary start drew from) and ``gap_pct`` how far the Monte
    Carlo mean is from it, ``100 (mean / exact - 1)``; NaN elsewhere.

    Returns
    -------
    pandas.DataFrame
        One row per scenario x quantity (``rms_acc``, ``peak_swsc``, ..., and ISO 2631-1
        ``aw`` and ``vdv`` with ``outputs.comfort``); on a half or full car one per
        signal (``rms_swsc_fl``, ..., ``rms_acc``, ``rms_pitch_acc``, ...:
        ``StudySpec.signals``) and per worst corner (``rms_swsc_worst``, ``peak_dtlc_worst``,
        ...: the statistics over the cars of each car's largest value over its corners).
    """
    pd = need_pandas()
    table = _with_worst(table, study)
    pct = study.spec.outputs.percentiles
    scen = pd.DataFrame([s.columns() for s in study.scenarios])
    rows = []
    for index, group in table.groupby("scenario", sort=True):
        ok = group[group["status"] == Status.OK]
        base = {"scenario": index, "vehicles": len(group), Status.OK.value: len(ok)}
        for status in (Status.UNSTABLE, Status.DIVERGED):
            base[status.value] = int((group["status"] == status).sum())
        base["within_limits_pct"] = (100.0 * float(ok["within_limits"].mean()) if len(ok)
                                     else np.nan)
        # the hard limits (a run written before they were columns has none: NaN)
        for column, name, scale in (("lift_off_fraction", "lift_off_pct", 100.0),
                                    ("bump_stop_hits", "bump_stop_hits", 1.0),
                                    ("peak_stop_force", "peak_stop_force", None)):
            if column not in ok or not len(ok):
                base[name] = np.nan
            elif scale is None:
                base[name] = float(ok[column].max())
            else:
                base[name] = scale * float(ok[column].mean())
        for q in _quantities(study):
            values = ok[q].to_numpy()
            row = dict(base, quantity=q)
            row["mean"] = float(values.mean()) if values.size else np.nan
            row["std"] = float(values.std(ddof=1)) if values.size > 1 else np.nan
            for p in pct:
                row[f"p{p:g}"] = float(np.percentile(values, p)) if values.size else np.nan
            exact = f"exact_{q}"
            # a run written before the exact columns existed has none (or, resumed, has
            # them for some chunks only): NaN, as on a bump, never a mean of other cars
            row["exact"] = (float(ok[exact].mean(skipna=False)) if exact in ok and values.size
                            else np.nan)
            row["gap_pct"] = (100.0 * (row["mean"] / row["exact"] - 1.0)
                              if np.isfinite(row["exact"]) and row["exact"] > 0 else np.nan)
            rows.append(row)
    summary = scen.merge(pd.DataFrame(rows), on="scenario", how="inner")
    summary["road_class"] = summary["road_class"].astype(str)
    summary["improvement_pct"] = np.nan
    passive = [c.label for c in study.spec.controllers if c.name == "passive"]
    if passive:
        env = ["road", "road_class", "speed_kmh", "sensors", "uncertainty", "quantity"]
        ref = summary[summary["controller"] == passive[0]][env + ["mean"]]
        merged = summary.merge(ref, on=env, how="left", suffixes=("", "_passive"))
        # aw is an RMS too (of the weighted acceleration); lower VDV is better as well
        forces = [f"rms_{f}" for f in metric_signals(("force",), study.spec.model)
                  + (f"force_{WORST}",)]
        rms = ((merged["quantity"].str.startswith("rms_") & ~merged["quantity"].isin(forces))
               | merged["quantity"].isin(["aw", "vdv"]))
        imp = 100.0 * (merged["mean_passive"] - merged["mean"]) / merged["mean_passive"]
        summary["improvement_pct"] = np.where(rms, imp, np.nan)
    return summary


def run_summary(out: str | Path):
    """The progress and the summary of the finished chunks of the run in ``out``.

    Returns
    -------
    status : dict
        :func:`~suspensim.studies.study_status`.
    summary : pandas.DataFrame
        :func:`summarise` of the cars computed so far.

    Raises
    ------
    SuspensionError
        No run in ``out``, or no chunk of it finished yet.
    """
    status = study_status(out)
    table = read_results(out, partial=True)
    if table.empty:
        raise SuspensionError(f"{out}: no chunk finished yet (0 of {status['chunks']})")
    return status, summarise(table, status["study"])


def overview(summary, metrics: Sequence[str]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of mean RMS (and improvement over passive) per scenario, for people.

    Where some scenario has an exact RMS (a random road), each metric gets a column of it
    beside the Monte Carlo mean, with the gap between them; "-" where there is none.
    """
    has_exact = "exact" in summary and bool(np.isfinite(summary["exact"]).any())
    # a damper column where the study has [[dampers]], limit columns where one was met
    dampers = "damper" in summary and bool(set(summary["damper"]) - {"active", "passive"})
    limits = [c for c in ("lift_off_pct", "bump_stop_hits")
              if c in summary and bool((summary[c].fillna(0) > 0).any())]
    header = (["#", "controller"] + (["damper"] if dampers else [])
              + ["road", "class", "km/h", "sensors", "uncertainty", "cars"])
    for m in metrics:
        header += [f"RMS {m}"] + ([f"exact {m} (gap)"] if has_exact else [])
    header += [{"lift_off_pct": "lift-off %", "bump_stop_hits": "stop hits/car"}[c]
               for c in limits]
    rows = []
    for index, group in summary.groupby("scenario", sort=True):
        first = group.iloc[0]
        row = ([str(index), first["controller"]] + ([first["damper"]] if dampers else [])
               + [first["road"], first["road_class"] or "-",
               f"{first['speed_kmh']:g}", first["sensors"], first["uncertainty"],
               f"{first['ok']}/{first['vehicles']}"])
        for m in metrics:
            r = group[group["quantity"] == f"rms_{m}"].iloc[0]
            if not first[Status.OK.value]:
                row += ["no valid car"] + (["-"] if has_exact else [])
                continue
            cell = f"{r['mean']:.4g} ± {r['std']:.2g}"
            if np.isfinite(r["improvement_pct"]) and first["controller_name"] != "passive":
                cell += f" ({r['improvement_pct']:+.1f} %)"
            row.append(cell)
            if has_exact:
                # no gap to an exact zero (the passive car's force)
                row.append("-" if not np.isfinite(r["exact"]) else f"{r['exact']:.4g}" + (
                    f" ({r['gap_pct']:+.1f} %)" if np.isfinite(r["gap_pct"]) else ""))
        row += [f"{first[c]:.3g}" for c in limits]
        rows.append(row)
    return header, rows


def _scenario_name(first) -> str:
    road = first["road"] + (f" class {first['road_class']}" if first["road_class"] else "")
    damper = (f" on {first['damper']}" if first.get("damper") not in (None, "active", "passive")
              else "")
    return (f"scenario {first['scenario']} ({first['controller']}{damper}, {road} at "
            f"{first['speed_kmh']:g} km/h, sensors {first['sensors']}, "
            f"uncertainty {first['uncertainty']})")


def problems(summary) -> list[str]:
    """One sentence per scenario with cars that went unstable or diverged.

    A scenario with no valid car has empty statistics (NaN) in every table and figure;
    its sentence says so. An unstable car means the scenario's design does not stabilise
    it: the study simulated it because a study keeps every car (status ``unstable``).
    """
    lines = []
    for _, group in summary.groupby("scenario", sort=True):
        first = group.iloc[0]
        counts = [f"{first[status.value]} of {first['vehicles']} cars {status.value}"
                  for status in (Status.UNSTABLE, Status.DIVERGED) if first[status.value]]
        if not counts:
            continue
        why = ("; the design does not stabilise them" if first[Status.UNSTABLE.value]
               else "")
        valid = ("no valid car: its statistics are empty" if not first[Status.OK.value]
                 else f"statistics over the {first[Status.OK.value]} valid cars")
        lines.append(f"{_scenario_name(first)}: {', '.join(counts)}{why}; {valid}")
    return lines


def _tables(study: Study, summary) -> list[str]:
    """The mean tables of study.md: one for a quarter car, one per metric for a half or
    full car (its signals at every corner, or the body's accelerations and the corners')."""
    spec = study.spec
    if spec.model == "quarter":
        return [markdown_table(*overview(summary, spec.outputs.metrics)), ""]
    glance = headline(study)
    lines = [f"The {spec.model} car: every signal by name (`_fl` ... the corners; `acc` the "
             "heave at the centre of gravity, m/s^2, `pitch_acc` and `roll_acc` in rad/s^2, "
             "`acc_fl` ... the body's vertical acceleration at the corners; `_worst` the "
             "largest over each car's corners).", ""]
    if glance:
        lines += ["### At a glance", "", markdown_table(*overview(summary, glance)), ""]
    for metric in spec.outputs.metrics:
        lines += [f"### {metric}", "",
                  markdown_table(*overview(summary, metric_signals((metric,), spec.model))), ""]
    return lines


def write_study_md(out: Path, study: Study, run, summary, figures: Sequence[Path]) -> Path:
    """``study.md``: what was run, how to reproduce it, the results and the figures.

    ``run`` is the :class:`~suspensim.studies.StudyRun` that computed the chunks.
    """
    sim = study.spec.simulation
    lines = [
        f"# Study: {study.name}", "",
        study.spec.description or "", "",
        f"- study hash (normalised file): `{study.hash}`",
        f"- scenarios: {len(study.scenarios)}; sampled cars per scenario: {sim.samples} "
        f"(seed {sim.seed}); chunks of {sim.chunk_size} cars",
        f"- duration {sim.duration:g} s after {sim.warmup:g} s warm-up, "
        f"time step {sim.dt:g} s (roads may override the durations)",
        f"- this invocation computed {run.computed} of {run.chunks} chunks "
        f"({run.skipped} found on disk) in {run.seconds:.1f} s",
        "",
        "Each cell: mean ± standard deviation over the cars that stayed stable and finite; "
        "in brackets the improvement over the passive car under the same conditions "
        "(positive is better, Table 4's sign). On a random road, \"exact\" is the mean of "
        "the same cars' exact stationary RMS (Lyapunov equation of each car's loop), and in "
        "brackets how far the Monte Carlo mean is from it (sampling error). All percentiles "
        "are in `summary.csv` (columns `exact`, `gap_pct`); every car is a row of "
        "`results.parquet`.", "",
        *_tables(study, summary),
        "On each road and speed, every controller, sensor grade and uncertainty level meets "
        "the same sampled cars, road profile and unit noise draws (common random numbers); "
        "roads and speeds get independent streams spawned from the study seed.", "",
    ]
    invalid = problems(summary)
    if invalid:
        lines += ["## Cars that are not valid", "",
                  "These scenarios have cars that went unstable or diverged; they are rows of "
                  "`results.parquet` with their status, left out of every statistic.", ""]
        lines += [f"- {line}" for line in invalid] + [""]
    lines += ["## Figures", ""]
    lines += [f"![{p.stem}](figures/{p.name})" for p in figures]
    path = out / "study.md"
    path.write_text("\n".join(lines) + "\n")
    return path
