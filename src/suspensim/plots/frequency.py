"""Figures of closed-loop frequency responses: SWSc, DTLc and acceleration against frequency."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from matplotlib.axes import Axes

from .._checks import SuspensionError
from ..signals import PERFORMANCE, SIGNALS
from .series import new_figure

__all__ = ["plot_frequency_responses", "save_frequency_figure", "gain_unit"]

#: The road input's quantity and unit, for each ``road_input`` of a FrequencyResponse.
_ROAD_INPUTS = {"height": ("road height", "m"), "velocity": ("road velocity", "m/s")}

#: Output unit divided by road unit, simplified (a ratio's unit is "1").
_GAIN_UNITS = {("1", "m"): "1/m", ("1", "m/s"): "s/m",
               ("m/s^2", "m"): "1/s^2", ("m/s^2", "m/s"): "1/s"}


def gain_unit(output: str, road_input: str) -> str:
    """The unit of the gain from the road (``"height"`` or ``"velocity"``) to ``output``.

    >>> gain_unit("acc", "height"), gain_unit("swsc", "velocity")
    ('1/s^2', 's/m')
    """
    unit, road = SIGNALS[output].unit, _ROAD_INPUTS[road_input][1]
    return _GAIN_UNITS.get((unit, road), f"({unit})/({road})")


def _title(output: str) -> str:
    """The signal's description in words, without its formula: "Dynamic tyre load ..."."""
    words = SIGNALS[output].description.split(",")[0]
    return f"{words[0].upper()}{words[1:]}"


def plot_frequency_responses(responses: Mapping[str, object], axes: Sequence[Axes]) -> list[Axes]:
    """Draw the magnitude of every response, one output of :data:`PERFORMANCE` per ax.

    Parameters
    ----------
    responses : dict of str to FrequencyResponse
        The curves, one per controller (the key is the legend's label order).
    axes : sequence of Axes
        One per output of :data:`~suspensim.signals.PERFORMANCE` (SWSc, DTLc, acc).

    Returns
    -------
    list of Axes
        ``axes``, titled by the output in words, the gain's unit on the y axis (per m of
        road height or per m/s of road velocity) and Hz on the x axis, with a legend on
        the first.

    Raises
    ------
    SuspensionError
        If there are no responses, not one ax per output, or responses to different road
        inputs.
    """
    axes = list(axes)
    if not responses:
        raise SuspensionError("responses must hold at least one FrequencyResponse; got none",
                              argument="responses")
    if len(axes) != len(PERFORMANCE):
        raise SuspensionError(f"axes must be {len(PERFORMANCE)} (one per output of "
                              f"{', '.join(PERFORMANCE)}); got {len(axes)}", argument="axes")
    inputs = {r.road_input for r in responses.values()}
    if len(inputs) != 1:
        raise SuspensionError("responses must share one road input (one unit per axis); got "
                              f"{', '.join(sorted(inputs))}", argument="responses")
    (road_input,) = inputs
    road, road_unit = _ROAD_INPUTS[road_input]
    for ax, output in zip(axes, PERFORMANCE):
        for response in responses.values():
            response.plot(output, ax=ax)
        ax.set_title(_title(output))
        ax.set_xlabel("frequency (Hz)")
        unit = gain_unit(output, road_input).replace("^2", "\u00b2")
        ax.set_ylabel(f"|{output}| per {road_unit} of {road} ({unit})")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    return axes


def save_frequency_figure(responses: Mapping[str, object], path, *, dpi: int = 120) -> Path:
    """Write a PNG of the responses: SWSc, DTLc and acceleration side by side.

    Parameters
    ----------
    responses : dict of str to FrequencyResponse
    path : str or Path
        The image file to write (format from the suffix, e.g. ``.png``).

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    fig, axes = new_figure(1, len(PERFORMANCE), width=13.0, row_height=3.4)
    plot_frequency_responses(responses, axes[0])
    road = _ROAD_INPUTS[next(iter(responses.values())).road_input][0]
    fig.suptitle(f"Closed-loop frequency response from the {road} (magnitude)")
    fig.savefig(path, dpi=dpi)
    return path
