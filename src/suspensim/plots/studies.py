"""Figures of a study run: mean metric against speed, and the spread over the sampled cars."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..signals import BODY_ACCELERATION, CORNERS, Status, signal

__all__ = ["plot_vs_speed", "plot_boxes", "speed_figure", "boxplot_figure",
           "plot_survival", "survival_figure", "whole_car_figure",
           "write_study_figures"]

#: What may vary between the lines of one road's panel, in the order they are named.
_LEVELS = ("controller", "damper", "sensors", "uncertainty")
#: The condition of the boxplots: the study's first road, class, speed and sensor grade.
_REFERENCE = ("road", "road_class", "speed_kmh", "sensors")
#: Said of a line or box whose cars all went unstable or diverged (it is empty).
_NO_VALID_CAR = " (no valid car)"


def _varies(frame, key: str) -> bool:
    """Whether ``key`` tells rows apart; a damper only where the study has ``[[dampers]]``
    (else it is "active", or "passive" for the passive car, which its name says already)."""
    if key not in frame:
        return False
    if key == "damper":
        return bool(set(frame[key]) - {"active", "passive"})
    return frame[key].nunique() > 1


def plot_vs_speed(summary, quantity: str, *, road: str, road_class: str, ax):
    """Mean of ``quantity`` against speed, one line per controller (x sensors x uncertainty).

    Parameters
    ----------
    summary : pandas.DataFrame
        From :func:`suspensim.studies.summarise`.
    quantity : str
        E.g. ``"rms_acc"``.
    road, road_class : str
        The road group drawn (``road_class`` is ``""`` for a bump).
    ax : matplotlib Axes

    Returns
    -------
    ax
    """
    rows = summary[(summary["quantity"] == quantity) & (summary["road"] == road)
                   & (summary["road_class"] == road_class)]
    varying = [k for k in _LEVELS if _varies(summary, k)] or ["controller"]
    for key, group in rows.groupby(varying, sort=False):
        group = group.sort_values("speed_kmh")
        label = " / ".join(map(str, key if isinstance(key, tuple) else (key,)))
        if not (group["ok"] > 0).any():
            label += _NO_VALID_CAR  # an empty line, named in the legend
        ax.plot(group["speed_kmh"], group["mean"], marker="o", label=label)
    title = road if not road_class else f"{road}, class {road_class}"
    ax.set_title(title)
    ax.set_xlabel("speed, km/h")
    ax.set_ylabel(f"mean {quantity}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def plot_boxes(table, quantity: str, *, uncertainty: str, ax):
    """Spread over the sampled cars of ``quantity``, one box per controller.

    ``table`` holds the rows of one condition (road, speed, sensors) of
    :func:`suspensim.studies.read_results`; ``uncertainty`` selects the mass-uncertainty
    level drawn.
    """
    rows = table[table["uncertainty"] == uncertainty]
    by = ["controller", "damper"] if _varies(rows, "damper") else ["controller"]
    labels, data = [], []
    for key, group in rows.groupby(by, sort=False):
        ok = group[group["status"] == Status.OK]
        name = " / ".join(map(str, key if isinstance(key, tuple) else (key,)))
        labels.append(name if len(ok) else name + _NO_VALID_CAR)
        data.append(ok[quantity].to_numpy())
    ax.boxplot(data, tick_labels=labels)
    ax.set_title(f"uncertainty {uncertainty}")
    ax.set_ylabel(quantity)
    ax.grid(True, axis="y", alpha=0.3)
    return ax


def speed_figure(summary, quantity: str):
    """:func:`plot_vs_speed` of ``quantity``, one panel per road (and class)."""
    from matplotlib.figure import Figure

    groups = list(summary[["road", "road_class"]].drop_duplicates().itertuples(index=False))
    fig = Figure(figsize=(5.0 * len(groups), 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(groups)))
    for ax, (road, road_class) in zip(axes, groups):
        plot_vs_speed(summary, quantity, road=road, road_class=road_class, ax=ax)
    return fig


def boxplot_figure(table, quantity: str):
    """:func:`plot_boxes` of ``quantity`` on the table's first road, class, speed and
    sensor grade, one panel per uncertainty level."""
    from matplotlib.figure import Figure

    first = table.iloc[0]
    mask = np.ones(len(table), dtype=bool)
    for k in _REFERENCE:
        mask &= (table[k] == first[k]).to_numpy()
    ref = table[mask]
    levels = list(dict.fromkeys(table["uncertainty"]))
    fig = Figure(figsize=(max(7.0, 4.5 * len(levels)), 4.0), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(levels)))
    for ax, level in zip(axes, levels):
        plot_boxes(ref, quantity, uncertainty=level, ax=ax)
    where = f"{first['road']} {first['road_class']} {first['speed_kmh']:g} km/h, " \
            f"sensors {first['sensors']}".replace("  ", " ")
    fig.suptitle(f"{quantity} over the sampled cars ({where})", fontsize="medium")
    return fig


def plot_survival(summary, quantity: str, *, ax):
    """Improvement over the passive car of ``quantity`` per law, one bar per damper.

    The bar is the mean over the study's roads, classes, speeds, sensor grades and
    uncertainty levels of the summary's ``improvement_pct`` (%, positive is better): how
    much of each law's benefit survives on each semi-active damper beside its value on the
    ideal actuator (``active``). The passive car (0 by definition) is left out.

    Parameters
    ----------
    summary : pandas.DataFrame
        From :func:`suspensim.studies.summarise` of a study with ``[[dampers]]``.
    quantity : str
        E.g. ``"rms_acc"`` or ``"rms_dtlc"``.
    ax : matplotlib Axes
    """
    rows = summary[(summary["quantity"] == quantity) & (summary["controller_name"] != "passive")]
    mean = rows.groupby(["controller", "damper"], sort=False)["improvement_pct"].mean()
    laws = list(dict.fromkeys(rows["controller"]))
    dampers = list(dict.fromkeys(rows["damper"]))
    width = 0.8 / max(len(dampers), 1)
    x = np.arange(len(laws))
    for j, damper in enumerate(dampers):
        values = [mean.get((law, damper), np.nan) for law in laws]
        ax.bar(x + (j - (len(dampers) - 1) / 2) * width, values, width, label=damper)
    ax.axhline(0.0, color="black", linewidth=0.8)
    ax.set_xticks(x, laws, rotation=30, ha="right")
    ax.set_ylabel(f"{quantity} improvement over passive, %")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="small", title="damper")
    return ax


def survival_figure(summary, quantities: Sequence[str] = ("rms_acc", "rms_dtlc")):
    """:func:`plot_survival` of each of ``quantities``, side by side."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0 * len(quantities), 4.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(quantities)))
    for ax, q in zip(axes, quantities):
        plot_survival(summary, q, ax=ax)
    return fig


