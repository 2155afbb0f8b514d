"""Tests of the figures: they draw the result's own numbers, label units and return their ax."""

import numpy as np
import pytest
from matplotlib.axes import Axes

from suspensim import PAPER_VEHICLE, Bump, Passive, RandomRoad, SuspensionError, simulate
from suspensim.controllers import make_controller
from suspensim.plots import (
    SIGNAL_LABELS,
    new_figure,
    plot_comparison,
    plot_signal,
    save_time_series_figure,
)


@pytest.fixture(scope="module")
def runs():
    road = Bump()
    return {name: simulate(make_controller(name, PAPER_VEHICLE), road, duration=0.8,
                           samples=2, seed=4)
            for name in ("passive", "fslqr")}


def test_plot_signal_draws_the_result_and_returns_its_ax(runs):
    result = runs["fslqr"]
    ax = plot_signal(result, "dtlc", vehicle=1)
    assert isinstance(ax, Axes)
    (line,) = ax.get_lines()
    np.testing.assert_array_equal(line.get_xdata(), result.time)
    np.testing.assert_array_equal(line.get_ydata(), result.signals["dtlc"][1])
    assert line.get_label() == "fslqr"
    assert ax.get_xlabel() == "time (s)"
    assert "DTLc" in ax.get_ylabel()


def test_plot_signal_draws_on_the_given_ax_with_units(runs):
    fig, axes = new_figure(1, 2)
    ax = axes[0, 1]
    assert plot_signal(runs["passive"], "acc", ax, label="mine", color="k") is ax
    assert ax.get_lines()[0].get_label() == "mine"
    assert "(m/s²)" in ax.get_ylabel()
    assert not axes[0, 0].get_lines()
    for label in SIGNAL_LABELS.values():
        assert label.endswith(")"), label  # every axis label ends with its unit


def test_result_plot_goes_through_plot_signal(runs):
    ax = runs["passive"].plot("force")
    assert isinstance(ax, Axes)
    assert np.all(ax.get_lines()[0].get_ydata() == 0.0)  # passive: no force
    assert ax.get_ylabel() == SIGNAL_LABELS["force"]


def test_plot_comparison_one_line_per_controller_and_a_legend(runs):
    labels = {"Passive control": runs["passive"], "FSLQR": runs["fslqr"]}
    ax = plot_comparison(labels, "swsc", title="Figure 3")
    lines = ax.get_lines()
    assert [line.get_label() for line in lines] == list(labels)
    np.testing.assert_array_equal(lines[1].get_ydata(), runs["fslqr"].signals["swsc"][0])
    assert [t.get_text() for t in ax.get_legend().get_texts()] == list(labels)
    assert ax.get_title() == "Figure 3"


def test_save_time_series_figure_writes_a_png_of_four_panels(runs, tmp_path):
    path = save_time_series_figure(runs["fslqr"], tmp_path / "run.png", vehicle=1)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (960, 984)  # 8 x (4 x 1.9 + 0.6) inches at 120 dpi


def test_bad_signal_is_refused(runs):
    with pytest.raises(SuspensionError, match="signal must be one of swsc, dtlc.*got 'speed'"):
        plot_signal(runs["passive"], "speed")


@pytest.mark.parametrize("vehicle", [2, -1, 0.5, True])
def test_vehicle_outside_the_batch_is_refused(runs, vehicle):
    with pytest.raises(SuspensionError, match=r"vehicle must be an integer in \[0, 1\]"):
        plot_signal(runs["passive"], "acc", vehicle=vehicle)


def test_statistics_only_result_is_refused():
    stats = simulate(Passive(), RandomRoad("C"), duration=0.2, record="stats")
    with pytest.raises(SuspensionError, match="statistics only; simulate with record='series'"):
        plot_signal(stats, "acc")


def test_empty_comparison_is_refused():
    with pytest.raises(SuspensionError, match="at least one SimulationResult"):
        plot_comparison({}, "acc")
