"""Studies of a half or a full car: the vehicle of any model, tracks, results per signal."""

from __future__ import annotations

import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import cli_json, run_cli
from study_files import EXAMPLES, write

from suspensim import simulate
from suspensim._blas import one_blas_thread
from suspensim._checks import SuspensionError
from suspensim.bodies import BodyMassRanges, FullCar, HalfCar, load_vehicle
from suspensim.bodyloop import body_closed_loop, stationary_rms
from suspensim.bodysim import BODY_CONTROLLERS
from suspensim.controllers import make_controller
from suspensim.controllers.body_lqr import body_lqr_design
from suspensim.signals import corner_signals, metric_signals
from suspensim.studies import Study, load_study, read_results, read_study, run_study, summarise
from suspensim.studies.summary import overview
from suspensim.vehicle import PAPER_VEHICLE

FULL = EXAMPLES / "vehicles" / "full.toml"

#: A full car on two speeds, passive and LQR; the car from the example file.
FULL_STUDY = f"""
schema_version = 1
name = "full-check"
vehicle = {str(FULL)!r}

[[controllers]]
name = "passive"

[[controllers]]
name = "lqr"

[[roads]]
kind = "random"
road_class = "C"
speed_kmh = [60, 110]
tracks = "coherent"

[simulation]
samples = 5
duration = 0.5
seed = 21
chunk_size = 2

[outputs]
figures = false
"""

#: Another car than the example's, as a half car given in the study's own table.
HALF_STUDY = """
schema_version = 1
name = "half-check"

[vehicle]
model = "half"
ms = 300.0
iy = 420.0
a = 1.1
b = 1.3
mu = [60.0, 55.0]
ks = 16000.0
cs = 1000.0
kt = 190000.0
ct = 0.0

[[uncertainty]]
label = "10pct"
ms_percent = 10.0
mu_percent = 5.0

[[controllers]]
name = "passive"

[[controllers]]
name = "lqr"

[[roads]]
kind = "random"
road_class = "D"
speed_kmh = 80

[simulation]
samples = 4
duration = 0.4
seed = 5
chunk_size = 3

[outputs]
figures = false
metrics = ["swsc", "acc"]
"""


def _run(tmp_path_factory, text: str, name: str):
    tmp = tmp_path_factory.mktemp(name)
    study = load_study(write(tmp, text))
    run_study(study, tmp / "run")
    return study, read_results(tmp / "run")


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    return _run(tmp_path_factory, FULL_STUDY, "full")


@pytest.fixture(scope="module")
def half(tmp_path_factory):
    return _run(tmp_path_factory, HALF_STUDY, "half")


def _simulated(study: Study, scenario, **options):
    """``simulate`` of a scenario's controller, road and cars, through its public signature."""
    controller = make_controller(scenario.controller.name, PAPER_VEHICLE)
    tracks = {} if scenario.tracks is None else {"tracks": scenario.tracks}
    # on one BLAS thread, as a study's chunk runs: LAPACK's Lyapunov solve of a whole car's
    # stationary start rounds differently on more threads (about 1e-12)
    with one_blas_thread():
            return simulate(controller, scenario.road, car=study.car, duration=scenario.duration,
                        dt=study.spec.simulation.dt, seed=scenario.seed,
                        ranges=scenario.uncertainty.ranges, record="stats",
                        comfort=study.spec.outputs.comfort, **tracks, **options)


@pytest.mark.parametrize("which", ["full", "half"])
def test_each_car_is_simulate_of_the_same_car_seed_and_index(which, request):
    study, table = request.getfixturevalue(which)
    signals = study.spec.signals
    assert signals == metric_signals(study.spec.outputs.metrics, study.car.model)
    for sc in study.scenarios:
        rows = table[table["scenario"] == sc.index].sort_values("vehicle")
        direct = _simulated(study, sc, samples=study.samples)
        for s in signals:
            np.testing.assert_allclose(rows[f"rms_{s}"], direct.rms[s], rtol=1e-12, atol=0)
            np.testing.assert_allclose(rows[f"peak_{s}"], direct.peak[s], rtol=1e-12, atol=0)
        np.testing.assert_allclose(rows["ms"], direct.ms, rtol=1e-15)
        # one car alone, by its index: the numbers depend on (seed, index) only
        alone = _simulated(study, sc, samples=1, first_vehicle=3)
        row = rows[rows["vehicle"] == 3].iloc[0]
        for s in signals:
            assert row[f"rms_{s}"] == pytest.approx(alone.rms[s][0], rel=1e-12, abs=0)
    assert set(table["status"]) == {"ok"}


