"""Per-car seeded random streams and the sampled batches of a Monte Carlo."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ._kernel import seed_words, uniforms
from .vehicle import ParameterRanges, QuarterCar, RelativeRanges, VehicleBatch, resolve_ranges

__all__ = ["vehicle_streams", "sample_batch", "MASS_STREAM", "ROAD_STREAM", "NOISE_STREAM"]

#: Sub-streams of each car's seed: its masses, its road, its sensor noise.
MASS_STREAM, ROAD_STREAM, NOISE_STREAM = 0, 1, 2


def vehicle_streams(seed: int, index: int) -> tuple[np.random.Generator, ...]:
    """The three generators of car ``index``: masses, road, sensor noise.

    They depend on (seed, index) only, so a car gets the same numbers whatever the batch
    size, the chunking or the machine it runs on, and every controller meets the same
    cars, roads and noise.
    """
    return tuple(
        np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(index, j))))
        for j in (MASS_STREAM, ROAD_STREAM, NOISE_STREAM)
    )


def sample_batch(
    car: QuarterCar, ranges: ParameterRanges | RelativeRanges | None, seed: int,
    indices: Sequence[int],
) -> VehicleBatch:
    """The cars ``indices`` of a seeded Monte Carlo over ``ranges`` (None: all nominal).

    ``ranges`` as :func:`~suspensim.vehicle.resolve_ranges` reads them: relative to ``car``,
    or explicit ranges that contain its nominal masses.

    The masses are ``vehicle_streams(seed, i)[0].random(2)`` mapped onto the ranges; the
    compiled streams give exactly those numbers without building a Generator per car.
    """
    idx = np.asarray(indices, dtype=np.uint64).reshape(-1)
    u = uniforms(seed_words(seed), idx, MASS_STREAM, 2)
    return VehicleBatch.sample(car, resolve_ranges(ranges, car), u)
