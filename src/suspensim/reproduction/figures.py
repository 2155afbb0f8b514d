"""Figures 3-9 of a rerun written as PNG files."""

from __future__ import annotations

from pathlib import Path

from ..plots import new_figure
from ..plots.reproduction import plot_bump_response, plot_random_responses, plot_road_profiles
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
        fig, axes = new_figure(1, 1, row_height=3.4)
        plot_bump_response(run.bump_series, metric, case.bump(), axes[0, 0], number=number,
                           who=who)
        save(fig, f"fig{number}_bump_{metric}.png")
    fig, axes = new_figure(len(case.road_classes), 1)
    plot_road_profiles({c: run.random_series[c]["Passive control"] for c in case.road_classes},
                       fig, axes[:, 0], speed_kmh=case.speed_kmh, warmup=settings.warmup_s)
    save(fig, "fig6_road_profiles.png")
    for number, metric in _RANDOM_FIGURES:
        fig, axes = new_figure(len(case.road_classes), 1)
        plot_random_responses({c: run.random_series[c] for c in case.road_classes}, metric,
                              fig, axes[:, 0], number=number, who=who,
                              warmup=settings.warmup_s)
        save(fig, f"fig{number}_random_{metric}.png")
    return paths
