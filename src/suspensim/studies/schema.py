"""The study file (TOML, schema version 1), read into the core's own checked, frozen objects."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path

from .._files import read_toml
from .._checks import (
    SuspensionError,
    check_choice,
    check_finite,
    check_int,
    check_nonnegative,
    check_positive,
    check_time_step,
    warn_renamed,
)
from ..bodies import BodyMassRanges, FullCar, HalfCar, load_vehicle
from ..bodyloop import check_tracks
from ..comfort import wk_sections
from ..controllers.registry import SEMI_ACTIVE_NAMES, check_settings, make_controller
from ..dampers import BumpStops, SemiActiveDamper
from ..profiles import read_profile
from ..roads import Bump, Profile, RandomRoad
from ..sensors import DEFAULT_NOISE, SensorNoise
from ..signals import METRICS, MODELS, metric_signals
from ..simulation import STARTS
from ..vehicle import DEFAULT_RANGES, PAPER_VEHICLE, ParameterRanges, QuarterCar

__all__ = [
    "SCHEMA_VERSION",
    "RENAMED",
    "ControllerSpec",
    "DamperSpec",
    "ACTIVE",
    "PASSIVE_DAMPER",
    "DAMPER_KINDS",
    "UncertaintyLevel",
    "SensorGrade",
    "RoadSpec",
    "SimulationSpec",
    "OutputsSpec",
    "StudySpec",
    "road_content",
    "read_study",
    "read_study_file",
    "normalise_study",
    "study_hash",
]

#: The version of the study-file format this module reads.
SCHEMA_VERSION = 1

#: Keys renamed to the common vocabulary, per table: ``{new: old}``. The old spelling still
#: reads (with a deprecation warning) and stays the normalised study's, so that a study's
#: hash, which ``--resume`` compares, is the same in either spelling and as before.
RENAMED = {
    "simulation": {"samples": "vehicles", "duration": "duration_s", "dt": "dt_s",
                   "warmup": "warmup_s"},
    "roads": {"height": "height_m", "length": "length_m", "start": "start_s",
              "duration": "duration_s", "warmup": "warmup_s"},
    "sensors": {"travel_noise": "travel_std", "acc_noise": "acc_std"},
}

#: The study-file key of a core argument: old Python field names, and make_controller's.
_KEY_OF_ARGUMENT = {old: new for table in RENAMED.values() for new, old in table.items()}
_KEY_OF_ARGUMENT["controller"] = "name"
_KEY_OF_ARGUMENT.update({"ranges.ms": "ms", "ranges.mu": "mu"})
_KEY_OF_ARGUMENT["damper_bandwidth"] = "bandwidth_hz"
_KEY_OF_ARGUMENT.update({"travel_density": "travel_noise_density",
                         "acc_density": "acc_noise_density",
                         "noise.bandwidth_hz": "bandwidth_hz"})

_TOP = {"schema_version", "name", "description", "vehicle", "uncertainty", "controllers",
        "roads", "sensors", "simulation", "outputs", "dampers", "bump_stops"}
_UNCERTAINTY = {"label", "ms", "mu", "ms_percent", "mu_percent", "ms_spread", "mu_spread"}
_CONTROLLER = {"name", "label", "weights", "gains"}
_ROAD = {"kind", "label", "speed_kmh", "duration", "warmup"}
_RANDOM = _ROAD | {"road_class", "f0", "n0", "tracks"}
_BUMP = _ROAD | {"height", "length", "start"}
_PROFILE = _ROAD | {"profile", "track", "offset", "repeat", "profile_sha256"}
_KINDS = {"random": _RANDOM, "bump": _BUMP, "profile": _PROFILE}
_SENSORS = {"label", "travel_noise", "acc_noise", "travel_noise_density", "acc_noise_density",
            "bandwidth_hz", "enabled"}
_SIMULATION = {"samples", "duration", "dt", "warmup", "start", "seed", "chunk_size",
               "lift_off"}
_DAMPER = {"label", "kind", "c_min", "c_max", "bandwidth_hz"}
_BUMP_STOPS = {"bump_clearance", "rebound_clearance", "stiffness", "progression", "table"}
#: The kinds of a ``[[dampers]]`` entry: the law's force through the study's ideal
#: actuator beside the passive damper, or a semi-active damper in place of the passive one.
DAMPER_KINDS = ("active", "semi-active")
_OUTPUTS = {"metrics", "percentiles", "figures", "comfort"}


def _fail(path: str, message: str) -> SuspensionError:
    return SuspensionError(f"{path}: {message}", argument=path)


@contextlib.contextmanager
def _at(path: str, keys: Collection[str] = ()) -> Iterator[None]:
    """Re-raise a core error with its study-file key path prefixed.

    An error whose argument is one of the table's ``keys`` (in the core's spelling or the
    file's) points at that key, ``roads[1].speed_kmh: ...``; any other at ``path`` itself.
    """
    try:
        yield
    except SuspensionError as exc:
        where = path
        if exc.argument:
            base, bracket, rest = exc.argument.partition("[")
            key = _KEY_OF_ARGUMENT.get(base, base)
            if key in keys:
                where = f"{path}.{key}{bracket}{rest}"
        raise _fail(where, str(exc)) from None


def _canonical(table: str, values: dict) -> dict:
    """``values`` under the normalised study's spelling of ``table``'s keys (the old one)."""
    renamed = RENAMED.get(table, {})
    return {renamed.get(k, k): v for k, v in values.items()}


def _whole_steps(name: str, value: float, dt: float) -> float:
    """``value`` (s), refused unless it is a whole number of time steps ``dt``."""
    steps = round(value / dt)
    if abs(steps * dt - value) > 1e-9 * max(value, 1.0):
        raise SuspensionError(f"{name} must be a whole number of time steps dt = {dt:g}; "
                              f"got {value!r}", argument=name)
    return value


def _setting(name: str, value) -> bool:
    if not isinstance(value, bool):
        raise SuspensionError(f"{name} must be true or false; got {value!r}", argument=name)
    return value


@dataclass(frozen=True)
class ControllerSpec:
    """A controller of a study: its registry name, label and design settings.

    Checking it designs nothing (an H2 or robust design is an optimisation); :meth:`make`
    designs it through :func:`~suspensim.controllers.make_controller`.

    Examples
    --------
    >>> ControllerSpec("pid", gains=(0, 8e4, 0)).label
    'pid'
    >>> try:
    ...     ControllerSpec("passive", weights=(1, 2, 3, 4))
    ... except SuspensionError as exc:
    ...     print(exc.argument)
    weights
    """

    name: str
    label: str | None = None
    weights: tuple[float, ...] | None = None
    gains: tuple[float, ...] | None = None

    def __post_init__(self):
        weights, gains = check_settings(self.name, weights=self.weights, gains=self.gains)
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "gains", gains)
        if self.label is None:
            object.__setattr__(self, "label", self.name)

    @property
    def settings(self) -> dict:
        """The settings given, as keywords of ``make_controller``."""
        return {k: v for k, v in (("gains", self.gains), ("weights", self.weights))
                if v is not None}

    def make(self, car: QuarterCar):
        """The controller designed on ``car``."""
        return make_controller(self.name, car, **self.settings)


@dataclass(frozen=True)
class DamperSpec:
    """What carries a law's force in a study: ``damper`` None is the ideal actuator beside
    the passive damper, else the :class:`~suspensim.dampers.SemiActiveDamper` in its place."""

    label: str
    damper: SemiActiveDamper | None = None

    def normalised(self) -> dict:
        if self.damper is None:
            return {"label": self.label, "kind": "active"}
        d = self.damper
        return {"label": self.label, "kind": "semi-active", "c_min": d.c_min,
                "c_max": d.c_max, "bandwidth_hz": d.bandwidth_hz}


#: The one entry of a study without ``[[dampers]]``: every law on the ideal actuator.
ACTIVE = DamperSpec("active")
#: What the passive car's scenarios carry: its own damper ``cs`` (it has no command, so it
#: runs once per road, sensor grade and uncertainty level, whatever the ``[[dampers]]``).
PASSIVE_DAMPER = DamperSpec("passive")


@dataclass(frozen=True)
class UncertaintyLevel:
    """A level of mass uncertainty: ``ranges`` None keeps every car at the nominal masses.

    A quarter car's ranges are in kg (:class:`~suspensim.vehicle.ParameterRanges`); a half
    or full car's relative (:class:`~suspensim.bodies.BodyMassRanges`: the sprung mass with
    the inertias, every unsprung mass together).
    """

    label: str
    ranges: ParameterRanges | BodyMassRanges | None

    def normalised(self) -> dict:
        # a whole car's spreads as fractions, the object's own floats: read back, they
        # give the same cars and the same hash
        if isinstance(self.ranges, BodyMassRanges):
            return {"label": self.label, "ms_spread": self.ranges.ms_spread,
                    "mu_spread": self.ranges.mu_spread}
        return {"label": self.label} | {
            m: None if self.ranges is None or getattr(self.ranges, m) is None
            else list(getattr(self.ranges, m)) for m in ("ms", "mu")}


@dataclass(frozen=True)
class SensorGrade:
    """A grade of the two sensors: the noise every car of its scenarios reads."""

    label: str
    noise: SensorNoise


@dataclass(frozen=True)
class RoadSpec:
    """A road of a study: one core road per class and speed, and its own durations.

    Attributes
    ----------
    label : str
    road : RandomRoad or Bump
        The road at the first class and speed; :meth:`roads` varies those.
    speeds : tuple of float
        km/h, each a scenario.
    road_classes : tuple of str
        ISO 8608 classes, each a scenario (random roads; empty for a bump).
    duration, warmup : float or None
        This road's recorded and warm-up time, s (None: the simulation's).
    source : dict, optional
        A profile road's file (the resolved path), track and offset, as the study gave them.
    tracks : str or None
        A full car's left and right tracks on a random road
        (:data:`~suspensim.bodyloop.TRACKS`); None for a quarter or half car (one track).
    """

    label: str
    road: RandomRoad | Bump | Profile
    speeds: tuple[float, ...]
    road_classes: tuple[str, ...] = ()
    duration: float | None = None
    warmup: float | None = None
    source: dict | None = None
    tracks: str | None = None

    def roads(self) -> list[RandomRoad | Bump]:
        """Every class x speed of this road, classes slowest."""
        if not self.road_classes:
            return [dataclasses.replace(self.road, speed_kmh=v) for v in self.speeds]
        return [dataclasses.replace(self.road, road_class=c, speed_kmh=v)
                for c in self.road_classes for v in self.speeds]

    def normalised(self) -> dict:
        entry = dict(road_content(self.road), label=self.label, speed_kmh=list(self.speeds))
        if self.road_classes:
            entry["road_class"] = list(self.road_classes)
        timing = {k: v for k, v in (("duration", self.duration), ("warmup", self.warmup))
                  if v is not None}
        tracks = {} if self.tracks is None else {"tracks": self.tracks}
        return entry | (self.source or {}) | tracks | _canonical("roads", timing)


def road_content(road: RandomRoad | Bump) -> dict:
    """What one core road is, in the normalised study's keys (its seed digests this)."""
    if road.kind == "random":
        return {"kind": road.kind, "road_class": road.road_class, "speed_kmh": road.speed_kmh,
                "f0": road.f0, "n0": road.n0}
    if road.kind == "profile":
        # the heights themselves, not the file's name: a renamed file is the same road
        return {"kind": road.kind, "speed_kmh": road.speed_kmh,
                "repeat": road.ends == "repeat", "profile_sha256": road.digest}
    return {"kind": road.kind, "speed_kmh": road.speed_kmh} | _canonical("roads", {
        "height": road.height, "length": road.length, "start": road.start})


