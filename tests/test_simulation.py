"""Batched simulation: reproducibility, record modes, named signals, CSV, bad settings."""

import math

import numpy as np
import pytest

from suspensim import (
    NO_NOISE,
    PAPER_RANGES,
    Bump,
    MeasuredProfile,
    Passive,
    RandomRoad,
    SuspensionError,
    compare,
    simulate,
)
from suspensim.signals import OUTPUTS

from conftest import CONTROLLERS

ROAD = RandomRoad("C", 35.0)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_same_seed_same_numbers_for_any_chunking_and_split(controllers, name):
    ctrl = controllers[name]
    opts = dict(duration=0.5, seed=9, warmup=0.1)
    whole = simulate(ctrl, ROAD, samples=5, **opts)
    again = simulate(ctrl, ROAD, samples=5, **opts)
    chunked = simulate(ctrl, ROAD, samples=5, chunk_size=2, **opts)
    single = simulate(ctrl, ROAD, samples=5, chunk_size=1, **opts)
    head = simulate(ctrl, ROAD, samples=2, **opts)
    tail = simulate(ctrl, ROAD, samples=3, first_vehicle=2, **opts)
    for key in OUTPUTS:
        np.testing.assert_array_equal(whole.signals[key], again.signals[key])
        np.testing.assert_array_equal(whole.signals[key], chunked.signals[key])
        np.testing.assert_array_equal(whole.signals[key], single.signals[key])
        np.testing.assert_array_equal(whole.signals[key],
                                      np.concatenate([head.signals[key], tail.signals[key]]))
    np.testing.assert_array_equal(whole.ms, np.concatenate([head.ms, tail.ms]))
    other = simulate(ctrl, ROAD, samples=5, duration=0.5, seed=10, warmup=0.1)
    assert not np.allclose(other.signals["road_height"], whole.signals["road_height"])
    # each car has its own masses, road and noise
    assert len(set(whole.ms)) == 5
    assert not np.allclose(whole.signals["road_height"][0], whole.signals["road_height"][1])


@pytest.mark.parametrize("name", CONTROLLERS)
@pytest.mark.parametrize("road", [ROAD, Bump()], ids=["random", "bump"])
def test_series_and_stats_give_the_same_rms_and_peak(controllers, name, road):
    opts = dict(duration=1.0, samples=3, seed=2, warmup=0.2)
    series = simulate(controllers[name], road, record="series", **opts)
    stats = simulate(controllers[name], road, record="stats", **opts)
    assert stats.signals is None
    for key in OUTPUTS:
        np.testing.assert_allclose(stats.rms[key], series.rms[key], rtol=1e-12, atol=1e-300)
        np.testing.assert_array_equal(stats.peak[key], series.peak[key])
        sig = series.signals[key]
        np.testing.assert_allclose(series.rms_samples[key], np.sqrt(np.mean(sig**2, axis=1)),
                                   rtol=1e-14)
        np.testing.assert_array_equal(series.peak[key], np.max(np.abs(sig), axis=1))


def test_shapes_names_and_metadata(car, controllers):
    res = simulate(controllers["fslqr"], ROAD, car=car, duration=0.25, dt=5e-4, samples=3,
                   seed=1)
    assert set(res.signals) == set(OUTPUTS) == set(res.rms) == set(res.peak)
    assert all(v.shape == (3, 500) for v in res.signals.values())
    assert res.time.shape == (500,)
    np.testing.assert_allclose(np.diff(res.time), 5e-4)
    assert res.time[0] == 0.0
    assert res.samples == 3 and res.controller == "fslqr" and res.seed == 1
    assert list(res.status) == ["ok"] * 3
    assert np.all((950 <= res.ms) & (res.ms <= 974) & (110 <= res.mu) & (res.mu <= 118))
    assert np.all(res.spectral_radius < 1)
    nominal = simulate(Passive(), ROAD, duration=0.1, samples=2, ranges=None)
    assert np.all(nominal.ms == car.ms) and np.all(nominal.mu == car.mu)
    means = res.mean_rms()
    assert means["acc"] == pytest.approx(np.mean(res.rms["acc"]))
    assert res.mean_peak()["swsc"] == pytest.approx(np.mean(res.peak["swsc"]))


def test_warmup_is_the_start_of_a_longer_run(controllers):
    ctrl = controllers["pid"]
    long = simulate(ctrl, ROAD, duration=0.8, samples=2, seed=3)
    warm = simulate(ctrl, ROAD, duration=0.5, warmup=0.3, samples=2, seed=3)
    for key in OUTPUTS:
        np.testing.assert_allclose(warm.signals[key], long.signals[key][:, 300:], rtol=1e-12,
                                   atol=1e-15 * np.max(np.abs(long.signals[key])))


def test_deterministic_road_is_followed_exactly():
    bump = Bump(start=0.05)
    res = simulate(Passive(), bump, duration=1.0, samples=2, noise=NO_NOISE)
    np.testing.assert_allclose(res.signals["road_height"][0], bump.profile(res.time),
                               atol=1e-15)
    profile = MeasuredProfile((0.0, 3.0, 4.0), (0.0, 0.02, 0.02), speed_kmh=36.0)
    res = simulate(Passive(), profile, duration=0.6, samples=1, noise=NO_NOISE)
    np.testing.assert_allclose(res.signals["road_height"][0], profile.profile(res.time),
                               atol=1e-15)
    # before the bump nothing moves; the passive car leaves the limits unbroken
    quiet = simulate(Passive(), bump, duration=1.0, samples=1, noise=NO_NOISE)
    assert np.all(quiet.signals["acc"][0, :50] == 0.0)
    assert quiet.peak["swsc"][0] < 1 and quiet.peak["dtlc"][0] < 1


