"""Figures 3-9 of a rerun written as PNG files."""

from __future__ import annotations

from pathlib import Path

from ..plots import new_figure
from ..plots.reproduction import (
    ZOOM_FACTOR,
    active_zoom_factor,
    plot_bump_response,
    plot_random_responses,
    plot_road_profiles,
)
from .run import ReproductionRun

__all__ = ["write_figures"]

#: The metric of each of the paper's figures under the bump (3-5) and on random roads (7-9).
_BUMP_FIGURES = ((3, "swsc"), (4, "dtlc"), (5, "acc"))
_RANDOM_FIGURES = ((7, "swsc"), (8, "dtlc"), (9, "acc"))
_DPI = 120


def _who(run: ReproductionRun) -> str:
    car0 = run.bump_series["Passive control"]
    noisy = "with" if any(run.settings.noise.std) else "without"
    return f"car 0: ms = {car0.ms[0]:.1f} kg, mu = {car0.mu[0]:.1f} kg, {noisy} sensor noise"


def write_figures(run: ReproductionRun, out_dir: Path) -> list[Path]:
    """Draw Figures 3-9 of ``run`` into ``out_dir`` (fig3_bump_swsc.png ... fig9_random_acc.png).

    A figure whose passive trace is more than :data:`~suspensim.plots.reproduction.ZOOM_FACTOR`
    times the active laws' (Figures 4, 5 and 9 of the paper's case) gets a panel under each
    axes with the active laws alone.

    Returns
    -------
    list of Path
        The files written, Figure 3 first.
    """
    settings = run.settings
    case = settings.case
    who = _who(run)
    paths = []

    def save(fig, name):
        path = Path(out_dir) / name
        fig.savefig(path, dpi=_DPI)
        paths.append(path)

    for number, metric in _BUMP_FIGURES:
        zoom = active_zoom_factor(run.bump_series, metric) > ZOOM_FACTOR
        fig, axes = new_figure(2 if zoom else 1, 1, row_height=3.0 if zoom else 3.4)
        plot_bump_response(run.bump_series, metric, case.bump(), axes[0, 0], number=number,
                           who=who, zoom=axes[1, 0] if zoom else None)
        save(fig, f"fig{number}_bump_{metric}.png")
    fig, axes = new_figure(len(case.road_classes), 1)
    plot_road_profiles({c: run.random_series[c]["Passive control"] for c in case.road_classes},
                       fig, axes[:, 0], speed_kmh=case.speed_kmh, warmup=settings.warmup_s)
    save(fig, "fig6_road_profiles.png")
    for number, metric in _RANDOM_FIGURES:
        by_class = {c: run.random_series[c] for c in case.road_classes}
        zoom = any(active_zoom_factor(r, metric) > ZOOM_FACTOR for r in by_class.values())
        step = 2 if zoom else 1
        fig, axes = new_figure(step * len(by_class), 1, row_height=2.6)
        plot_random_responses(by_class, metric, fig, axes[::step, 0], number=number, who=who,
                              warmup=settings.warmup_s,
                              zoom_axes=axes[1::2, 0] if zoom else None)
        save(fig, f"fig{number}_random_{metric}.png")
    return paths