def _non_default(values: dict, **defaults) -> dict:
    """``values`` without the keys added after schema version 1 that keep their default,
    so that a study written before them keeps its hash."""
    return {k: v for k, v in values.items() if k not in defaults or v != defaults[k]}


def _sensors_normalised(grade: SensorGrade) -> dict:
    """A sensor grade by the RMS of each sensor (however the file gave it), the
    bandwidth only when it is not the default."""
    noise = grade.noise
    travel, acc = noise.rms
    return _canonical("sensors", _non_default({
        "label": grade.label, "travel_noise": travel, "acc_noise": acc,
        "enabled": noise.enabled, "bandwidth_hz": noise.bandwidth_hz},
        bandwidth_hz=DEFAULT_NOISE.bandwidth_hz))


@dataclass(frozen=True)
class SimulationSpec:
    """How each scenario is simulated: cars, durations and step (s), start, seed, chunking."""

    samples: int
    duration: float = 10.0
    dt: float = 1e-3
    warmup: float = 0.0
    seed: int = 0
    chunk_size: int = 500
    start: str = "stationary"
    lift_off: bool = True

    def __post_init__(self):
        dt = check_time_step(self.dt)
        checked = {
            "samples": check_int("samples", self.samples, minimum=1),
            "duration": _whole_steps("duration", check_positive("duration", self.duration), dt),
            "dt": dt,
            "warmup": _whole_steps("warmup", check_nonnegative("warmup", self.warmup), dt),
            "seed": check_int("seed", self.seed),
            "chunk_size": check_int("chunk_size", self.chunk_size, minimum=1),
            "start": check_choice("start", self.start, STARTS),
            "lift_off": _setting("lift_off", self.lift_off),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)


