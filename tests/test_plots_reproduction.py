"""Tests of the drawings of Figures 3-9: titles, curves and the bump's span on given axes."""

import numpy as np
import pytest

from suspensim.paper import METHODS, TABLE_CLASSES
from suspensim.plots import new_figure
from suspensim.plots.reproduction import (
    PAPER_CAPTIONS,
    plot_bump_response,
    plot_random_responses,
    plot_road_profiles,
)


@pytest.mark.parametrize("metric", ["swsc", "dtlc", "acc"])
def test_bump_response_draws_every_method_and_the_bump(short_run, metric):
    _, axes = new_figure()
    bump = short_run.settings.case.bump()
    ax = plot_bump_response(short_run.bump_series, metric, bump, axes[0, 0], number=3,
                            who="car 0")
    assert ax is axes[0, 0]
    assert [line.get_label() for line in ax.get_lines()] == list(METHODS)
    assert ax.get_title().startswith(f"Figure 3. The {PAPER_CAPTIONS[metric]} under the")
    assert "50 mm x 6 m bump at 35 km/h; car 0)" in ax.get_title()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "wheel on the bump" in labels


def test_road_profiles_one_axes_per_class(short_run):
    fig, axes = new_figure(len(TABLE_CLASSES), 1)
    series = {c: short_run.random_series[c]["Passive control"] for c in TABLE_CLASSES}
    plot_road_profiles(series, fig, axes[:, 0], speed_kmh=35.0, warmup=1.0)
    titles = [ax.get_title() for ax in axes[:, 0]]
    assert titles[0].startswith("(a) Road pavement under the national standard C-grade")
    assert "Gq = 64e-6 m³, 35 km/h" in titles[1]
    assert "after 1 s warm-up" in fig.get_suptitle()
    (line,) = axes[0, 0].get_lines()
    assert list(line.get_ydata()) == list(series["C"].signals["road_height"][0])


def test_random_responses_one_axes_per_class(short_run):
    fig, axes = new_figure(len(TABLE_CLASSES), 1)
    plot_random_responses(short_run.random_series, "acc", fig, axes[:, 0], number=9,
                          who="car 0", warmup=1.0)
    assert fig.get_suptitle().startswith(f"Figure 9. The {PAPER_CAPTIONS['acc']} under random")
    for ax, letter in zip(axes[:, 0], "ab"):
        assert ax.get_title().startswith(f"({letter}) under the national standard")
        assert len(ax.get_lines()) == len(METHODS)


def test_active_zoom_factor_is_the_ratio_of_the_peaks(short_run):
    import numpy as np

    from suspensim.plots.reproduction import active_zoom_factor

    series = short_run.bump_series
    peak = {k: np.max(np.abs(r.signals["acc"][0])) for k, r in series.items()}
    want = peak["Passive control"] / max(v for k, v in peak.items() if k != "Passive control")
    assert active_zoom_factor(series, "acc") == pytest.approx(want, rel=1e-12)
    assert want > 3  # the passive body acceleration dwarfs the active laws'
    assert active_zoom_factor({"LQR": series["LQR"]}, "acc") == 1.0


def test_bump_acceleration_gets_a_panel_of_the_active_laws_alone(short_run):
    _, axes = new_figure(2, 1)
    bump = short_run.settings.case.bump()
    plot_bump_response(short_run.bump_series, "acc", bump, axes[0, 0], number=5, who="car 0",
                       zoom=axes[1, 0])
    zoom = axes[1, 0]
    assert [line.get_label() for line in zoom.get_lines()] == [m for m in METHODS
                                                                 if m != "Passive control"]
    assert "the active laws alone" in zoom.get_title()
    full, zoomed = np.ptp(axes[0, 0].get_ylim()), np.ptp(zoom.get_ylim())
    assert zoomed < full / 3


def test_random_acceleration_gets_one_zoom_panel_per_class(short_run):
    fig, axes = new_figure(2 * len(TABLE_CLASSES), 1)
    plot_random_responses(short_run.random_series, "acc", fig, axes[::2, 0], number=9,
                          who="car 0", warmup=1.0, zoom_axes=axes[1::2, 0])
    for ax, letter in zip(axes[1::2, 0], "ab"):
        assert ax.get_title().startswith(f"({letter}) zoomed: the active laws alone")
        assert len(ax.get_lines()) == len(METHODS) - 1
