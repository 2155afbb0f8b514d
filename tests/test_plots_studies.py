"""The study figures: drawn from a summary and a results table on the axes they are given."""

from __future__ import annotations

import pytest
from matplotlib.figure import Figure

from study_files import tiny_run

from suspensim.plots.studies import (
    boxplot_figure,
    plot_boxes,
    plot_vs_speed,
    speed_figure,
    write_study_figures,
)
from suspensim.studies import summarise


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    study, _, table = tiny_run(tmp_path_factory)
    return table, summarise(table, study)


def test_vs_speed_has_a_line_per_controller_and_a_point_per_speed(tiny):
    table, summary = tiny
    ax = Figure().subplots()
    assert plot_vs_speed(summary, "rms_acc", road="random", road_class="B", ax=ax) is ax
    lines = ax.get_lines()
    assert [line.get_label() for line in lines] == ["passive", "FSLQR"]
    assert list(lines[0].get_xdata()) == [35.0, 70.0]
    rows = summary[(summary["quantity"] == "rms_acc") & (summary["road_class"] == "B")
                   & (summary["controller"] == "FSLQR")].sort_values("speed_kmh")
    assert list(lines[1].get_ydata()) == list(rows["mean"])
    assert ax.get_title() == "random, class B"


def test_boxes_and_the_figures_written(tiny, tmp_path):
    table, summary = tiny
    ax = Figure().subplots()
    plot_boxes(table[table["scenario"] < 2], "rms_acc", uncertainty="5pct", ax=ax)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["passive", "FSLQR"]
    assert len(speed_figure(summary, "rms_acc").axes) == 3  # classes B, C and the bump
    title = boxplot_figure(table, "rms_acc")._suptitle.get_text()
    assert "random B 35 km/h, sensors noisy" in title
    paths = write_study_figures(tmp_path, table, summary, ["acc"])
    assert [p.name for p in paths] == ["rms_acc_vs_speed.png", "rms_acc_boxplot.png"]
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths)
