"""The scenario grid of a study, its seeds and its chunks."""

from __future__ import annotations

from study_files import TINY, write

from suspensim.roads import RandomRoad
from suspensim.studies import SCENARIO_COLUMNS, road_seed


def test_grid_order_seeds_and_columns(tmp_path):
    study = load(tmp_path)
    scenarios = study.scenarios
    # (classes B, C x speeds 35, 70 + the bump) x one grade x one level x two controllers
    assert len(scenarios) == (2 * 2 + 1) * 2
    assert [s.index for s in scenarios] == list(range(10))
    assert [s.controller.label for s in scenarios[:2]] == ["passive", "FSLQR"]
    assert [(s.road.road_class, s.road.speed_kmh) for s in scenarios[:8:2]] == \
        [("B", 35.0), ("B", 70.0), ("C", 35.0), ("C", 70.0)]
    # the controllers of a road share its seed; every road and speed has its own
    assert all(a.seed == b.seed for a, b in zip(scenarios[::2], scenarios[1::2]))
    assert len({s.seed for s in scenarios}) == 5
    assert scenarios[0].seed == road_seed(11, RandomRoad("B", 35.0))
    bump = scenarios[-1]
    assert (bump.road.kind, bump.duration, bump.warmup) == ("bump", 0.6, 0.1)
    assert (scenarios[0].duration, scenarios[0].warmup) == (0.4, 0.1)
    columns = bump.columns()
    assert tuple(columns) == SCENARIO_COLUMNS
    assert (columns["road"], columns["road_class"], columns["travel_std"]) == ("bump", "", 1e-4)


def test_chunks_cover_every_car_once(tmp_path):
    study = load(tmp_path)
    chunks = study.chunks()
    assert len(chunks) == len(study.scenarios) * 3  # 20 cars in chunks of 8
    assert [(c.first_vehicle, c.vehicles) for c in chunks[:3]] == [(0, 8), (8, 8), (16, 4)]
    assert chunks[3].name == "s00001-v000000000"
    assert sum(c.vehicles for c in chunks) == study.total_vehicles == 200
    assert all(c.car == study.car and c.dt == 1e-3 and c.comfort for c in chunks)


def load(tmp_path):
    from suspensim.studies import load_study

    return load_study(write(tmp_path, TINY))