@dataclass(frozen=True)
class OutputsSpec:
    """What a run reports: metrics (in :data:`~suspensim.signals.METRICS` order),
    summary percentiles, figures, and ISO 2631-1 comfort columns."""

    metrics: tuple[str, ...] = METRICS
    percentiles: tuple[float, ...] = (5.0, 50.0, 95.0)
    figures: bool = True
    comfort: bool = True

    def __post_init__(self):
        if not isinstance(self.metrics, (list, tuple)) or not self.metrics:
            raise SuspensionError(f"metrics must be a non-empty list of {', '.join(METRICS)}; "
                                  f"got {self.metrics!r}", argument="metrics")
        if not isinstance(self.percentiles, (list, tuple)):
            raise SuspensionError("percentiles must be a list of numbers in [0, 100]; "
                                  f"got {self.percentiles!r}", argument="percentiles")
        chosen = {check_choice(f"metrics[{i}]", m, METRICS) for i, m in enumerate(self.metrics)}
        percentiles = set()
        for i, p in enumerate(self.percentiles):
            name = f"percentiles[{i}]"
            if not 0.0 <= check_finite(name, p) <= 100.0:
                raise SuspensionError(f"{name} must be in [0, 100]; got {p!r}", argument=name)
            percentiles.add(float(p))
        object.__setattr__(self, "metrics", tuple(m for m in METRICS if m in chosen))
        object.__setattr__(self, "percentiles", tuple(sorted(percentiles)))
        _setting("figures", self.figures)
        _setting("comfort", self.comfort)


