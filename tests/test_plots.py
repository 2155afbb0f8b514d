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
    signal_label,
    time_series_panels,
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


@pytest.fixture(scope="module")
def full_run():
    from suspensim.bodies import FullCar

    return simulate(make_controller("lqr", PAPER_VEHICLE), Bump(side="left"), car=FullCar(),
                    duration=0.5, samples=2, seed=1, record="series")


def test_plot_signal_draws_a_corner_of_a_whole_car(full_run):
    ax = plot_signal(full_run, "swsc_rl", vehicle=1)
    (line,) = ax.get_lines()
    np.testing.assert_array_equal(line.get_ydata(), full_run.signals["swsc_rl"][1])
    assert ax.get_ylabel() == "SWSc RL (-)"
    assert plot_signal(full_run, "roll_acc").get_ylabel() == "roll acceleration (rad/s²)"
    assert signal_label("travel_measured_fl") == "measured suspension travel FL (m)"


def test_a_whole_car_refuses_the_quarter_cars_names_naming_its_own(full_run):
    with pytest.raises(SuspensionError, match=r"signal must be one of swsc_fl, .*roll_acc.*"
                                              r"got 'swsc'"):
        plot_signal(full_run, "swsc")
    with pytest.raises(SuspensionError, match="signal 'speed_fl' has no axis label"):
        signal_label("speed_fl")


def test_time_series_panels_of_each_model():
    quarter = time_series_panels("quarter")
    assert [lines for _, lines in quarter] == [(("swsc", ""),), (("dtlc", ""),),
                                               (("acc", "heave"),), (("force", ""),)]
    assert [label for label, _ in quarter] == [SIGNAL_LABELS[k] for k in
                                               ("swsc", "dtlc", "acc", "force")]
    full = dict(time_series_panels("full"))
    assert list(full) == ["SWSc (-)", "DTLc (-)", "heave acceleration (m/s²)",
                          "pitch, roll acceleration (rad/s²)", "actuator force u (N)"]
    assert full["SWSc (-)"] == (("swsc_fl", "FL"), ("swsc_fr", "FR"), ("swsc_rl", "RL"),
                                ("swsc_rr", "RR"))
    assert full["pitch, roll acceleration (rad/s²)"] == (("pitch_acc", "pitch"),
                                                         ("roll_acc", "roll"))
    half = dict(time_series_panels("half"))
    assert half["actuator force u (N)"] == (("force_f", "F"), ("force_r", "R"))
    assert "pitch acceleration (rad/s²)" in half
    with pytest.raises(SuspensionError, match="model must be one of quarter, half, full"):
        time_series_panels("bus")


def test_save_time_series_figure_of_a_full_car_draws_every_corner(full_run, tmp_path,
                                                                 monkeypatch):
    import suspensim.plots.series as series

    drawn = []
    real = series.plot_signal

    def spy(result, signal, ax=None, vehicle=0, **kwargs):
        drawn.append((signal, vehicle, kwargs.get("label")))
        return real(result, signal, ax=ax, vehicle=vehicle, **kwargs)

    monkeypatch.setattr(series, "plot_signal", spy)
    path = save_time_series_figure(full_run, tmp_path / "full.png", vehicle=1)
    expected = [(s, 1, None if len(lines) == 1 else name)
                for _, lines in time_series_panels("full") for s, name in lines]
    assert drawn == expected
    data = path.read_bytes()
    assert (int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")) == \
        (960, 1212)  # 8 x (5 x 1.9 + 0.6) inches at 120 dpi
