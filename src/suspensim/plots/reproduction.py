"""Figures 3-9 of the paper redrawn from a rerun's time series: each draws on what it is given."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..roads import ROAD_CLASSES, Bump
from .series import plot_comparison, plot_signal

__all__ = [
    "PAPER_CAPTIONS",
    "ZOOM_FACTOR",
    "active_zoom_factor",
    "plot_active_laws",
    "plot_bump_response",
    "plot_road_profiles",
    "plot_random_responses",
]

#: When the passive car's largest |value| is more than this many times the active laws',
#: a figure adds a panel with the active laws alone, so that their differences can be read
#: (on the paper's case: Figures 4, 5 and 9, where the factor is 2-8; Figures 3, 7 and 8
#: stay at 1 or below, the active laws there travel as far as the passive car or further).
ZOOM_FACTOR = 1.5

#: The paper's figure captions of each metric, for the titles of ours.
PAPER_CAPTIONS = {
    "swsc": "suspension dynamic travel coefficient responses of SWSc",
    "dtlc": "tire's loading coefficient responses of DTLc",
    "acc": "sprung mass's acceleration responses",
}


def _largest(result, metric: str, vehicle: int) -> float:
    return float(np.nanmax(np.abs(result.signals[metric][vehicle])))


def active_zoom_factor(results: Mapping[str, object], metric: str, vehicle: int = 0) -> float:
    """The passive car's largest ``|metric|`` over the active laws', on car ``vehicle``.

    Parameters
    ----------
    results : mapping of label to SimulationResult
        Runs with time series; the passive one is the result of controller "passive".
    metric : str
    vehicle : int

    Returns
    -------
    float
        1 when there is no passive run or no active one (nothing to zoom).
    """
    passive = [r for r in results.values() if r.controller == "passive"]
    active = [r for r in results.values() if r.controller != "passive"]
    if not passive or not active:
        return 1.0
    reference = max(_largest(r, metric, vehicle) for r in passive)
    return reference / max(max(_largest(r, metric, vehicle) for r in active), 1e-300)


def plot_active_laws(results: Mapping[str, object], metric: str, ax: Axes, *,
                     title: str) -> Axes:
    """The active laws alone (passive left out) on their own scale, the zoom of a figure.

    Parameters
    ----------
    results : mapping of label to SimulationResult
        As for the figure it zooms; the passive run is left out.
    metric : str
    ax : Axes
    title : str
        What the panel is a zoom of; the scale factor is added.

    Returns
    -------
    Axes
    """
    factor = active_zoom_factor(results, metric)
    active = {k: r for k, r in results.items() if r.controller != "passive"}
    plot_comparison(active, metric, ax,
                    title=f"{title}: the active laws alone (passive peak {factor:.1f} x "
                          f"larger, drawn above)")
    return ax


def _panels(axes, results: Mapping[str, object]):
    """(ax, letter, road class, what to draw) for each road class, lettered (a), (b), ..."""
    return zip(axes, "abcdefgh", results, results.values())


def plot_bump_response(results: Mapping[str, object], metric: str, bump: Bump, ax: Axes, *,
                       number: int, who: str, zoom: Axes | None = None) -> Axes:
    """Figure 3, 4 or 5: one metric of every controller under the bump.

    Parameters
    ----------
    results : mapping of method to SimulationResult
        The bump runs of one car, with time series.
    metric : str
        "swsc", "dtlc" or "acc".
    bump : Bump
        The bump that was simulated (for the title and the shaded span).
    ax : Axes
    number : int
        The paper's figure number.
    who : str
        Which car and noise the curves are of, for the title.
    zoom : Axes, optional
        Where to draw the active laws alone (:func:`plot_active_laws`), e.g. when
        :func:`active_zoom_factor` exceeds :data:`ZOOM_FACTOR`.

    Returns
    -------
    Axes
    """
    plot_comparison(results, metric, ax,
                    title=f"Figure {number}. The {PAPER_CAPTIONS[metric]} under the "
                          f"impulse excitation\n({1000 * bump.height:g} mm x "
                          f"{bump.length:g} m bump at {bump.speed_kmh:g} km/h; {who})")
    ax.axvspan(bump.start, bump.start + bump.duration, color="0.9", zorder=0,
               label="wheel on the bump")
    ax.legend(loc="upper right", fontsize="small", ncols=3)
    if zoom is not None:
        plot_active_laws(results, metric, zoom, title=f"Figure {number}, zoomed")
        zoom.axvspan(bump.start, bump.start + bump.duration, color="0.9", zorder=0)
    return ax


def plot_road_profiles(results: Mapping[str, object], fig: Figure, axes: np.ndarray, *,
                       speed_kmh: float, warmup: float) -> Figure:
    """Figure 6: the road height under the wheel, one axes per road class.

    Parameters
    ----------
    results : mapping of road class to SimulationResult
        A run with time series on each road (its road is drawn).
    fig : Figure
    axes : sequence of Axes
        Where the classes go, the first on top.
    speed_kmh : float
        The speed of the runs, for the titles.
    warmup : float
        The time simulated before the record, s.

    Returns
    -------
    Figure
    """
    for ax, letter, road_class, result in _panels(axes, results):
        plot_signal(result, "road_height", ax, color="black", label="_road", linestyle="-",
                    linewidth=0.8)
        ax.set_title(f"({letter}) Road pavement under the national standard "
                     f"{road_class}-grade road surface (Gq = "
                     f"{ROAD_CLASSES[road_class] * 1e6:g}e-6 m³, {speed_kmh:g} km/h)",
                     fontsize="medium")
    fig.suptitle("Figure 6. The simulation curve of road pavement (car 0's road, after "
                 f"{warmup:g} s warm-up)", fontsize="medium")
    return fig


def plot_random_responses(results: Mapping[str, Mapping[str, object]], metric: str,
                          fig: Figure, axes: np.ndarray, *, number: int, who: str,
                          warmup: float, zoom_axes: Sequence[Axes] | None = None) -> Figure:
    """Figure 7, 8 or 9: one metric of every controller, one axes per road class.

    Parameters
    ----------
    results : mapping of road class to a mapping of method to SimulationResult
        The random-road runs of one car, with time series.
    metric : str
        "swsc", "dtlc" or "acc".
    fig : Figure
    axes : sequence of Axes
        One per road class, top to bottom.
    number : int
        The paper's figure number.
    who : str
        Which car and noise the curves are of, for the title.
    warmup : float
        Seconds simulated before the curves begin, for the title.
    zoom_axes : sequence of Axes, optional
        One per road class: where to draw its active laws alone (:func:`plot_active_laws`).

    Returns
    -------
    Figure
        ``fig``, with its title set.
    """
    for ax, letter, road_class, by_method in _panels(axes, results):
        plot_comparison(by_method, metric, ax,
                        title=f"({letter}) under the national standard "
                              f"{road_class}-grade road surface")
    for zoom, letter, by_method in zip(() if zoom_axes is None else zoom_axes, "abcdefgh",
                                       results.values()):
        plot_active_laws(by_method, metric, zoom, title=f"({letter}) zoomed")
    fig.suptitle(f"Figure {number}. The {PAPER_CAPTIONS[metric]} under random excitation\n"
                 f"({who}, after {warmup:g} s warm-up)", fontsize="medium")
    return fig