@dataclass(frozen=True)
class StudySpec:
    """A checked study file: every part a frozen core object, every default explicit.

    Build it with :func:`read_study` (a parsed file) or :func:`read_study_file`.
    """

    name: str
    description: str
    vehicle: QuarterCar | HalfCar | FullCar
    uncertainty: tuple[UncertaintyLevel, ...]
    controllers: tuple[ControllerSpec, ...]
    roads: tuple[RoadSpec, ...]
    sensors: tuple[SensorGrade, ...]
    simulation: SimulationSpec
    outputs: OutputsSpec
    dampers: tuple[DamperSpec, ...] = (ACTIVE,)
    bump_stops: BumpStops | None = None

    @functools.cached_property
    def normalised(self) -> dict:
        """The normalised study: plain values, the key spelling of schema version 1 as it
        was first written (``vehicles``, ``duration_s``, ``travel_std``, ...). The keys of
        issue 14 (``dampers``, ``bump_stops``, ``simulation.lift_off``) appear only when
        they differ from the defaults, so an older study keeps its hash."""
        normalised = {
            "schema_version": SCHEMA_VERSION,
            "name": self.name,
            "description": self.description,
            "vehicle": _vehicle_normalised(self.vehicle),
            "uncertainty": [u.normalised() for u in self.uncertainty],
            "controllers": [{"label": c.label, "name": c.name,
                             "settings": {k: list(v) for k, v in c.settings.items()}}
                            for c in self.controllers],
            "roads": [r.normalised() for r in self.roads],
            "sensors": [_sensors_normalised(s) for s in self.sensors],
            "simulation": _canonical("simulation", _non_default(
                dataclasses.asdict(self.simulation), start="stationary", lift_off=True)),
            "outputs": {"metrics": list(self.outputs.metrics),
                        "percentiles": list(self.outputs.percentiles),
                        "figures": self.outputs.figures, "comfort": self.outputs.comfort},
        }
        if self.dampers != (ACTIVE,):
            normalised["dampers"] = [d.normalised() for d in self.dampers]
        if self.bump_stops is not None:
            normalised["bump_stops"] = {k: v for k, v in self.bump_stops.describe().items()
                                        if v is not None}
        return normalised

    @property
    def hash(self) -> str:
        return study_hash(self.normalised)

    @property
    def model(self) -> str:
        """The vehicle's model: ``"quarter"``, ``"half"`` or ``"full"``."""
        return getattr(self.vehicle, "model", "quarter")

    @property
    def signals(self) -> tuple[str, ...]:
        """The signals that report the outputs' metrics on this study's car, in order:
        the metrics themselves on a quarter car, per corner and per body motion on a half
        or full car (:func:`~suspensim.signals.metric_signals`): the ``rms_<signal>``,
        ``peak_<signal>`` and ``exact_rms_<signal>`` columns of the results."""
        return metric_signals(self.outputs.metrics, self.model)

    @classmethod
    def from_normalised(cls, normalised: dict) -> StudySpec:
        """Read back a :attr:`normalised` study (a run's manifest), without warnings."""
        raw = dict(normalised)
        raw["controllers"] = [{"name": c["name"], "label": c["label"], **c["settings"]}
                              for c in normalised["controllers"]]
        raw["uncertainty"] = [{k: v for k, v in u.items() if v is not None}
                              for u in normalised["uncertainty"]]
        return _Reader(warn=False).study(raw)


