"""Tests of the figure files of a rerun."""

import pytest
from matplotlib.image import imread

from suspensim.reproduction.figures import write_figures

FIGURES = ["fig3_bump_swsc.png", "fig4_bump_dtlc.png", "fig5_bump_acc.png",
           "fig6_road_profiles.png", "fig7_random_swsc.png", "fig8_random_dtlc.png",
           "fig9_random_acc.png"]


@pytest.mark.slow
def test_figures_3_to_9_are_written_in_order(short_run, tmp_path):
    paths = write_figures(short_run, tmp_path)
    assert [p.name for p in paths] == FIGURES
    assert all(p.parent == tmp_path for p in paths)
    # one row per road class for Figures 6-9: taller than the single-axes bump figures
    heights = {p.name: imread(p).shape[0] for p in paths}
    assert heights["fig6_road_profiles.png"] > heights["fig3_bump_swsc.png"]


@pytest.mark.slow
def test_body_acceleration_figures_carry_a_zoom_of_the_active_laws(short_run, tmp_path):
    heights = {p.name: imread(p).shape[0] for p in write_figures(short_run, tmp_path)}
    # Figure 5 has a second axes (the active laws alone), Figure 9 one per road class;
    # Figure 3's active laws travel as far as the passive car: no zoom
    assert heights["fig5_bump_acc.png"] > 1.5 * heights["fig3_bump_swsc.png"]
    assert heights["fig9_random_acc.png"] > 1.5 * heights["fig7_random_swsc.png"]
