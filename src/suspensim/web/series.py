"""The first car's time series that a simulation response returns, decimated to a bound."""

from __future__ import annotations

import math

__all__ = ["series_payload"]


def series_payload(first, max_series_points: int) -> dict:
    """``time``, ``series`` (every recorded signal of car 0 of ``first``, by name: a whole
    car's at every corner) and ``series_stride``, every ``series_stride``-th sample so
    that at most ``max_series_points`` remain.

    ``first`` is a :class:`~suspensim.simulation.SimulationResult` with series whose car 0
    is car 0 of the batch (its masses, road and noise depend on the seed and its index
    only).
    """
    stride = max(1, math.ceil(first.time.shape[0] / max_series_points))
    # copies, not views: a view would keep the whole series of every controller alive
    # until the response is built (a request's memory would grow with them)
    return {"time": first.time[::stride].copy(),
            "series": {k: v[0, ::stride].copy() for k, v in first.signals.items()},
            "series_stride": stride}
