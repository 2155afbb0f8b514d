"""A study's scenario grid (roads x classes x speeds x sensors x uncertainty x controllers)
and its chunks of cars, the units of work."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._checks import SuspensionError
from ..bodies import FullCar, HalfCar, load_vehicle
from ..bodysim import BODY_CONTROLLERS
from ..controllers.registry import SEMI_ACTIVE_NAMES
from ..dampers import BumpStops
from ..roads import Bump, RandomRoad
from ..simulation import MAX_CAR_STEPS
from ..vehicle import QuarterCar
from .schema import (
    PASSIVE_DAMPER,
    ControllerSpec,
    DamperSpec,
    SensorGrade,
    StudySpec,
    UncertaintyLevel,
    read_study,
    read_study_file,
    road_content,
)

__all__ = ["SCENARIO_COLUMNS", "Scenario", "Chunk", "Study", "load_study", "road_seed", "MAX_CHUNKS"]

#: Columns that describe a scenario in the results table (one value per scenario).
SCENARIO_COLUMNS = ("scenario", "controller", "controller_name", "damper", "road", "road_kind",
                    "road_class", "speed_kmh", "sensors", "travel_std", "acc_std",
                    "noise", "uncertainty", "seed")


def road_seed(study_seed: int, road: RandomRoad | Bump) -> int:
    """The seed shared by every scenario on one road (kind, class, speed, parameters).

    A spawned child of ``SeedSequence(study_seed)`` whose spawn key is a digest of the
    road's content, so a road gets the same cars, profiles and noise whatever else the
    study holds, and different roads or speeds get independent streams. Controllers,
    sensor grades and uncertainty levels on that road share the streams (common random
    numbers), so their differences are not blurred by sampling different cars.
    """
    text = json.dumps(road_content(road), sort_keys=True, separators=(",", ":"))
    key = int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")
    child = np.random.SeedSequence(study_seed, spawn_key=(key,))
    # 63 bits, so that the seed fits the int64 column of the results table
    return int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class Scenario:
    """One combination: a controller on one road at one speed, a sensor grade, a level of
    uncertainty, and what carries the controller's force.

    Attributes
    ----------
    index : int
        Position in the study's scenario list (the ``scenario`` column).
    controller : ControllerSpec
    road_label : str
        The label of the study's road this one comes from.
    road : RandomRoad or Bump
        One class (random roads) and one speed.
    sensors : SensorGrade
    uncertainty : UncertaintyLevel
    seed : int
        The road's seed: car ``i`` of this scenario uses the streams
        ``SeedSequence(seed, spawn_key=(i, j))`` of :func:`~suspensim.sampling.vehicle_streams`.
    duration, warmup : float
        Recorded and warm-up time of this scenario, s.
    start : {"stationary", "rest"}
        Where its cars start (:func:`~suspensim.simulate`).
    damper : DamperSpec
        The ideal actuator, a semi-active damper, or the passive car's own damper.
    bump_stops : BumpStops or None
    lift_off : bool
        The hard limits (:func:`~suspensim.simulate`).
    tracks : str or None
        A full car's left and right tracks (:data:`~suspensim.bodyloop.TRACKS`); None on
        a quarter or half car.
    """

    index: int
    controller: ControllerSpec
    road_label: str
    road: RandomRoad | Bump
    sensors: SensorGrade
    uncertainty: UncertaintyLevel
    seed: int
    duration: float
    warmup: float
    start: str = "stationary"
    damper: DamperSpec = PASSIVE_DAMPER
    bump_stops: BumpStops | None = None
    lift_off: bool = True
    tracks: str | None = None

    def columns(self) -> dict:
        """This scenario's values of :data:`SCENARIO_COLUMNS`, and ``tracks`` after them on
        a full car (a quarter car's tables keep their columns)."""
        noise = self.sensors.noise
        return {
            "scenario": self.index, "controller": self.controller.label,
            "controller_name": self.controller.name, "damper": self.damper.label,
            "road": self.road_label,
            "road_kind": self.road.kind, "road_class": getattr(self.road, "road_class", ""),
            "speed_kmh": self.road.speed_kmh, "sensors": self.sensors.label,
            "travel_std": noise.rms[0], "acc_std": noise.rms[1],
            "noise": noise.enabled, "uncertainty": self.uncertainty.label,
            "seed": self.seed,
        } | ({} if self.tracks is None else {"tracks": self.tracks})


@dataclass(frozen=True)
class Chunk:
    """Cars ``[first_vehicle, first_vehicle + vehicles)`` of one scenario: a unit of work.

    Everything a worker needs travels with it, so it runs the same anywhere.
    """

    scenario: Scenario
    first_vehicle: int
    vehicles: int
    car: QuarterCar | HalfCar | FullCar
    dt: float
    #: The signals whose RMS and peak are columns (``StudySpec.signals``: the metrics on a
    #: quarter car, ``swsc_fl``, ..., ``acc``, ``pitch_acc``, ... on a whole car).
    metrics: tuple[str, ...]
    comfort: bool = False

    @property
    def name(self) -> str:
        return f"s{self.scenario.index:05d}-v{self.first_vehicle:09d}"


def _expand(spec: StudySpec) -> list[Scenario]:
    sim = spec.simulation
    out = []
    for road_spec in spec.roads:
        for road in road_spec.roads():
            seed = road_seed(sim.seed, road)
            for sensors in spec.sensors:
                for level in spec.uncertainty:
                    for damper, controller in _carried(spec):
                        out.append(Scenario(
                            index=len(out), controller=controller, road_label=road_spec.label,
                            road=road, sensors=sensors, uncertainty=level, seed=seed,
                            duration=sim.duration if road_spec.duration is None
                            else road_spec.duration,
                            warmup=sim.warmup if road_spec.warmup is None else road_spec.warmup,
                            start=sim.start, damper=damper, bump_stops=spec.bump_stops,
                            lift_off=sim.lift_off, tracks=road_spec.tracks,
                        ))
    return out


def _carried(spec: StudySpec) -> list[tuple[DamperSpec, ControllerSpec]]:
    """The (damper, controller) pairs of one road, sensor grade and uncertainty level.

    Dampers slower, controllers faster; a passive controller once, on its own damper (it
    has no command to give an actuator or a damper), where the first damper's laws are; a
    classic semi-active law only on the semi-active dampers (it needs one).
    """
    pairs = []
    for j, damper in enumerate(spec.dampers):
        for controller in spec.controllers:
            if controller.name == "passive":
                if j == 0:
                    pairs.append((PASSIVE_DAMPER, controller))
            elif damper.damper is not None or controller.name not in SEMI_ACTIVE_NAMES:
                pairs.append((damper, controller))
    return pairs


@dataclass(frozen=True, eq=False)
class Study:
    """A checked study and its scenario grid.

    Build it with :func:`load_study` (a TOML file) or :meth:`from_dict` (a parsed one).

    Attributes
    ----------
    spec : StudySpec
        The study's parts, each a checked core object.
    """

    spec: StudySpec
    _scenarios: tuple = field(init=False, repr=False)

    def __post_init__(self):
        if not isinstance(self.spec, StudySpec):
            raise SuspensionError("Study needs a normalised study (a StudySpec); build it with "
                                  "load_study or Study.from_dict")
        object.__setattr__(self, "_scenarios", tuple(_expand(self.spec)))
        _check_whole_car(self.spec, self._scenarios)
        _check_work(self.spec.simulation, len(self._scenarios))

    @classmethod
    def from_dict(cls, raw: dict) -> Study:
        """Check a parsed study file (see the keys in docs/studies.md)."""
        return cls(read_study(raw))

    @property
    def normalised(self) -> dict:
        """The normalised study (plain values): what the hash and the manifest hold."""
        return self.spec.normalised

    @property
    def hash(self) -> str:
        return self.spec.hash

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def car(self) -> QuarterCar | HalfCar | FullCar:
        return self.spec.vehicle

    @property
    def samples(self) -> int:
        """Sampled cars per scenario."""
        return self.spec.simulation.samples

    @property
    def scenarios(self) -> list[Scenario]:
        return list(self._scenarios)

    @property
    def total_vehicles(self) -> int:
        return self.samples * len(self._scenarios)

    def chunks(self) -> list[Chunk]:
        """The work, scenario by scenario, in blocks of ``simulation.chunk_size`` cars."""
        sim, outputs = self.spec.simulation, self.spec.outputs
        return [Chunk(sc, lo, min(sim.chunk_size, sim.samples - lo), self.car, sim.dt,
                      self.spec.signals, outputs.comfort)
                for sc in self._scenarios for lo in range(0, sim.samples, sim.chunk_size)]


def _check_whole_car(spec: StudySpec, scenarios) -> None:
    """Refuse, when the study is read, a controller that does not run on its half or full
    car (:data:`~suspensim.bodysim.BODY_CONTROLLERS`), naming its first scenario."""
    if spec.model == "quarter":
        return
    for i, controller in enumerate(spec.controllers):
        if controller.name in BODY_CONTROLLERS:
            continue
        first = next(sc for sc in scenarios if sc.controller is controller)
        road = first.road
        where = getattr(road, "road_class", "")
        raise SuspensionError(
            f"controllers[{i}].name: {controller.name} does not run on a {spec.model} car "
            f"yet (scenario {first.index}: {controller.label} on {road.kind} "
            f"{where + ' ' if where else ''}at {road.speed_kmh:g} km/h); the controllers "
            f"that do: {', '.join(BODY_CONTROLLERS)}", argument=f"controllers[{i}].name")


#: The most chunks of one study: each is a task and a file of the run directory.
MAX_CHUNKS = 100_000


def _check_work(sim, scenarios: int) -> None:
    """Refuse, before any directory is made, a study of too many chunks or car-steps."""
    chunks = scenarios * -(-sim.samples // sim.chunk_size)
    if chunks > MAX_CHUNKS:
        raise SuspensionError(
            f"this study makes {chunks} chunks ({scenarios} scenario(s) x samples "
            f"{sim.samples} / chunk_size {sim.chunk_size}), each a task and a file; the "
            f"limit is {MAX_CHUNKS}: a larger chunk_size or fewer samples",
            argument="chunk_size")
    steps = round((sim.duration + sim.warmup) / sim.dt)
    work = scenarios * sim.samples * steps
    if work > MAX_CAR_STEPS:
        raise SuspensionError(
            f"this study asks for {float(work):.3g} car-steps ({scenarios} scenario(s) x "
            f"{sim.samples} cars x {steps} steps); the limit is {MAX_CAR_STEPS:.0e} (hours "
            "of work): fewer samples or a shorter duration", argument="samples")


def load_study(path: str | Path, *, vehicle=None) -> Study:
    """Read and check a study file (TOML).

    Parameters
    ----------
    path : path
        The study file.
    vehicle : path, QuarterCar, HalfCar or FullCar, optional
        A car, or a vehicle file of any model (:func:`~suspensim.bodies.load_vehicle`), in
        place of the study's ``vehicle`` (``suspensim study run --vehicle FILE``).

    Raises
    ------
    SuspensionError
        ``FILE: key.path: the core's message`` for the first problem found.
    """
    if isinstance(vehicle, (str, Path)):
        vehicle = load_vehicle(vehicle)
    spec = read_study_file(path, vehicle=vehicle)
    try:
        return Study(spec)
    except SuspensionError as exc:
        raise SuspensionError(f"{Path(path).name}: {exc}", argument=exc.argument) from None
