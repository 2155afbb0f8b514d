"""The core's sensor noise and actuator that a request's fields describe (shared by the
quarter car's and the whole car's endpoints)."""

from __future__ import annotations

from ..actuator import Actuator
from ..sensors import SensorNoise
from .errors import fields_of
from .models import AnalyzeRequest, NoiseFields, Scenario

__all__ = ["noise_of", "actuator_of"]


def noise_of(req: NoiseFields) -> SensorNoise:
    """The request's noise; an RMS counts as given only when the request gives it."""
    given = req.model_fields_set
    with fields_of(NoiseFields):
        return SensorNoise.of(
            travel_noise=req.travel_noise if "travel_noise" in given else None,
            acc_noise=req.acc_noise if "acc_noise" in given else None,
            travel_density=req.travel_noise_density, acc_density=req.acc_noise_density,
            bandwidth_hz=req.sensor_bandwidth_hz, enabled=not req.no_noise)


def actuator_of(req: Scenario | AnalyzeRequest) -> Actuator:
    """As ``--force-limit`` and ``--actuator-bandwidth`` (analyze has no force limit: the
    exact statistics are of a linear loop)."""
    with fields_of(type(req)):
        return Actuator(force_limit=getattr(req, "force_limit", None),
                        bandwidth_hz=req.actuator_bandwidth,
                        rate_limit=getattr(req, "rate_limit", None))