def test_full_car_columns_are_signal_names_and_the_tracks(full):
    study, table = full
    assert study.car.model == "full" and study.spec.model == "full"
    for name in ("rms_swsc_fl", "rms_dtlc_rr", "rms_acc", "rms_pitch_acc", "rms_roll_acc",
                 "rms_acc_fl", "rms_force_rl", "peak_swsc_fr", "exact_rms_roll_acc"):
        assert name in table, name
    assert "rms_swsc" not in table  # no quarter-car columns
    # ISO 2631-1 of the heave acceleration at the centre of gravity, as on a quarter car
    assert {"aw", "vdv"} <= set(table)
    assert set(table["tracks"]) == {"coherent"}
    # within limits: every corner's SWSc and DTLc peak below 1
    corners = corner_signals("swsc", "full") + corner_signals("dtlc", "full")
    expected = np.all([table[f"peak_{s}"] < 1.0 for s in corners], axis=0)
    np.testing.assert_array_equal(table["within_limits"], expected)


def _exact_of_row(study: Study, scenario, row) -> dict[str, float]:
    """The exact statistics of one car of the table, built here from its masses: the car
    scaled to the row's ms and mu, its own loop, the Lyapunov solution of that loop."""
    car = study.car
    one = car.scaled(row["ms"], row["mu"] / car.mu[0])
    gain = None
    if scenario.controller.name == "lqr":
        q1, q2, q3, _ = make_controller("lqr", PAPER_VEHICLE).design.weights
        gain = body_lqr_design(car, {"swsc": q1, "dtlc": q2, "acc_corners": q3,
                                     "force": 1e-8}).gain
    tracks = scenario.tracks or "independent"
    return stationary_rms(body_closed_loop(one, scenario.road, dt=study.spec.simulation.dt,
                                           gain=gain, tracks=tracks))


@pytest.mark.parametrize("which", ["full", "half"])
def test_exact_columns_are_the_exact_statistics_of_each_car(which, request):
    study, table = request.getfixturevalue(which)
    for sc in study.scenarios:
        rows = table[table["scenario"] == sc.index]
        for _, row in rows.iloc[:2].iterrows():
            exact = _exact_of_row(study, sc, row)
            for s in study.spec.signals:
                assert row[f"exact_rms_{s}"] == pytest.approx(exact[s], rel=1e-9), s


