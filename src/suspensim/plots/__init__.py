"""Matplotlib figures of results: each draws on an ``ax`` it is given and never simulates."""

from .frequency import plot_frequency_responses, save_frequency_figure
from .reproduction import (
    PAPER_CAPTIONS,
    plot_bump_response,
    plot_random_responses,
    plot_road_profiles,
)
from .roughness import plot_road_psd, save_road_psd_figure
from .series import (
    CONTROLLER_STYLES,
    SIGNAL_LABELS,
    new_figure,
    plot_comparison,
    plot_signal,
    save_time_series_figure,
    signal_label,
    time_series_panels,
)
from .studies import boxplot_figure, plot_boxes, plot_vs_speed, speed_figure, write_study_figures

__all__ = [
    "SIGNAL_LABELS",
    "CONTROLLER_STYLES",
    "new_figure",
    "plot_signal",
    "plot_comparison",
    "save_time_series_figure",
    "signal_label",
    "time_series_panels",
    "plot_frequency_responses",
    "save_frequency_figure",
    "PAPER_CAPTIONS",
    "plot_bump_response",
    "plot_road_profiles",
    "plot_random_responses",
    "plot_vs_speed",
    "plot_boxes",
    "speed_figure",
    "boxplot_figure",
    "write_study_figures",
    "plot_road_psd",
    "save_road_psd_figure",
]