@dataclass(frozen=True)
class _Table:
    """One table of the file: its key path and its values, keyed in the new spelling."""

    path: str
    values: dict

    def key(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def label(self, default: str) -> str:
        value = self.values.get("label", default)
        if not isinstance(value, str) or not value.strip():
            raise _fail(self.key("label"), f"must be a non-empty string; got {value!r}")
        return value

    def require(self, key: str, what: str):
        if key not in self.values:
            raise _fail(self.key(key), f"is required ({what})")
        return self.values[key]

    def given(self, *keys: str) -> dict:
        """The values given of ``keys`` (those left out take the core's defaults)."""
        return {k: self.values[k] for k in keys if k in self.values}


@dataclass(frozen=True)
class _Reader:
    """Reads a parsed study file; ``warn`` says whether old spellings warn."""

    warn: bool = True
    #: The folder a relative profile file is in (the study file's), None: the working one.
    base: Path | None = None
    #: A car that takes the place of the file's ``vehicle`` (``study run --vehicle``).
    car: QuarterCar | HalfCar | FullCar | None = None

    def table(self, path: str, raw, allowed: set[str], renamed: dict | None = None) -> _Table:
        if not isinstance(raw, dict):
            raise _fail(path, f"must be a table; got {raw!r}")
        values = dict(raw)
        for new, old in (renamed or {}).items():
            if old not in values:
                continue
            if new in values:
                raise _fail(f"{path}.{new}", f"give {new} or its old spelling {old}, not both")
            if self.warn:
                warn_renamed(old, new, path)
            values[new] = values.pop(old)
        unknown = sorted(set(values) - allowed)
        if unknown:
            where = f"{path}.{unknown[0]}" if path else unknown[0]
            raise _fail(where, f"unknown key; allowed: {', '.join(sorted(allowed))}")
        return _Table(path, values)

    def tables(self, path: str, raw, *, required: bool) -> list:
        if raw is None:
            if required:
                raise _fail(path, f"is required (an array of tables, [[{path}]])")
            return []
        if not isinstance(raw, list) or not all(isinstance(v, dict) for v in raw):
            raise _fail(path, f"must be an array of tables ([[{path}]]); got {raw!r}")
        if not raw:
            hint = (" (leave it out for Table 1's relative spread about the car)"
                    if path == "uncertainty" else "")
            raise _fail(path, f"must not be empty{hint}")
        return raw

    def study(self, raw: dict) -> StudySpec:
        top = self.table("", raw, _TOP)
        version = top.require("schema_version",
                              f"this suspensim reads version {SCHEMA_VERSION}")
        if isinstance(version, bool) or version != SCHEMA_VERSION:
            raise _fail("schema_version", f"must be {SCHEMA_VERSION} (the version this "
                        f"suspensim reads); got {version!r}")
        description = top.values.get("description", "")
        if not isinstance(description, str):
            raise _fail("description", f"must be a string; got {description!r}")
        vehicle = (self.car if self.car is not None
                   else self.vehicle(top.values.get("vehicle", {})))
        model = getattr(vehicle, "model", "quarter")
        simulation = self.simulation(top.values.get("simulation"))
        outputs = self.outputs(top.values.get("outputs", {}), simulation.dt, model)
        controllers = self.controllers(top.values.get("controllers"))
        dampers = self.dampers(top.values.get("dampers"))
        if model != "quarter":
            for key in ("dampers", "bump_stops"):
                if top.values.get(key) is not None:
                    raise _fail(key, f"a {model} car has no semi-active damper or bump stops "
                                "in a study yet (its suspension is linear); leave it out")
        if not any(d.damper is not None for d in dampers):
            for i, c in enumerate(controllers):
                if c.name in SEMI_ACTIVE_NAMES:
                    raise _fail(f"controllers[{i}].name",
                                f"{c.name} runs only on a semi-active damper; add a "
                                '[[dampers]] entry with kind = "semi-active"')
        return StudySpec(
            name=_string("name", top.values.get("name", "study")),
            description=description,
            vehicle=vehicle,
            uncertainty=self.uncertainty(top.values.get("uncertainty"), vehicle),
            controllers=controllers,
            roads=self.roads(top.values.get("roads"), simulation.dt, simulation.duration,
                             model),
            sensors=self.sensors(top.values.get("sensors")),
            simulation=simulation,
            outputs=outputs,
            dampers=dampers,
            bump_stops=self.bump_stops(top.values.get("bump_stops")),
        )

    def vehicle(self, raw) -> QuarterCar | HalfCar | FullCar:
        if isinstance(raw, str):
            return self.vehicle_file(raw)
        if not isinstance(raw, dict):
            raise _fail("vehicle", "must be a table ([vehicle]) or a vehicle file's name; "
                        f"got {raw!r}")
        model = raw.get("model", "quarter")
        if model not in MODELS:
            raise _fail("vehicle.model", f"must be one of {', '.join(MODELS)}; got {model!r}")
        cls = {"quarter": QuarterCar, "half": HalfCar, "full": FullCar}[model]
        fields = set(cls.__dataclass_fields__)
        table = self.table("vehicle", raw, fields | {"model"})
        values = {k: tuple(v) if isinstance(v, list) else v
                  for k, v in table.values.items() if k != "model"}
        with _at("vehicle", fields):
            if model == "quarter":
                return PAPER_VEHICLE.replace(**values)
            return cls(**values)

    def vehicle_file(self, name: str) -> QuarterCar | HalfCar | FullCar:
        """The car of ``vehicle = "FILE"``, relative to the study file. The normalised
        study holds the car's values, not the file's name: a moved file is the same car."""
        if not name.strip():
            raise _fail("vehicle", f"must be a vehicle file's name; got {name!r}")
        where = Path(name)
        if not where.is_absolute() and self.base is not None:
            where = self.base / where
        with _at("vehicle"):
            return load_vehicle(where)

    def uncertainty(self, raw, car) -> tuple[UncertaintyLevel, ...]:
        if getattr(car, "model", "quarter") != "quarter":
            return self.body_uncertainty(raw, car.model)
        if raw is None:
            # Table 1's relative spread about the study's car (Table 1 itself for the paper's)
            return (UncertaintyLevel("table1", DEFAULT_RANGES.about(car)),)
        levels = []
        for i, entry in enumerate(self.tables("uncertainty", raw, required=False)):
            table = self.table(f"uncertainty[{i}]", entry, _UNCERTAINTY)
            for key in ("ms_spread", "mu_spread"):
                if key in table.values:
                    raise _fail(table.key(key), "is a half or full car's relative spread; "
                                f"a quarter car takes {key[:2]} = [low, high] (kg) or "
                                f"{key[:2]}_percent")
            ranges = {}
            for mass in ("ms", "mu"):
                pct = f"{mass}_percent"
                if mass in table.values and pct in table.values:
                    raise _fail(table.key(pct), f"give {mass} or {pct}, not both")
                ranges[mass] = table.values.get(mass)
                if pct in table.values:
                    with _at(table.path, _UNCERTAINTY):
                        half = check_nonnegative(pct, table.values[pct]) / 100
                    centre = getattr(car, mass)
                    ranges[mass] = [centre * (1 - half), centre * (1 + half)]
            with _at(table.path, _UNCERTAINTY):
                levels.append(UncertaintyLevel(
                    table.label(f"u{i}"),
                    None if ranges["ms"] is None and ranges["mu"] is None
                    else ParameterRanges(**ranges).require_nominal(car)))
        return _unique("uncertainty", levels)

    def body_uncertainty(self, raw, model: str) -> tuple[UncertaintyLevel, ...]:
        """A half or full car's levels: relative spreads (``ms_percent`` or ``ms_spread``, a
        fraction), the sprung mass with the inertias, every unsprung mass together."""
        if raw is None:
            # Table 1's relative spread, as the quarter car's default
            return (UncertaintyLevel("table1", BodyMassRanges()),)
        levels = []
        for i, entry in enumerate(self.tables("uncertainty", raw, required=False)):
            table = self.table(f"uncertainty[{i}]", entry, _UNCERTAINTY)
            spreads = {}
            for mass in ("ms", "mu"):
                given = [k for k in (f"{mass}_percent", f"{mass}_spread") if k in table.values]
                if mass in table.values:
                    raise _fail(table.key(mass), f"a {model} car's mass uncertainty is "
                                f"relative: give {mass}_percent (+- percent of every "
                                f"{'sprung mass and inertia' if mass == 'ms' else 'wheel'}"
                                "), not a range in kg")
                if len(given) == 2:
                    raise _fail(table.key(given[1]), f"give {given[0]} or {given[1]}, not both")
                if given:
                    with _at(table.path, _UNCERTAINTY):
                        value = check_nonnegative(given[0], table.values[given[0]])
                    spreads[f"{mass}_spread"] = (value / 100 if given[0].endswith("percent")
                                                 else value)
            if not spreads:
                levels.append(UncertaintyLevel(table.label(f"u{i}"), None))
                continue
            try:
                # a mass given neither way stays nominal, as on a quarter car
                ranges = BodyMassRanges(**({"ms_spread": 0.0, "mu_spread": 0.0} | spreads))
            except SuspensionError as exc:
                mass = exc.argument.split("_")[0] if exc.argument else "ms"
                key = next(k for k in (f"{mass}_percent", f"{mass}_spread")
                           if k in table.values)
                raise _fail(table.key(key), f"must be below {100 if 'percent' in key else 1} "
                            f"(a share of the nominal mass); got {table.values[key]!r}"
                            ) from None
            levels.append(UncertaintyLevel(table.label(f"u{i}"), ranges))
        return _unique("uncertainty", levels)

    def controllers(self, raw) -> tuple[ControllerSpec, ...]:
        specs = []
        for i, entry in enumerate(self.tables("controllers", raw, required=True)):
            table = self.table(f"controllers[{i}]", entry, _CONTROLLER)
            name = table.require("name", "a registry name, e.g. fslqr")
            with _at(table.path, _CONTROLLER):
                specs.append(ControllerSpec(name, table.label(str(name)),
                                            **table.given("weights", "gains")))
        return _unique("controllers", specs)

    def dampers(self, raw) -> tuple[DamperSpec, ...]:
        if raw is None:
            return (ACTIVE,)
        specs = []
        for i, entry in enumerate(self.tables("dampers", raw, required=False)):
            table = self.table(f"dampers[{i}]", entry, _DAMPER)
            kind = table.values.get("kind", "semi-active")
            with _at(table.path, _DAMPER):
                check_choice("kind", kind, DAMPER_KINDS)
                if kind == "active":
                    extra = sorted(set(table.values) - {"label", "kind"})
                    if extra:
                        raise SuspensionError(f"{extra[0]} is a semi-active damper's; an "
                                              '"active" entry takes only label', argument=extra[0])
                    specs.append(DamperSpec(table.label("active")))
                    continue
                damper = SemiActiveDamper(**table.given("c_min", "c_max", "bandwidth_hz"))
            label = table.label(f"{damper.c_min:g}-{damper.c_max:g}")
            if label == PASSIVE_DAMPER.label:
                raise _fail(table.key("label"), f"{label!r} is the passive car's own damper; "
                            "choose another label")
            specs.append(DamperSpec(label, damper))
        return _unique("dampers", specs)

    def bump_stops(self, raw) -> BumpStops | None:
        if raw is None:
            return None
        table = self.table("bump_stops", raw, _BUMP_STOPS)
        with _at("bump_stops", _BUMP_STOPS):
            return BumpStops(**table.values)

    def roads(self, raw, dt: float, duration: float, model: str = "quarter"
              ) -> tuple[RoadSpec, ...]:
        specs = []
        for i, entry in enumerate(self.tables("roads", raw, required=True)):
            path = f"roads[{i}]"
            kind = entry.get("kind")
            if kind not in _KINDS:
                raise _fail(f"{path}.kind", f"must be one of {', '.join(_KINDS)}; got {kind!r}")
            if model != "quarter" and kind != "random":
                raise _fail(f"{path}.kind", f"a {model} car runs on random roads only in a "
                            f"study so far; got {kind!r}")
            allowed = _KINDS[kind]
            table = self.table(path, entry, allowed, RENAMED["roads"])
            tracks = None
            if "tracks" in table.values and model != "full":
                raise _fail(table.key("tracks"), "a full car's left and right tracks; a "
                            f"{model} car has one track")
            if model == "full":
                with _at(path, {"tracks"}):
                    tracks = check_tracks(table.values.get("tracks", "independent"))
            get = table.values.get
            source = None
            with _at(path, allowed):
                if kind == "random":
                    road = RandomRoad(**table.given("f0", "n0"))
                elif kind == "profile":
                    road, source = self.profile(table)
                else:
                    shape = Bump()
                    road = Bump(height=get("height", shape.height),
                                length=get("length", shape.length),
                                start=get("start", shape.start))
                timing = {k: _whole_steps(k, check(k, table.values[k]), dt)
                          for k, check in (("duration", check_positive),
                                           ("warmup", check_nonnegative))
                          if k in table.values}
            classes = () if kind != "random" else tuple(_each(
                _one_or_many(table, "road_class", "one or more ISO 8608 classes, A-H"),
                lambda c: dataclasses.replace(road, road_class=c).road_class))
            speeds = tuple(_each(
                _one_or_many(table, "speed_kmh", "a number or a list of numbers, km/h"),
                lambda v: dataclasses.replace(road, speed_kmh=v).speed_kmh))
            first = dataclasses.replace(road, speed_kmh=speeds[0],
                                        **({"road_class": classes[0]} if classes else {}))
            if kind == "profile":
                with _at(path, allowed):
                    for v in speeds:  # refused now, not after the scenarios before it ran
                        dataclasses.replace(road, speed_kmh=v).require_length(
                            timing.get("duration", duration))
            specs.append(RoadSpec(table.label(kind), first, speeds, classes, **timing,
                                  source=source, tracks=tracks))
        return tuple(specs)

    def profile(self, table: _Table) -> tuple[Profile, dict]:
        """A profile road of the study and what the normalised study says of its file."""
        get = table.values.get
        file = table.require("profile", "a CSV or OpenCRG profile file")
        if not isinstance(file, str) or not file.strip():
            raise _fail(table.key("profile"), f"must be a file name; got {file!r}")
        where = Path(file)
        if not where.is_absolute() and self.base is not None:
            where = self.base / where
        road = read_profile(where, track=get("track"), offset=get("offset"),
                            repeat=_setting("repeat", get("repeat", False)))
        expected = get("profile_sha256")
        if expected is not None and expected != road.digest:
            raise _fail(table.key("profile"), f"the heights of {str(where)!r} changed since "
                        "this study was normalised (its profile_sha256 differs)")
        source = {"profile": str(where.resolve())}
        source.update({k: get(k) for k in ("track", "offset") if get(k) is not None})
        return road, source

    def sensors(self, raw) -> tuple[SensorGrade, ...]:
        if raw is None:
            return (SensorGrade("default", DEFAULT_NOISE),)
        grades = []
        for i, entry in enumerate(self.tables("sensors", raw, required=True)):
            table = self.table(f"sensors[{i}]", entry, _SENSORS, RENAMED["sensors"])
            get = table.values.get
            with _at(table.path, _SENSORS):
                noise = SensorNoise.of(
                    travel_noise=get("travel_noise"), acc_noise=get("acc_noise"),
                    travel_density=get("travel_noise_density"),
                    acc_density=get("acc_noise_density"),
                    bandwidth_hz=get("bandwidth_hz", DEFAULT_NOISE.bandwidth_hz),
                    enabled=_setting("enabled", get("enabled", True)))
            grades.append(SensorGrade(table.label(f"s{i}"), noise))
        return _unique("sensors", grades)

    def simulation(self, raw) -> SimulationSpec:
        if raw is None:
            raise _fail("simulation", "is required (a table with at least samples = N)")
        table = self.table("simulation", raw, _SIMULATION, RENAMED["simulation"])
        table.require("samples", "sampled cars per scenario")
        with _at("simulation", _SIMULATION):
            return SimulationSpec(**table.values)

    def outputs(self, raw, dt: float, model: str = "quarter") -> OutputsSpec:
        table = self.table("outputs", raw, _OUTPUTS)
        values = dict(table.values)
        with _at("outputs", _OUTPUTS):
            outputs = OutputsSpec(**values)
        if outputs.comfort:
            try:
                wk_sections(dt)
            except SuspensionError as exc:
                raise _fail("outputs.comfort", f"needs a finer simulation.dt: {exc}; "
                            "or set it to false") from None
        return outputs


def _vehicle_normalised(car) -> dict:
    """A car's values as plain JSON (a quarter car's as before: no ``model`` key)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in car.to_dict().items()}


def _string(path: str, value) -> str:
    if not isinstance(value, str) or not value.strip():
        raise _fail(path, f"must be a non-empty string; got {value!r}")
    return value


def _one_or_many(table: _Table, key: str, what: str) -> list[tuple[str, object]]:
    """A value that may be a list, as (key path, value) pairs."""
    value = table.require(key, what)
    if not isinstance(value, list):
        return [(table.key(key), value)]
    if not value:
        raise _fail(table.key(key), f"must not be empty ({what})")
    return [(f"{table.key(key)}[{j}]", v) for j, v in enumerate(value)]


def _each(pairs: list[tuple[str, object]], check) -> list:
    """``check(value)`` of each pair, a core error prefixed with the pair's key path."""
    out = []
    for where, value in pairs:
        with _at(where):
            out.append(check(value))
    return out


def _unique(path: str, entries: list) -> tuple:
    seen = set()
    for i, entry in enumerate(entries):
        if entry.label in seen:
            raise _fail(f"{path}[{i}].label", f"must be unique; got {entry.label!r} twice")
        seen.add(entry.label)
    return tuple(entries)


def read_study(raw: dict, *, base: str | Path | None = None, vehicle=None) -> StudySpec:
    """Check a parsed study file and build its parts; old key spellings warn.

    ``base`` is the folder that relative profile and vehicle files are in (the study
    file's). ``vehicle`` (a ``QuarterCar``, ``HalfCar`` or ``FullCar``) takes the place of
    the file's ``vehicle``: the study is then the one of that car (its hash too).

    Raises
    ------
    SuspensionError
        The first problem found, as ``key.path: the core's message``.

    Examples
    --------
    >>> read_study({"schema_version": 1, "controllers": [{"name": "passive"}],
    ...             "roads": [{"kind": "random", "road_class": "C", "speed_kmh": -20}],
    ...             "simulation": {"samples": 10}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    suspensim._checks.SuspensionError: roads[0].speed_kmh: speed_kmh must be within [0.1, 500] ...
    """
    if vehicle is not None and not isinstance(vehicle, (QuarterCar, HalfCar, FullCar)):
        raise SuspensionError("vehicle must be a QuarterCar, HalfCar or FullCar; got "
                              f"{vehicle!r}", argument="vehicle")
    return _Reader(base=None if base is None else Path(base), car=vehicle).study(raw)


def normalise_study(raw: dict) -> dict:
    """The normalised study of a parsed file: plain values, every default explicit.

    Two files that mean the same study, in either spelling of the keys, normalise alike.
    """
    return read_study(raw).normalised


def study_hash(normalised: dict) -> str:
    """SHA-256 of a normalised study's canonical JSON: equal for equal studies."""
    text = json.dumps(normalised, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def read_study_file(path: str | Path, *, vehicle=None) -> StudySpec:
    """Read and check a study file (TOML); ``vehicle``: a car in place of the file's
    (:func:`read_study`).

    Raises
    ------
    SuspensionError
        A missing file, bad TOML, or a bad value (``FILE: key.path: ...``).
    """
    path = Path(path)
    raw = read_toml(path, "study file")
    try:
        return read_study(raw, base=path.parent, vehicle=vehicle)
    except SuspensionError as exc:
        raise SuspensionError(f"{path.name}: {exc}", argument=exc.argument) from None