def test_summary_is_per_signal(full):
    study, table = full
    summary = summarise(table, study)
    worst = {f"{k}_{m}_worst" for k in ("rms", "peak") for m in ("swsc", "dtlc", "force")}
    comfort = {"aw", "vdv"} if study.spec.outputs.comfort else set()
    assert set(summary["quantity"]) == ({f"rms_{s}" for s in study.spec.signals}
                                        | {f"peak_{s}" for s in study.spec.signals} | worst
                                        | comfort)
    lqr = summary[(summary["controller"] == "lqr") & (summary["speed_kmh"] == 60)]
    passive = summary[(summary["controller"] == "passive") & (summary["speed_kmh"] == 60)]
    for q in ("rms_acc", "rms_pitch_acc", "rms_swsc_fl"):
        mine = lqr[lqr["quantity"] == q].iloc[0]
        ref = passive[passive["quantity"] == q].iloc[0]["mean"]
        assert mine["improvement_pct"] == pytest.approx(100 * (ref - mine["mean"]) / ref)
        rows = table[(table["scenario"] == mine["scenario"])]
        assert mine["exact"] == pytest.approx(rows[f"exact_{q}"].mean(), rel=1e-12)
    # a force is no improvement, at any corner
    for q in ("rms_force_fl", "rms_force_worst"):
        assert lqr[lqr["quantity"] == q]["improvement_pct"].isna().all()
    # the worst corner: statistics over the cars of each car's largest corner value
    for kind, metric in (("rms", "dtlc"), ("peak", "swsc")):
        row = lqr[lqr["quantity"] == f"{kind}_{metric}_worst"].iloc[0]
        cars = table[table["scenario"] == row["scenario"]]
        per_car = cars[[f"{kind}_{s}" for s in corner_signals(metric, "full")]].max(axis=1)
        assert row["mean"] == pytest.approx(per_car.mean(), rel=1e-14)
        assert row["p95"] == pytest.approx(np.percentile(per_car, 95), rel=1e-14)
    row = lqr[lqr["quantity"] == "rms_swsc_worst"].iloc[0]
    cars = table[table["scenario"] == row["scenario"]]
    exact = cars[[f"exact_rms_{s}" for s in corner_signals("swsc", "full")]].max(axis=1)
    assert row["exact"] == pytest.approx(exact.mean(), rel=1e-14)
    header, rows = overview(summary, metric_signals(("acc",), "full"))
    assert "RMS pitch_acc" in header and "RMS acc_rr" in header and len(rows) == 4


def test_study_md_has_a_table_per_metric(tmp_path):
    text = FULL_STUDY.replace("samples = 5", "samples = 2").replace("figures = false",
                                                                   "figures = true")
    from suspensim.plots.studies import write_study_figures

    study = load_study(write(tmp_path, text))
    run = run_study(study, tmp_path / "run", figures=write_study_figures)
    md = (tmp_path / "run" / "study.md").read_text()
    for metric in ("At a glance", "swsc", "dtlc", "acc", "force"):
        assert f"### {metric}" in md
    assert "RMS swsc_worst" in md and "RMS force_worst" in md
    assert "RMS swsc_fl" in md and "RMS roll_acc" in md and "RMS force_rr" in md
    names = {p.name for p in run.files}
    assert {"whole_car_vs_speed.png", "rms_pitch_acc_vs_speed.png",
            "rms_roll_acc_boxplot.png"} <= names
    assert not any("swsc_fl" in n for n in names)  # the corners are in the whole-car figure


def test_vehicle_file_table_and_override_are_the_same_study(tmp_path):
    car = load_vehicle(FULL)
    table = "\n".join(f"{k} = {list(v) if isinstance(v, tuple) else v!r}"
                      for k, v in car.to_dict().items())
    inline = FULL_STUDY.replace(f"vehicle = {str(FULL)!r}", "") + f"\n[vehicle]\n{table}\n"
    by_file = load_study(write(tmp_path, FULL_STUDY, "a.toml"))
    by_table = load_study(write(tmp_path, inline, "b.toml"))
    quarter = FULL_STUDY.replace(f"vehicle = {str(FULL)!r}", "").replace(
        'tracks = "coherent"', "")
    by_override = load_study(write(tmp_path, quarter, "c.toml"), vehicle=FULL)
    assert by_file.car == by_table.car == by_override.car == car
    assert by_file.hash == by_table.hash
    # the override has the default tracks ("independent"): another study
    assert by_override.spec.roads[0].tracks == "independent"
    assert by_override.hash != by_file.hash
    assert load_study(write(tmp_path, quarter, "c.toml")).car == PAPER_VEHICLE
    # a relative file name is relative to the study file; a moved file is the same car
    (tmp_path / "cars").mkdir()
    (tmp_path / "cars" / "mine.toml").write_text(FULL.read_text())
    moved = load_study(write(tmp_path, FULL_STUDY.replace(repr(str(FULL)), '"cars/mine.toml"'),
                             "d.toml"))
    assert moved.hash == by_file.hash


