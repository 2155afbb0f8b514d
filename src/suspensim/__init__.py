"""suspensim: active-suspension controllers for cars with few sensors (FSLQR and friends)."""

from ._checks import SuspensionError, UnstableDesignError
from .actuator import Actuator
from .analysis import StationaryStats, closed_loop_poles, stationary_stats
from .signals import OUTPUTS
from .controllers import (
    FSLQR,
    PID,
    Controller,
    FullStateLQR,
    Passive,
    fslqr_design,
    fslqr_objective,
    lqr_design,
)
from .roads import ROAD_CLASSES, Bump, MeasuredProfile, RandomRoad
from .sensors import DEFAULT_NOISE, NO_NOISE, SensorNoise
from .simulation import SimulationResult, compare, simulate
from .vehicle import PAPER_RANGES, PAPER_VEHICLE, ParameterRanges, QuarterCar, VehicleBatch

__version__ = "0.1.0"

__all__ = [
    "SuspensionError",
    "UnstableDesignError",
    "QuarterCar",
    "ParameterRanges",
    "VehicleBatch",
    "PAPER_VEHICLE",
    "PAPER_RANGES",
    "Bump",
    "RandomRoad",
    "MeasuredProfile",
    "ROAD_CLASSES",
    "SensorNoise",
    "DEFAULT_NOISE",
    "NO_NOISE",
    "Controller",
    "Passive",
    "FullStateLQR",
    "FSLQR",
    "PID",
    "lqr_design",
    "fslqr_design",
    "fslqr_objective",
    "simulate",
    "compare",
    "SimulationResult",
    "stationary_stats",
    "StationaryStats",
    "closed_loop_poles",
    "OUTPUTS",
    "Actuator",
]
