"""Matplotlib figures of results: each draws on an ``ax`` it is given and never simulates."""

from .series import (
    CONTROLLER_STYLES,
    SIGNAL_LABELS,
    new_figure,
    plot_comparison,
    plot_signal,
    save_time_series_figure,
)

__all__ = [
    "SIGNAL_LABELS",
    "CONTROLLER_STYLES",
    "new_figure",
    "plot_signal",
    "plot_comparison",
    "save_time_series_figure",
]