def _corner_of(name: str) -> str:
    """The corner suffix of a signal name (``"fl"`` of ``swsc_fl``), ``""`` if it has none."""
    base, _, corner = name.rpartition("_")
    suffixes = {c for corners in CORNERS.values() for c in corners if c}
    return corner if base and corner in suffixes else ""


def whole_car_figure(summary):
    """A half or full car's study against speed: the mean RMS of the body's accelerations
    (``acc``, ``pitch_acc``, ``roll_acc``) and of the worst corner's SWSc and DTLc (the
    summary's ``rms_swsc_worst``, ``rms_dtlc_worst``: each car's largest over its
    corners), one line per controller, one row of panels per road (and class)."""
    from matplotlib.figure import Figure

    present = set(summary["quantity"])
    panels = [q for q in [f"rms_{a}" for a in BODY_ACCELERATION.values()]
              + ["rms_swsc_worst", "rms_dtlc_worst"] if q in present]
    groups = list(summary[["road", "road_class"]].drop_duplicates().itertuples(index=False))
    fig = Figure(figsize=(3.6 * len(panels), 3.4 * len(groups)), layout="constrained")
    axes = fig.subplots(len(groups), len(panels), squeeze=False)
    for row, (road, road_class) in zip(axes, groups):
        for ax, q in zip(row, panels):
            plot_vs_speed(summary, q, road=road, road_class=road_class, ax=ax)
            base, worst = q.removeprefix("rms_"), q.endswith("_worst")
            base = base.removesuffix("_worst")
            ax.set_ylabel(f"RMS {base}{' (worst corner)' if worst else ''}, "
                          f"{signal(base).unit}")
    return fig


def write_study_figures(out: Path, table, summary, metrics: Sequence[str]) -> list[Path]:
    """Metric-vs-speed and boxplot PNGs in ``out/figures`` for every RMS metric of a study.

    ``metrics`` are the study's signals (``StudySpec.signals``). On a half or full car the
    signals at the corners are drawn together, in ``whole_car_vs_speed.png``
    (:func:`whole_car_figure`), and each body acceleration gets its own figures.
    Fits :data:`suspensim.studies.FigureWriter`: pass it to ``run_study(figures=...)``.
    """
    figdir = Path(out) / "figures"
    figdir.mkdir(exist_ok=True)
    written = []
    for m in metrics:
        if _corner_of(m):
            continue
        q = f"rms_{m}"
        for fig, kind in ((speed_figure(summary, q), "vs_speed"),
                          (boxplot_figure(table, q), "boxplot")):
            path = figdir / f"{q}_{kind}.png"
            fig.savefig(path, dpi=110)
            written.append(path)
    if any(_corner_of(m) for m in metrics):
        path = figdir / "whole_car_vs_speed.png"
        whole_car_figure(summary).savefig(path, dpi=110)
        written.append(path)
    return written
