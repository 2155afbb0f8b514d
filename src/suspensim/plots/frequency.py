"""Figures of closed-loop frequency responses: SWSc, DTLc and acceleration against frequency."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from matplotlib.axes import Axes

from .._checks import SuspensionError
from ..signals import PERFORMANCE
from .series import new_figure

__all__ = ["plot_frequency_responses", "save_frequency_figure"]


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
        ``axes``, titled by output, with a legend on the first.

    Raises
    ------
    SuspensionError
        If there are no responses or not one ax per output.
    """
    axes = list(axes)
    if not responses:
        raise SuspensionError("responses must hold at least one FrequencyResponse; got none",
                              argument="responses")
    if len(axes) != len(PERFORMANCE):
        raise SuspensionError(f"axes must be {len(PERFORMANCE)} (one per output of "
                              f"{', '.join(PERFORMANCE)}); got {len(axes)}", argument="axes")
    for ax, output in zip(axes, PERFORMANCE):
        for response in responses.values():
            response.plot(output, ax=ax)
        ax.set_title(output)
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
    fig.savefig(path, dpi=dpi)
    return path
