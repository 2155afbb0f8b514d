"""Matplotlib figures of simulation results: each takes an ``ax`` and returns it."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .._checks import SuspensionError, check_choice
from ..bodies import model_of
from ..signals import (
    BODY_ACCELERATION,
    BODY_MOTIONS,
    CORNERS,
    METRICS,
    OUTPUTS,
    corner_signal,
)

__all__ = [
    "SIGNAL_LABELS",
    "CONTROLLER_STYLES",
    "signal_label",
    "time_series_panels",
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
    "acc_weighted": "Wk-weighted acceleration a_w (m/s²)",
    "damper_force": "damper force (N)",
    "damper_power": "damper power (W)",
    "damping_command": "damping command (N s/m)",
    "pitch_acc": "pitch acceleration (rad/s²)",
    "roll_acc": "roll acceleration (rad/s²)",
}

#: One look per controller family, so that every figure draws a controller alike.
CONTROLLER_STYLES: dict[str, dict] = {
    "passive": {"color": "0.35", "linestyle": "--", "linewidth": 1.2, "zorder": 1},
    "lqr": {"color": "tab:blue", "linewidth": 1.0, "zorder": 3},
    "fslqr": {"color": "tab:red", "linewidth": 1.0, "zorder": 4},
    "pid": {"color": "tab:green", "linewidth": 1.0, "zorder": 2},
}



def signal_label(signal: str) -> str:
    """The axis label of ``signal`` with its unit, a corner's named (``swsc_fl``:
    "SWSc FL (-)").

    Raises
    ------
    SuspensionError
        For a name that is no signal with a label.
    """
    if signal in SIGNAL_LABELS:
        return SIGNAL_LABELS[signal]
    base, _, corner = signal.rpartition("_")
    if base in SIGNAL_LABELS and any(corner in c for c in CORNERS.values()):
        text, _, unit = SIGNAL_LABELS[base].rpartition(" (")
        return f"{text} {corner.upper()} ({unit}"
    raise SuspensionError(f"signal {signal!r} has no axis label; give one of "
                          f"{', '.join(SIGNAL_LABELS)}, at a corner or not", argument="signal")


def time_series_panels(model: str) -> tuple[tuple[str, tuple[tuple[str, str], ...]], ...]:
    """The panels of :func:`save_time_series_figure` for ``model``, top to bottom: each
    its axis label and its signals with their legend entries.

    The metrics in order (:data:`~suspensim.signals.METRICS`), each at every corner (a
    line per corner); the body's acceleration as heave at the centre of gravity, then its
    rotations, pitch and roll, in rad/s² on a panel of their own. The quarter car's are
    its four metrics, a line each.

    >>> [label for label, _ in time_series_panels("quarter")] == [
    ...     SIGNAL_LABELS[k] for k in METRICS]
    True
    >>> time_series_panels("half")[3]
    ('pitch acceleration (rad/s²)', (('pitch_acc', 'pitch'),))
    """
    check_choice("model", model, tuple(CORNERS))
    panels = []
    for metric in METRICS:
        if metric == "acc":
            heave = "heave acceleration (m/s²)" if model != "quarter" else None
            panels.append((heave or SIGNAL_LABELS["acc"], (("acc", "heave"),)))
            turns = BODY_MOTIONS[model][1:]
            if turns:
                panels.append((f"{', '.join(turns)} acceleration (rad/s²)",
                               tuple((BODY_ACCELERATION[m], m) for m in turns)))
        else:
            panels.append((SIGNAL_LABELS[metric],
                           tuple((corner_signal(metric, c), c.upper())
                                 for c in CORNERS[model])))
    return tuple(panels)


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
    # a result's own signals (a whole car's by corner); the quarter car's outputs when
    # it kept none, so that the message says what a series would hold
    check_choice("signal", signal, OUTPUTS if result.signals is None else
                 tuple(k for k in result.signals if _labelled(k)))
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
        One of the result's signals: :data:`~suspensim.signals.OUTPUTS` (and a damper's)
        for a quarter car, the names by corner for a whole car (``swsc_fl``,
        ``pitch_acc``, ...).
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
    ax.set_ylabel(signal_label(signal))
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
    """Write an image of what an engineer reads of one car against time.

    The panels of :func:`time_series_panels`: for a quarter car SWSc, DTLc, acceleration
    and force; for a half or a full car SWSc and DTLc at every corner, the body's heave,
    its pitch (and roll) acceleration and the force at every corner.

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
    car = result.settings.get("car")
    model = "quarter" if car is None else model_of(car)
    panels = time_series_panels(model)
    fig, axes = new_figure(len(panels), 1, row_height=1.9)
    for ax, (label, lines) in zip(axes[:, 0], panels):
        for j, (signal, name) in enumerate(lines):
            # several lines on a panel: one colour each, named in the legend
            own = {} if len(lines) == 1 else {"label": name, "color": f"C{j}"}
            plot_signal(result, signal, ax=ax, vehicle=vehicle, **own)
        ax.set_ylabel(label)
        if len(lines) > 1:
            ax.legend(loc="upper right", fontsize="small", ncols=len(lines))
        ax.label_outer()
    road = result.settings.get("road")
    where = "" if road is None else f" on {_describe_road(road, model)}"
    if model == "quarter":
        masses = f"ms = {result.ms[vehicle]:.1f} kg, mu = {result.mu[vehicle]:.1f} kg"
        what = ""
    else:
        masses = f"ms = {result.ms[vehicle]:.1f} kg"
        what = f" ({model} car)"
    fig.suptitle(f"{result.controller}{what}{where}: car {vehicle + result.first_vehicle} "
                 f"({masses})", fontsize="medium")
    fig.savefig(path, dpi=dpi)
    return path


def _labelled(signal: str) -> bool:
    try:
        signal_label(signal)
    except SuspensionError:
        return False
    return True


def _describe_road(road, model: str = "quarter") -> str:
    kind = getattr(road, "kind", "")
    if kind == "random":
        return f"a class {road.road_class} road at {road.speed_kmh:g} km/h"
    if kind == "bump":
        # a quarter car's wheel and a half car's track meet a bump on any side
        side = ""
        if model == "full":
            side = " under both sides" if road.side == "both" else f" under the {road.side} side"
        return (f"a {1000 * road.height:g} mm x {road.length:g} m bump{side} at "
                f"{road.speed_kmh:g} km/h")
    return f"a measured profile at {road.speed_kmh:g} km/h"