def test_manifest_reads_back_the_whole_car_and_resumes(tmp_path):
    text = HALF_STUDY.replace("samples = 4", "samples = 2")
    study = load_study(write(tmp_path, text))
    from suspensim.studies.schema import StudySpec

    again = StudySpec.from_normalised(study.normalised)
    assert again.vehicle == study.car and again.hash == study.hash
    assert again.uncertainty[0].ranges == BodyMassRanges(ms_spread=0.1, mu_spread=0.05)
    run_study(study, tmp_path / "run")
    chunk = next((tmp_path / "run" / "chunks").glob("*.parquet"))
    chunk.unlink()
    first = read_results(tmp_path / "run", partial=True)
    resumed = run_study(load_study(tmp_path / "study.toml"), tmp_path / "run", resume=True)
    assert resumed.computed == 1 and len(read_results(tmp_path / "run")) == 2 * 2
    assert len(first) == 2  # one chunk of two cars per scenario


def test_default_uncertainty_of_a_whole_car_is_table1_relative_spread():
    raw = tomllib.loads(textwrap.dedent(FULL_STUDY))
    spec = read_study(raw)
    assert [u.label for u in spec.uncertainty] == ["table1"]
    assert spec.uncertainty[0].ranges == BodyMassRanges()
    assert spec.outputs.comfort is True  # the Wk filter on the heave at the CG, as on a quarter car
    raw["uncertainty"] = [{"label": "spread", "ms_spread": 0.02}, {"label": "none"}]
    levels = read_study(raw).uncertainty
    assert levels[0].ranges == BodyMassRanges(ms_spread=0.02, mu_spread=0.0)
    assert levels[1].ranges is None


def _refused(raw: dict, match: str):
    with pytest.raises(SuspensionError, match=match) as exc:
        Study(read_study(raw))
    assert "\n" not in str(exc.value)
    return exc.value


def _full_raw(**changes) -> dict:
    raw = tomllib.loads(textwrap.dedent(FULL_STUDY))
    raw.update(changes)
    return raw


def test_unknown_tracks_is_one_line():
    raw = _full_raw()
    raw["roads"][0]["tracks"] = "parallel"
    exc = _refused(raw, r"^roads\[0\]\.tracks: tracks must be one of independent, identical, "
                        r"coherent; got 'parallel'")
    assert exc.argument == "roads[0].tracks"


def test_tracks_on_a_car_with_one_track_is_one_line():
    raw = tomllib.loads(textwrap.dedent(HALF_STUDY))
    raw["roads"][0]["tracks"] = "identical"
    _refused(raw, r"^roads\[0\]\.tracks: a full car's left and right tracks; a half car has "
                  "one track")
    raw["vehicle"] = {}
    _refused(raw, r"^roads\[0\]\.tracks: .* a quarter car has one track")


def test_a_controller_not_on_a_whole_car_names_the_scenario_and_the_controller():
    name = next(n for n in ("pid", "fslqr", "h2", "skyhook") if n not in BODY_CONTROLLERS)
    raw = _full_raw()
    raw["controllers"].append({"name": name, "label": "mine"})
    exc = _refused(raw, rf"^controllers\[2\]\.name: {name} does not run on a full car yet "
                        r"\(scenario 2: mine on random C at 60 km/h\); the controllers that "
                        rf"do: {', '.join(BODY_CONTROLLERS)}$")
    assert exc.argument == "controllers[2].name"