def test_compare_meets_the_same_cars_and_roads(controllers):
    results = compare(controllers, ROAD, duration=0.3, samples=2, seed=4)
    assert list(results) == list(CONTROLLERS)
    base = results["passive"]
    for res in results.values():
        np.testing.assert_array_equal(res.ms, base.ms)
        np.testing.assert_array_equal(res.signals["road_height"], base.signals["road_height"])
    seq = compare([controllers["lqr"]], ROAD, duration=0.3, samples=2, seed=4)
    np.testing.assert_array_equal(seq["lqr"].signals["acc"], results["lqr"].signals["acc"])


def test_csv_round_trip(tmp_path, controllers):
    res = simulate(controllers["lqr"], ROAD, duration=0.05, samples=2, seed=5, first_vehicle=7)
    path = tmp_path / "run.csv"
    res.to_csv(path)
    header = path.read_text().splitlines()[0].split(",")
    assert header == ["vehicle", "time", *OUTPUTS]
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table.shape == (2 * 50, 2 + len(OUTPUTS))
    np.testing.assert_array_equal(table[:, 0], np.repeat([7, 8], 50))
    np.testing.assert_allclose(table[:, 1], np.tile(res.time, 2), atol=1e-6)
    for j, key in enumerate(OUTPUTS):
        np.testing.assert_allclose(table[:, 2 + j], res.signals[key].ravel(), rtol=1e-9,
                                   atol=1e-300)
    frame = res.to_pandas()
    assert list(frame.columns) == ["vehicle", "time", *OUTPUTS]
    np.testing.assert_array_equal(frame["acc"].to_numpy(), res.signals["acc"].ravel())
    stats = simulate(controllers["lqr"], ROAD, duration=0.05, record="stats")
    with pytest.raises(SuspensionError, match="record='series' to write time series"):
        stats.to_csv(tmp_path / "no.csv")
    with pytest.raises(SuspensionError, match="record='series' for time series"):
        stats.to_pandas()


@pytest.mark.parametrize("kwargs, message", [
    (dict(duration=1.0005), r"duration must be a whole number of time steps dt = 0.001; "
                            r"got 1.0005"),
    (dict(duration=0.0), "duration must be > 0; got 0"),
    (dict(duration=math.nan), "duration must be finite"),
    (dict(dt=0.0), "dt must be within"),
    (dict(dt=-1e-3), "dt must be within"),
    (dict(samples=0), "samples must be an integer >= 1; got 0"),
    (dict(samples=2.5), "samples must be an integer >= 1; got 2.5"),
    (dict(seed=-1), "seed must be an integer >= 0; got -1"),
    (dict(seed=1.0), "seed must be an integer >= 0; got 1.0"),
    (dict(warmup=-0.1), "warmup must be >= 0; got -0.1"),
    (dict(chunk_size=0), "chunk_size must be an integer >= 1; got 0"),
    (dict(record="all"), "record must be one of series, stats; got 'all'"),
    (dict(first_vehicle=-3), "first_vehicle must be an integer >= 0; got -3"),
])
def test_bad_settings(kwargs, message):
    opts = dict(duration=1.0)
    opts.update(kwargs)
    with pytest.raises(SuspensionError, match=message):
        simulate(Passive(), ROAD, **opts)


def test_bad_controller():
    with pytest.raises(SuspensionError, match="controller must be a Controller; got 'lqr'"):
        simulate("lqr", ROAD)


def test_progress_is_called_per_chunk():
    done = []
    simulate(Passive(), ROAD, duration=0.01, samples=5, chunk_size=2, progress=done.append,
             ranges=PAPER_RANGES)
    assert done == [2, 2, 1]


@pytest.mark.parametrize("options, argument, words", [
    (dict(samples=10**9), "samples", "GiB for its results"),
    (dict(duration=1e6, dt=1e-3, record="series"), "duration", "statistics only"),
    (dict(duration=1e300), "duration", "GiB"),
    (dict(samples=10**5, duration=1e5, record="stats"), "samples", "car-steps"),
])
def test_work_and_memory_are_bounded_before_anything_is_allocated(options, argument, words):
    """Refused at once with the estimate and the limit, never a MemoryError later."""
    import time

    from suspensim import Passive, RandomRoad, SuspensionError

    start = time.perf_counter()
    with pytest.raises(SuspensionError, match=words) as refused:
        simulate(Passive(), RandomRoad("C", 35.0), **options)
    assert refused.value.argument == argument
    assert "limit" in str(refused.value)
    assert time.perf_counter() - start < 1.0


def test_a_whole_cars_series_count_its_outputs_in_the_memory_bound():
    """A full car records about four times the quarter car's outputs: the bound counts
    them, so that a batch whose series would pass 4 GiB is refused before it runs."""
    from suspensim import Passive, RandomRoad, SuspensionError
    from suspensim.bodies import FullCar, HalfCar
    from suspensim.bodyloop import body_closed_loop
    from suspensim.simulation import MAX_RESULT_BYTES, output_count, result_bytes

    for car in (HalfCar(), FullCar()):
        # what the loop records, comfort included, is within the bound
        loop = body_closed_loop(car, RandomRoad("C", 100.0), dt=1e-3, comfort=True)
        assert len(loop.outputs) <= output_count(car.model) <= len(loop.outputs) + 1
    samples, steps = 2000, 10_000
    assert result_bytes(samples, steps) < MAX_RESULT_BYTES < result_bytes(
        samples, steps, model="full")
    with pytest.raises(SuspensionError, match="GiB for its results") as refused:
        simulate(Passive(), RandomRoad("C", 35.0), car=FullCar(), samples=samples,
                 duration=10.0, record="series")
    assert "statistics only (record='stats')" in str(refused.value)
