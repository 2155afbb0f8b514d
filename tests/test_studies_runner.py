"""Running a study in this process: the numbers, shared cars, chunking, unstable cars."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from study_files import TINY, tiny_run, write

from suspensim.controllers import make_controller
from suspensim.roads import Bump, RandomRoad
from suspensim.sensors import SensorNoise
from suspensim.simulation import simulate
from suspensim.studies import load_study, read_results, run_study, summarise
from suspensim.vehicle import ParameterRanges, QuarterCar


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return tiny_run(tmp_path_factory)


def test_table_has_every_car_once_and_matches_a_direct_simulation(tiny):
    study, _, table = tiny
    n = study.samples
    assert len(table) == n * len(study.scenarios)
    counts = table.groupby("scenario")["vehicle"].apply(lambda v: sorted(v.tolist()))
    assert all(v == list(range(n)) for v in counts)
    # scenario 1: FSLQR, class B, 35 km/h; recomputed through the public simulator in one batch
    sc = study.scenarios[1]
    assert (sc.controller.label, sc.road.road_class, sc.road.speed_kmh) == ("FSLQR", "B", 35.0)
    ref = simulate(make_controller("fslqr", QuarterCar()), RandomRoad("B", 35.0),
                   duration=0.4, warmup=0.1, samples=n, seed=sc.seed, noise=SensorNoise(),
                   ranges=ParameterRanges(ms=(962 * 0.95, 962 * 1.05), mu=(110.0, 118.0)),
                   record="stats")
    rows = table[table["scenario"] == 1].sort_values("vehicle")
    np.testing.assert_array_equal(rows["ms"], ref.ms)
    np.testing.assert_array_equal(rows["rms_acc"], ref.rms["acc"])
    np.testing.assert_array_equal(rows["peak_dtlc"], ref.peak["dtlc"])
    assert np.all((rows["ms"] >= 962 * 0.95) & (rows["ms"] <= 962 * 1.05))
    # the bump scenario (passive) against a direct simulation too
    bump = [s for s in study.scenarios if s.road.kind == "bump"][0]
    ref = simulate(make_controller("passive", QuarterCar()), Bump(start=0.1), duration=0.6,
                   warmup=0.1, samples=n, seed=bump.seed, noise=SensorNoise(),
                   ranges=ParameterRanges(ms=(962 * 0.95, 962 * 1.05), mu=(110.0, 118.0)),
                   record="stats")
    rows = table[table["scenario"] == bump.index].sort_values("vehicle")
    np.testing.assert_array_equal(rows["rms_swsc"], ref.rms["swsc"])


def test_controllers_on_a_road_share_cars_and_speeds_differ(tiny):
    study, _, table = tiny
    by = {s.index: s for s in study.scenarios}
    a, b = table[table["scenario"] == 0], table[table["scenario"] == 1]
    assert by[0].seed == by[1].seed and by[0].controller != by[1].controller
    np.testing.assert_array_equal(a["ms"].to_numpy(), b["ms"].to_numpy())
    c = table[table["scenario"] == 2]  # class B at 70 km/h: a different environment
    assert by[2].seed != by[0].seed
    assert not np.array_equal(a["ms"].to_numpy(), c["ms"].to_numpy())


def test_sensor_grades_and_uncertainty_levels_share_the_cars_of_a_road(tmp_path):
    text = TINY.replace('[[sensors]]\nlabel = "noisy"', '[[sensors]]\nlabel = "noisy"\n\n'
                        '[[sensors]]\nlabel = "ideal"\nenabled = false\n\n'
                        '[[uncertainty]]\nlabel = "none"')
    text = text.replace("samples = 20", "samples = 4").replace(
        'road_class = ["B", "C"]', 'road_class = "B"').replace("speed_kmh = [35, 70]",
                                                               "speed_kmh = 35")
    study = load_study(write(tmp_path, text))
    assert len(study.scenarios) == 2 * 2 * 2 * 2
    run_study(study, tmp_path / "run")
    t = read_results(tmp_path / "run")
    road = t[t["road_kind"] == "random"]
    assert road["seed"].nunique() == 1
    key = ["vehicle"]
    pick = {(c, s, u): g.set_index(key) for (c, s, u), g in
            road.groupby(["controller", "sensors", "uncertainty"])}
    # the passive car reads no sensor: the grades give it exactly the same ride
    pd.testing.assert_series_equal(pick["passive", "noisy", "5pct"]["rms_acc"],
                                   pick["passive", "ideal", "5pct"]["rms_acc"])
    assert not pick["FSLQR", "noisy", "5pct"]["rms_acc"].equals(
        pick["FSLQR", "ideal", "5pct"]["rms_acc"])
    # the level without uncertainty keeps the nominal masses; the road profile is shared
    assert (pick["passive", "noisy", "none"]["ms"] == 962.0).all()
    assert not (pick["passive", "noisy", "5pct"]["ms"] == 962.0).any()


def test_results_do_not_depend_on_chunking_or_on_the_rest_of_the_study(tiny, tmp_path):
    study, _, table = tiny
    one_chunk = load_study(write(tmp_path, TINY.replace("chunk_size = 8", "chunk_size = 20")))
    run_study(one_chunk, tmp_path / "one")
    pd.testing.assert_frame_equal(read_results(tmp_path / "one"), table, check_exact=True)
    # drop the class-B road and the bump: the class-C scenarios keep their numbers
    fewer = TINY.replace('road_class = ["B", "C"]', 'road_class = "C"')
    fewer = fewer.split("[[roads]]\nkind = \"bump\"")[0] + "[[sensors]]" + \
        fewer.split("[[sensors]]")[1]
    small = load_study(write(tmp_path, fewer, "fewer.toml"))
    assert len(small.scenarios) == 4
    run_study(small, tmp_path / "fewer")
    other = read_results(tmp_path / "fewer")
    mine = table[table["road_class"] == "C"].reset_index(drop=True)
    cols = ["vehicle", "seed", "ms", "mu", "rms_acc", "rms_dtlc", "peak_swsc"]
    pd.testing.assert_frame_equal(other[cols], mine[cols], check_exact=True)


def test_unstable_cars_are_data_not_errors(tmp_path):
    # a negative sky-hook gain pumps energy into the body: every car is unstable
    text = TINY.replace('name = "fslqr"', 'name = "pid"\ngains = [0.0, -80000.0, 0.0]')
    text = text.replace("samples = 20", "samples = 3")
    study = load_study(write(tmp_path, text))
    run_study(study, tmp_path / "run")
    table = read_results(tmp_path / "run")
    bad = table[table["controller"] == "FSLQR"]
    assert len(bad) == 3 * 5 and (bad["spectral_radius"] > 1).all()
    assert bad["status"].eq("unstable").all()
    assert table[table["controller"] == "passive"]["status"].eq("ok").all()
    summary = summarise(table, study)
    rows = summary[summary["controller"] == "FSLQR"]
    assert (rows["unstable"] == 3).all() and (rows["ok"] == 0).all() and rows["mean"].isna().all()


@pytest.mark.slow
def test_in_process_run_does_not_import_dask(tmp_path):
    path = write(tmp_path, TINY.replace("samples = 20", "samples = 2"))
    code = ("import sys; from suspensim.studies import load_study, run_study; "
            f"run_study(load_study({str(path)!r}), {str(tmp_path / 'r')!r}); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('dask', 'distributed')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=600, check=True)
    assert done.stdout.strip() == "[]"


def test_run_writes_study_md_and_the_figures_it_is_given(tmp_path):
    study = load_study(write(tmp_path, TINY.replace("samples = 20", "samples = 2")))
    drawn = []

    def figures(out, table, summary, metrics):
        drawn.append((len(table), tuple(metrics)))
        path = out / "figures.png"
        path.write_bytes(b"png")
        return [path]

    run = run_study(study, tmp_path / "run", figures=figures)
    assert drawn == [(2 * 10, ("swsc", "dtlc", "acc", "force"))]
    assert [p.name for p in run.files] == ["results.parquet", "summary.csv", "study.md",
                                           "figures.png"]
    md = (tmp_path / "run" / "study.md").read_text()
    assert "# Study: tiny" in md and "![figures](figures/figures.png)" in md
    assert f"`{study.hash}`" in md and "sampled cars per scenario: 2 (seed 11)" in md
    no_figures = load_study(write(tmp_path, TINY.replace("samples = 20", "samples = 2")
                                  + "\n[outputs]\nfigures = false\n", "quiet.toml"))
    run = run_study(no_figures, tmp_path / "quiet", figures=figures)
    assert len(drawn) == 1 and len(run.files) == 3