def test_bad_whole_car_input_is_one_line_each(tmp_path):
    cases = [
        ({"vehicle": {"model": "truck"}}, r"^vehicle\.model: must be one of quarter, half, "
                                          r"full; got 'truck'"),
        ({"vehicle": {"model": "full", "mu": [35, 35, 40]}}, r"^vehicle\.mu: mu must be one "
                                                              r"number or 4"),
        ({"vehicle": {"model": "half", "ix": 400.0}}, r"^vehicle\.ix: unknown key"),
        ({"vehicle": 3}, r"^vehicle: must be a table \(\[vehicle\]\) or a vehicle file's name"),
        ({"vehicle": str(tmp_path / "missing.toml")}, r"^vehicle: .*missing\.toml"),
        ({"uncertainty": [{"label": "kg", "ms": [1100.0, 1300.0]}]},
         r"^uncertainty\[0\]\.ms: a full car's mass uncertainty is relative: give ms_percent"),
        ({"uncertainty": [{"label": "big", "mu_percent": 150.0}]},
         r"^uncertainty\[0\]\.mu_percent: must be below 100 .*got 150\.0"),
        ({"uncertainty": [{"label": "two", "ms_percent": 5.0, "ms_spread": 0.05}]},
         r"^uncertainty\[0\]\.ms_spread: give ms_percent or ms_spread, not both"),
        ({"dampers": [{"kind": "semi-active"}]}, r"^dampers: a full car has no semi-active "
                                                 r"damper"),
        ({"bump_stops": {}}, r"^bump_stops: a full car has no semi-active damper or bump stops"),
        ({"roads": [{"kind": "bump", "speed_kmh": 35}]}, r"^roads\[0\]\.kind: a full car runs "
                                                         r"on random roads only"),
    ]
    for changes, match in cases:
        _refused(_full_raw(**changes), match)
    quarter = tomllib.loads(textwrap.dedent(HALF_STUDY))
    quarter["vehicle"] = {}
    quarter["uncertainty"] = [{"label": "s", "ms_spread": 0.1}]
    _refused(quarter, r"^uncertainty\[0\]\.ms_spread: is a half or full car's relative spread")


def test_cli_study_run_takes_a_vehicle_file(tmp_path, capsys):
    quarter = FULL_STUDY.replace(f"vehicle = {str(FULL)!r}", "").replace(
        'tracks = "coherent"', "").replace("samples = 5", "samples = 2").replace(
        "speed_kmh = [60, 110]", "speed_kmh = 70")
    path = write(tmp_path, quarter)
    payload = cli_json(["study", "run", str(path), "--out", str(tmp_path / "run"),
                        "--vehicle", str(EXAMPLES / "vehicles" / "half.toml"), "--json"], capsys)
    assert payload["vehicles"] == 2 * 2
    table = read_results(tmp_path / "run")
    assert "rms_swsc_f" in table and "rms_pitch_acc" in table and "rms_swsc" not in table
    assert isinstance(load_study(path, vehicle=EXAMPLES / "vehicles" / "half.toml").car,
                      HalfCar)


def test_cli_refuses_a_controller_not_on_the_vehicle_in_one_line(tmp_path, capsys):
    text = FULL_STUDY.replace('name = "lqr"', 'name = "pid"')
    if "pid" in BODY_CONTROLLERS:
        pytest.skip("pid runs on a whole car")
    code, _, err = run_cli(["study", "run", str(write(tmp_path, text)), "--out",
                              str(tmp_path / "run")], capsys)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "controllers[1].name: pid does not run on a full car yet (scenario 1" in err
    assert not (tmp_path / "run").exists()


def test_example_fullcar_study_with_passive_and_lqr(tmp_path):
    """examples/fullcar.toml as written (every controller runs on a whole car), run short
    with passive and LQR (the finite-state designs take minutes on the full car)."""
    path = EXAMPLES / "fullcar.toml"
    raw = tomllib.loads(path.read_text())
    names = [c["name"] for c in raw["controllers"]]
    assert names == ["passive", "lqr", "fslqr", "h2"]
    assert all(n in BODY_CONTROLLERS for n in names)
    assert raw["roads"][0]["speed_kmh"] == [50, 70, 90, 110, 130]
    assert len(load_study(path).scenarios) == 20
    raw["controllers"] = [c for c in raw["controllers"] if c["name"] in ("passive", "lqr")]
    raw["simulation"].update(samples=2, duration=0.2, chunk_size=2)
    raw["outputs"]["figures"] = False
    study = Study(read_study(raw, base=path.parent))
    assert isinstance(study.car, FullCar) and study.car == load_vehicle(FULL)
    assert len(study.scenarios) == 10
    run_study(study, tmp_path / "run")
    table = read_results(tmp_path / "run")
    summary = summarise(table, study)
    acc = summary[summary["quantity"] == "rms_acc"].set_index(["controller", "speed_kmh"])
    # the full-state LQR (Table 2's comfort weights) is far smoother than the passive car
    for v in (50, 130):
        assert acc.loc[("lqr", v), "mean"] < 0.5 * acc.loc[("passive", v), "mean"]
    assert np.all(np.isfinite(table["exact_rms_pitch_acc"]))


