"""Matplotlib figures of simulation results: each takes an ``ax`` and returns it."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .._checks import SuspensionError, check_choice
from ..signals import METRICS, OUTPUTS

__all__ = [
    "SIGNAL_LABELS",
    "CONTROLLER_STYLES",
    "new_figure",
    "plot_signal",
    "plot_comparison",
    "save_time_series_figure",
]

#: Axis label, with units, of every output of a result.
SIGNAL_LABELS: dict[str, str] = {
    "swsc": "SWSc (-)",
    "dtlc": "DTLc (-)",
    "acc": "sprung-mass acceleration (m/s²)",
    "force": "actuator force u (N)",
    "travel_measured": "measured suspension travel (m)",
    "acc_measured": "measured body acceleration (m/s²)",
    "road_height": "road height zr (m)",
}

#: One look per controller family, so that every figure draws a controller alike.
CONTROLLER_STYLES: dict[str, dict] = {
    "passive": {"color": "0.35", "linestyle": "--", "linewidth": 1.2, "zorder": 1},
    "lqr": {"color": "tab:blue", "linewidth": 1.0, "zorder": 3},
    "fslqr": {"color": "tab:red", "linewidth": 1.0, "zorder": 4},
    "pid": {"color": "tab:green", "linewidth": 1.0, "zorder": 2},
}

#: The outputs of :func:`save_time_series_figure`, top to bottom.


def new_figure(nrows: int = 1, ncols: int = 1, *, width: float = 8.0,
               row_height: float = 2.6) -> tuple[Figure, np.ndarray]:
    """A figure that draws with the Agg canvas (no display, no pyplot state), and its axes.

    Returns
    -------
    fig : Figure
    axes : ndarray of Axes, shape (nrows, ncols)
    """
    fig = Figure(figsize=(width, row_height * nrows + 0.6), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, axes


def _series(result, signal: str, vehicle: int) -> np.ndarray:
    check_choice("signal", signal, OUTPUTS)
    if result.signals is None:
        raise SuspensionError("this result kept statistics only; simulate with "
                              "record='series' to plot time series")
    n = result.samples
    if isinstance(vehicle, bool) or not isinstance(vehicle, (int, np.integer)) \
            or not 0 <= vehicle < n:
        raise SuspensionError(f"vehicle must be an integer in [0, {n - 1}]; got {vehicle!r}")
    return result.signals[signal][vehicle]


def plot_signal(result, signal: str = "acc", ax: Axes | None = None, vehicle: int = 0,
                **kwargs) -> Axes:
    """Plot one output of one car of a result against time.

    Parameters
    ----------
    result : SimulationResult
        Simulated with ``record="series"``.
    signal : str
        One of :data:`~suspensim.signals.OUTPUTS`.
    ax : Axes, optional
        Where to draw; default a new figure's axes.
    vehicle : int
        Which car of the batch (0 is the first).
    **kwargs
        Passed to ``ax.plot``; they override the controller's style and the label
        (default the controller's name).

    Returns
    -------
    Axes

    Raises
    ------
    SuspensionError
        Unknown signal, a car not in the batch, or a result without time series.
    """
    y = _series(result, signal, vehicle)
    if ax is None:
        ax = new_figure()[1][0, 0]
    style = {"label": result.controller, **CONTROLLER_STYLES.get(result.controller, {}),
             **kwargs}
    ax.plot(result.time, y, **style)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(SIGNAL_LABELS[signal])
    ax.grid(True, alpha=0.3)
    return ax


def plot_comparison(results: Mapping[str, object], signal: str, ax: Axes | None = None,
                    vehicle: int = 0, *, title: str | None = None) -> Axes:
    """Overlay one output of several controllers (same car, road and noise).

    Parameters
    ----------
    results : mapping of legend label to SimulationResult
        E.g. ``{"LQR": ..., "FSLQR": ..., "Passive control": ..., "PID": ...}``.
    signal : str
        One of :data:`~suspensim.signals.OUTPUTS`.
    ax : Axes, optional
        Where to draw; default a new figure's axes.
    vehicle : int
        Which car of each batch.
    title : str, optional
        Axes title.

    Returns
    -------
    Axes
    """
    if not results:
        raise SuspensionError("results must hold at least one SimulationResult; got none")
    if ax is None:
        ax = new_figure()[1][0, 0]
    for label, result in results.items():
        plot_signal(result, signal, ax=ax, vehicle=vehicle, label=label)
    # headroom so that the legend does not hide the curves
    low, high = ax.get_ylim()
    ax.set_ylim(low, high + 0.25 * (high - low))
    ax.legend(loc="upper right", fontsize="small", ncols=min(len(results), 4))
    if title:
        ax.set_title(title, fontsize="medium")
    return ax


def save_time_series_figure(result, path, *, vehicle: int = 0, dpi: int = 120) -> Path:
    """Write a PNG of SWSc, DTLc, acceleration and force against time for one car.

    Parameters
    ----------
    result : SimulationResult
        Simulated with ``record="series"``.
    path : str or Path
        The image file to write (format from the suffix, e.g. ``.png``).
    vehicle : int
        Which car of the batch.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    fig, axes = new_figure(len(METRICS), 1, row_height=1.9)
    for ax, signal in zip(axes[:, 0], METRICS):
        plot_signal(result, signal, ax=ax, vehicle=vehicle)
        ax.label_outer()
    road = result.settings.get("road")
    where = "" if road is None else f" on {_describe_road(road)}"
    fig.suptitle(f"{result.controller}{where}: car {vehicle + result.first_vehicle} "
                 f"(ms = {result.ms[vehicle]:.1f} kg, mu = {result.mu[vehicle]:.1f} kg)",
                 fontsize="medium")
    fig.savefig(path, dpi=dpi)
    return path


def _describe_road(road) -> str:
    kind = getattr(road, "kind", "")
    if kind == "random":
        return f"a class {road.road_class} road at {road.speed_kmh:g} km/h"
    if kind == "bump":
        return (f"a {1000 * road.height:g} mm x {road.length:g} m bump at "
                f"{road.speed_kmh:g} km/h")
    return f"a measured profile at {road.speed_kmh:g} km/h"
