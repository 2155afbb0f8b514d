"""The frequency-response figure: one ax per performance output, the responses' own numbers."""

import json

import numpy as np
import pytest

from suspensim import PAPER_VEHICLE, SuspensionError
from suspensim.cli import main
from suspensim.plots.frequency import plot_frequency_responses, save_frequency_figure
from suspensim.plots.series import new_figure
from suspensim.signals import PERFORMANCE
from suspensim.summaries import frequency_responses

F = np.array([0.5, 1.0, 2.0, 8.0])


@pytest.fixture(scope="module")
def responses():
    return frequency_responses(("passive", "fslqr"), F, car=PAPER_VEHICLE, dt=1e-3,
                               road_input="height")


def test_each_ax_draws_every_response_of_its_output(responses):
    _, axes = new_figure(1, 3)
    drawn = plot_frequency_responses(responses, axes[0])
    assert [ax.get_title() for ax in drawn] == ["Suspension work stroke coefficient",
                                                "Dynamic tyre load coefficient",
                                                "Sprung-mass (body) vertical acceleration"]
    for ax, output in zip(drawn, PERFORMANCE):
        lines = ax.get_lines()
        assert [line.get_label() for line in lines] == ["passive", "fslqr"]
        for line, r in zip(lines, responses.values()):
            np.testing.assert_array_equal(line.get_ydata(), r.magnitude(output))
        assert ax.get_xscale() == ax.get_yscale() == "log"
    assert drawn[0].get_legend() is not None and drawn[1].get_legend() is None


def test_it_refuses_what_it_cannot_draw(responses):
    _, axes = new_figure(1, 2)
    with pytest.raises(SuspensionError, match="axes must be 3"):
        plot_frequency_responses(responses, axes[0])
    with pytest.raises(SuspensionError, match="at least one FrequencyResponse"):
        plot_frequency_responses({}, new_figure(1, 3)[1][0])


def test_save_writes_a_png(responses, tmp_path):
    path = save_frequency_figure(responses, tmp_path / "f.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_frequency_plots_and_prints_the_summary(capsys, tmp_path):
    path = tmp_path / "f.png"
    with pytest.raises(SystemExit) as exc:
        main(["frequency", "--controller", "passive", "--controller", "fslqr", "--fmin", "0.5",
              "--fmax", "8", "--points", "4", "--plot", str(path), "--json"])
    out, err = capsys.readouterr()
    assert exc.value.code == 0, err
    payload = json.loads(out)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert payload["road_input"] == "height" and len(payload["frequency_hz"]) == 4
    f = np.geomspace(0.5, 8.0, 4)
    np.testing.assert_allclose(payload["frequency_hz"], f, rtol=1e-12)
    want = frequency_responses(("fslqr",), f, car=PAPER_VEHICLE, dt=1e-3, road_input="height")
    np.testing.assert_allclose(payload["magnitude"]["fslqr"]["acc"],
                               want["fslqr"].magnitude("acc"), rtol=1e-9)


@pytest.mark.parametrize("road_input, units", [
    ("height", ("1/m", "1/m", "1/s²")),     # SWSc, DTLc are ratios; m/s^2 per m of height
    ("velocity", ("s/m", "s/m", "1/s")),    # ... per m/s of road velocity
])
def test_axes_carry_physical_units_and_titles_in_words(road_input, units):
    responses = frequency_responses(("passive",), F, car=PAPER_VEHICLE, dt=1e-3,
                                    road_input=road_input)
    _, axes = new_figure(1, 3)
    drawn = plot_frequency_responses(responses, axes[0])
    road = {"height": "m of road height", "velocity": "m/s of road velocity"}[road_input]
    for ax, output, unit in zip(drawn, PERFORMANCE, units):
        assert ax.get_xlabel() == "frequency (Hz)"
        assert ax.get_ylabel() == f"|{output}| per {road} ({unit})"
        assert ax.get_title() != output and ax.get_title()[0].isupper()


def test_gain_units_are_the_output_unit_over_the_road_unit():
    from suspensim.plots.frequency import gain_unit

    # acc (m/s^2) per road height (m) is 1/s^2: the magnitude at 1 Hz of a rigid car
    # (|acc| = (2 pi f)^2 |zr|) has that unit; ratios per m are 1/m
    assert [gain_unit(o, "height") for o in PERFORMANCE] == ["1/m", "1/m", "1/s^2"]
    assert [gain_unit(o, "velocity") for o in PERFORMANCE] == ["s/m", "s/m", "1/s"]


def test_it_refuses_responses_to_different_road_inputs():
    mixed = {**frequency_responses(("passive",), F, car=PAPER_VEHICLE, dt=1e-3,
                                   road_input="height"),
             "lqr": frequency_responses(("lqr",), F, car=PAPER_VEHICLE, dt=1e-3,
                                        road_input="velocity")["lqr"]}
    with pytest.raises(SuspensionError, match="one road input"):
        plot_frequency_responses(mixed, new_figure(1, 3)[1][0])