def test_figure_of_the_whole_car_has_a_panel_per_body_motion_and_worst_corner(full):
    from suspensim.plots.studies import whole_car_figure

    study, table = full
    summary = summarise(table, study)
    axes = whole_car_figure(summary).axes
    assert [a.get_ylabel() for a in axes] == [
        "RMS acc, m/s^2", "RMS pitch_acc, rad/s^2", "RMS roll_acc, rad/s^2",
        "RMS swsc (worst corner), 1", "RMS dtlc (worst corner), 1"]
    # a line per controller, a point per speed: the summary's means
    for ax, q in ((axes[0], "rms_acc"), (axes[3], "rms_swsc_worst")):
        lines = ax.get_lines()
        assert [ln.get_label() for ln in lines] == ["passive", "lqr"]
        lqr = summary[(summary["quantity"] == q) & (summary["controller"] == "lqr")]
        np.testing.assert_array_equal(lines[1].get_ydata(),
                                      lqr.sort_values("speed_kmh")["mean"].to_numpy())


@pytest.mark.dask
@pytest.mark.slow
def test_whole_car_study_on_dask_gives_the_in_process_table(full, tmp_path):
    import pandas as pd

    from suspensim.studies import dask_client

    study, table = full
    with dask_client(workers=2) as client:
        run = run_study(study, tmp_path / "cluster", client=client)
    assert run.computed == run.chunks == 2 * 2 * 3
    pd.testing.assert_frame_equal(read_results(tmp_path / "cluster"), table, check_exact=True)


def test_a_path_given_as_text_and_as_a_path_is_the_same_car(tmp_path):
    a = load_study(write(tmp_path, HALF_STUDY), vehicle=str(FULL))
    b = load_study(tmp_path / "study.toml", vehicle=Path(FULL))
    assert a.car == b.car and a.hash == b.hash


def test_study_show_of_a_whole_car_shows_the_body_and_the_worst_corners(full, tmp_path,
                                                                         capsys):
    from suspensim.studies import headline

    study, _ = full
    assert headline(study) == ("acc", "pitch_acc", "roll_acc", "swsc_worst", "dtlc_worst",
                               "force_worst")
    path = write(tmp_path, FULL_STUDY.replace("samples = 5", "samples = 1"))
    run_study(load_study(path), tmp_path / "run")
    code, out, _ = run_cli(["study", "show", str(tmp_path / "run")], capsys)
    assert code == 0
    assert "RMS pitch_acc" in out and "RMS dtlc_worst" in out and "RMS swsc_fl" not in out


def test_an_exact_zero_has_no_gap_in_the_overview(full):
    study, table = full
    header, rows = overview(summarise(table, study), ("force_worst",))
    passive = next(r for r in rows if r[1] == "passive")
    assert passive[-1] == "0" and "nan" not in " ".join(passive)


def test_cli_study_run_with_a_bad_vehicle_file_is_one_line(tmp_path, capsys):
    study = write(tmp_path, FULL_STUDY)
    bad = tmp_path / "bad.toml"
    bad.write_text('model = "full"\nmu = [35, 35, 40]\n')
    for vehicle, expected in ((tmp_path / "missing.toml", "missing.toml"),
                              (bad, "mu must be one number or 4")):
        code, _, err = run_cli(["study", "run", str(study), "--out", str(tmp_path / "run"),
                                "--vehicle", str(vehicle)], capsys)
        assert code == 2 and err.count("\n") == 1 and expected in err, err
    assert not (tmp_path / "run").exists()
