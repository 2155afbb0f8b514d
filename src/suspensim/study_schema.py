"""The study file (TOML, schema version 1): validated on load, every error with its key path."""

from __future__ import annotations

import copy
import hashlib
import inspect
import json
import math
import tomllib
from pathlib import Path

from ._checks import SuspensionError
from .controllers import registry
from .comfort import WK_MAX_DT
from .signals import METRICS
from .roads import ROAD_CLASSES
from .sensors import DEFAULT_NOISE
from .vehicle import PAPER_RANGES, PAPER_VEHICLE, QuarterCar

__all__ = ["SCHEMA_VERSION", "load_study_toml", "normalise_study", "study_hash"]

#: The version of the study-file format this module reads.
SCHEMA_VERSION = 1

_TOP = {"schema_version", "name", "description", "vehicle", "uncertainty", "controllers",
        "roads", "sensors", "simulation", "outputs"}
_VEHICLE = tuple(f for f in QuarterCar.__dataclass_fields__)
_UNCERTAINTY = {"label", "ms", "mu", "ms_percent", "mu_percent"}
_RANDOM = {"kind", "label", "road_class", "speed_kmh", "f0", "n0", "duration_s", "warmup_s"}
_BUMP = {"kind", "label", "speed_kmh", "height_m", "length_m", "start_s", "duration_s",
         "warmup_s"}
_SENSORS = {"label", "travel_std", "acc_std", "enabled"}
_SIMULATION = {"vehicles", "duration_s", "dt_s", "warmup_s", "seed", "chunk_size"}
_OUTPUTS = {"metrics", "percentiles", "figures", "comfort"}


def _fail(path: str, message: str, value=None, *, show_value: bool = True):
    got = f", got {value!r}" if show_value else ""
    raise SuspensionError(f"{path}: {message}{got}")


def _table(path: str, value, allowed: set[str]) -> dict:
    if not isinstance(value, dict):
        _fail(path, "must be a table", value)
    unknown = sorted(set(value) - allowed)
    if unknown:
        sep = "." if path else ""
        _fail(f"{path}{sep}{unknown[0]}", f"unknown key; allowed: {', '.join(sorted(allowed))}",
              show_value=False)
    return value


def _number(path: str, value, *, low: float | None = None, strict: bool = False,
            high: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(path, "must be a number", value)
    if not math.isfinite(value):
        _fail(path, "must be finite", value)
    if low is not None and (value <= low if strict else value < low):
        _fail(path, f"must be {'>' if strict else '>='} {low:g}", value)
    if high is not None and value > high:
        _fail(path, f"must be <= {high:g}", value)
    return float(value)


def _integer(path: str, value, *, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(path, "must be an integer", value)
    if value < low:
        _fail(path, f"must be >= {low}", value)
    return int(value)


def _string(path: str, value) -> str:
    if not isinstance(value, str) or not value.strip():
        _fail(path, "must be a non-empty string", value)
    return value


def _list_of_tables(path: str, value, *, required: bool) -> list:
    if value is None:
        if required:
            _fail(path, "is required (an array of tables, [[" + path + "]])", show_value=False)
        return []
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        _fail(path, "must be an array of tables ([[" + path + "]])", value)
    if required and not value:
        _fail(path, "must not be empty", value)
    return value


def _one_or_many(path: str, value, convert) -> list:
    """A scalar or a non-empty list of them, as a list of converted values."""
    if isinstance(value, list):
        if not value:
            _fail(path, "must not be empty", value)
        return [convert(f"{path}[{i}]", v) for i, v in enumerate(value)]
    return [convert(path, value)]


def _unique_labels(path: str, entries: list[dict]) -> None:
    seen = set()
    for i, entry in enumerate(entries):
        if entry["label"] in seen:
            _fail(f"{path}[{i}].label", "must be unique", entry["label"])
        seen.add(entry["label"])


def _vehicle(raw) -> dict:
    table = _table("vehicle", raw if raw is not None else {}, set(_VEHICLE))
    values = PAPER_VEHICLE.to_dict()
    for key, value in table.items():
        # tyre damping may be zero; every other parameter must be positive
        values[key] = _number(f"vehicle.{key}", value, low=0.0, strict=key != "ct")
    return values


def _mass_range(path: str, value) -> list[float]:
    if not isinstance(value, list) or len(value) != 2:
        _fail(path, "must be [low, high] in kg", value)
    low = _number(f"{path}[0]", value[0], low=0.0, strict=True)
    high = _number(f"{path}[1]", value[1], low=0.0, strict=True)
    if low > high:
        _fail(path, "must have low <= high", value)
    return [low, high]


def _uncertainty(raw, nominal: dict) -> list[dict]:
    entries = _list_of_tables("uncertainty", raw, required=False)
    if raw is None:
        return [{"label": "table1", "ms": list(PAPER_RANGES.ms), "mu": list(PAPER_RANGES.mu)}]
    if not entries:
        _fail("uncertainty", "must not be empty (leave it out for Table 1's ranges)", raw)
    out = []
    for i, entry in enumerate(entries):
        path = f"uncertainty[{i}]"
        _table(path, entry, _UNCERTAINTY)
        norm = {"label": _string(f"{path}.label", entry.get("label", f"u{i}"))}
        for mass in ("ms", "mu"):
            if mass in entry and f"{mass}_percent" in entry:
                _fail(f"{path}.{mass}_percent", f"give {mass} or {mass}_percent, not both",
                      entry[f"{mass}_percent"])
            if mass in entry:
                norm[mass] = _mass_range(f"{path}.{mass}", entry[mass])
            elif f"{mass}_percent" in entry:
                pct = _number(f"{path}.{mass}_percent", entry[f"{mass}_percent"], low=0.0,
                              high=99.0)
                centre = nominal[mass]
                norm[mass] = [centre * (1 - pct / 100), centre * (1 + pct / 100)]
            else:
                norm[mass] = None  # this mass stays at its nominal value
        out.append(norm)
    _unique_labels("uncertainty", out)
    return out


def _controller_settings() -> set[str]:
    """Settings that ``make_controller`` takes, read from it so new ones are accepted."""
    params = inspect.signature(registry.make_controller).parameters
    return {p for p in params if p not in ("name", "car")}


def _controllers(raw, car: QuarterCar) -> list[dict]:
    entries = _list_of_tables("controllers", raw, required=True)
    settings = _controller_settings()
    names = tuple(registry.CONTROLLER_NAMES)
    out = []
    for i, entry in enumerate(entries):
        path = f"controllers[{i}]"
        _table(path, entry, {"name", "label"} | settings)
        if "name" not in entry:
            _fail(f"{path}.name", f"is required; one of {', '.join(names)}", show_value=False)
        name = entry["name"]
        if name not in names:
            _fail(f"{path}.name", f"must be one of {', '.join(names)}", name)
        opts = {}
        for key in sorted(settings & set(entry)):
            value = entry[key]
            if isinstance(value, list):
                value = [_number(f"{path}.{key}[{j}]", v) for j, v in enumerate(value)]
            opts[key] = value
        try:
            registry.make_controller(name, car, **opts)
        except SuspensionError as exc:
            _fail(path, str(exc), show_value=False)
        out.append({"label": _string(f"{path}.label", entry.get("label", name)), "name": name,
                    "settings": opts})
    _unique_labels("controllers", out)
    return out


def _road_class(path: str, value) -> str:
    if value not in ROAD_CLASSES:
        _fail(path, f"must be one of {', '.join(ROAD_CLASSES)}", value)
    return value


def _speed(path: str, value) -> float:
    return _number(path, value, low=0.0, strict=True)


def _roads(raw) -> list[dict]:
    entries = _list_of_tables("roads", raw, required=True)
    out = []
    for i, entry in enumerate(entries):
        path = f"roads[{i}]"
        if not isinstance(entry, dict) or "kind" not in entry:
            _fail(f"{path}.kind", "is required; one of random, bump", show_value=False)
        kind = entry["kind"]
        if kind not in ("random", "bump"):
            _fail(f"{path}.kind", "must be one of random, bump", kind)
        _table(path, entry, _RANDOM if kind == "random" else _BUMP)
        norm = {"kind": kind, "label": _string(f"{path}.label", entry.get("label", kind))}
        if "speed_kmh" not in entry:
            _fail(f"{path}.speed_kmh", "is required (a number or a list of numbers, km/h)",
                  show_value=False)
        norm["speed_kmh"] = _one_or_many(f"{path}.speed_kmh", entry["speed_kmh"], _speed)
        if kind == "random":
            if "road_class" not in entry:
                _fail(f"{path}.road_class", f"is required; one or more of "
                      f"{', '.join(ROAD_CLASSES)}", show_value=False)
            norm["road_class"] = _one_or_many(f"{path}.road_class", entry["road_class"],
                                              _road_class)
            norm["f0"] = _number(f"{path}.f0", entry.get("f0", 0.0628), low=0.0, strict=True)
            norm["n0"] = _number(f"{path}.n0", entry.get("n0", 0.1), low=0.0, strict=True)
        else:
            norm["height_m"] = _number(f"{path}.height_m", entry.get("height_m", 0.05))
            norm["length_m"] = _number(f"{path}.length_m", entry.get("length_m", 6.0),
                                       low=0.0, strict=True)
            norm["start_s"] = _number(f"{path}.start_s", entry.get("start_s", 0.0), low=0.0)
        for key, low, strict in (("duration_s", 0.0, True), ("warmup_s", 0.0, False)):
            if key in entry:
                norm[key] = _number(f"{path}.{key}", entry[key], low=low, strict=strict)
        out.append(norm)
    return out


def _sensors(raw) -> list[dict]:
    if raw is None:
        return [{"label": "default", "travel_std": DEFAULT_NOISE.travel_std,
                 "acc_std": DEFAULT_NOISE.acc_std, "enabled": True}]
    entries = _list_of_tables("sensors", raw, required=True)
    out = []
    for i, entry in enumerate(entries):
        path = f"sensors[{i}]"
        _table(path, entry, _SENSORS)
        enabled = entry.get("enabled", True)
        if not isinstance(enabled, bool):
            _fail(f"{path}.enabled", "must be true or false", enabled)
        out.append({
            "label": _string(f"{path}.label", entry.get("label", f"s{i}")),
            "travel_std": _number(f"{path}.travel_std",
                                  entry.get("travel_std", DEFAULT_NOISE.travel_std), low=0.0),
            "acc_std": _number(f"{path}.acc_std", entry.get("acc_std", DEFAULT_NOISE.acc_std),
                               low=0.0),
            "enabled": enabled,
        })
    _unique_labels("sensors", out)
    return out


def _whole_steps(path: str, value: float, dt: float) -> None:
    steps = round(value / dt)
    if abs(steps * dt - value) > 1e-9 * max(value, 1.0):
        _fail(path, f"must be a whole number of time steps dt_s = {dt:g}", value)


def _simulation(raw) -> dict:
    if raw is None:
        _fail("simulation", "is required (a table with at least vehicles = N)", show_value=False)
    table = _table("simulation", raw, _SIMULATION)
    if "vehicles" not in table:
        _fail("simulation.vehicles", "is required (sampled cars per scenario)",
              show_value=False)
    dt = _number("simulation.dt_s", table.get("dt_s", 1e-3), low=0.0, strict=True)
    sim = {
        "vehicles": _integer("simulation.vehicles", table["vehicles"], low=1),
        "duration_s": _number("simulation.duration_s", table.get("duration_s", 10.0), low=0.0,
                              strict=True),
        "dt_s": dt,
        "warmup_s": _number("simulation.warmup_s", table.get("warmup_s", 0.0), low=0.0),
        "seed": _integer("simulation.seed", table.get("seed", 0), low=0),
        "chunk_size": _integer("simulation.chunk_size", table.get("chunk_size", 500), low=1),
    }
    _whole_steps("simulation.duration_s", sim["duration_s"], dt)
    _whole_steps("simulation.warmup_s", sim["warmup_s"], dt)
    return sim


def _outputs(raw) -> dict:
    table = _table("outputs", raw if raw is not None else {}, _OUTPUTS)
    metrics = table.get("metrics", list(METRICS))
    if not isinstance(metrics, list) or not metrics:
        _fail("outputs.metrics", f"must be a non-empty list of {', '.join(METRICS)}", metrics)
    for i, m in enumerate(metrics):
        if m not in METRICS:
            _fail(f"outputs.metrics[{i}]", f"must be one of {', '.join(METRICS)}", m)
    percentiles = table.get("percentiles", [5.0, 50.0, 95.0])
    if not isinstance(percentiles, list):
        _fail("outputs.percentiles", "must be a list of numbers in [0, 100]", percentiles)
    percentiles = [_number(f"outputs.percentiles[{i}]", p, low=0.0, high=100.0)
                   for i, p in enumerate(percentiles)]
    figures = table.get("figures", True)
    if not isinstance(figures, bool):
        _fail("outputs.figures", "must be true or false", figures)
    comfort = table.get("comfort", True)
    if not isinstance(comfort, bool):
        _fail("outputs.comfort", "must be true or false", comfort)
    return {"metrics": [m for m in METRICS if m in metrics],
            "percentiles": sorted(set(percentiles)), "figures": figures, "comfort": comfort}


def normalise_study(raw: dict) -> dict:
    """Check a parsed study file and fill in every default.

    Parameters
    ----------
    raw : dict
        The parsed TOML document.

    Returns
    -------
    dict
        The normalised study: the same keys, every default explicit, scalars that may be
        lists turned into lists. Two files that mean the same study normalise alike.

    Raises
    ------
    SuspensionError
        The first problem found, as ``key.path: what is allowed, got value``.

    Examples
    --------
    >>> normalise_study({"schema_version": 1, "controllers": [{"name": "passive"}],
    ...                  "roads": [{"kind": "random", "road_class": "C", "speed_kmh": -20}],
    ...                  "simulation": {"vehicles": 10}})
    Traceback (most recent call last):
    ...
    suspensim._checks.SuspensionError: roads[0].speed_kmh: must be > 0, got -20
    """
    raw = copy.deepcopy(raw)
    _table("", raw, _TOP)
    if "schema_version" not in raw:
        _fail("schema_version", f"is required; this suspensim reads version {SCHEMA_VERSION}",
              show_value=False)
    version = raw["schema_version"]
    if isinstance(version, bool) or version != SCHEMA_VERSION:
        _fail("schema_version", f"must be {SCHEMA_VERSION} (the version this suspensim reads)",
              version)
    vehicle = _vehicle(raw.get("vehicle"))
    car = QuarterCar(**vehicle)
    study = {
        "schema_version": SCHEMA_VERSION,
        "name": _string("name", raw.get("name", "study")),
        "description": raw.get("description", ""),
        "vehicle": vehicle,
        "uncertainty": _uncertainty(raw.get("uncertainty"), vehicle),
        "controllers": _controllers(raw.get("controllers"), car),
        "roads": _roads(raw.get("roads")),
        "sensors": _sensors(raw.get("sensors")),
        "simulation": _simulation(raw.get("simulation")),
        "outputs": _outputs(raw.get("outputs")),
    }
    if not isinstance(study["description"], str):
        _fail("description", "must be a string", study["description"])
    dt = study["simulation"]["dt_s"]
    if study["outputs"]["comfort"] and dt > WK_MAX_DT:
        _fail("outputs.comfort", f"needs simulation.dt_s <= {WK_MAX_DT:g} to resolve the Wk "
              f"band (100 Hz; dt_s is {dt:g}); set it to false", show_value=False)
    for i, road in enumerate(study["roads"]):
        for key in ("duration_s", "warmup_s"):
            if key in road:
                _whole_steps(f"roads[{i}].{key}", road[key], dt)
    return study


def study_hash(study: dict) -> str:
    """SHA-256 of the normalised study's canonical JSON: equal for equal studies."""
    text = json.dumps(study, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def load_study_toml(path: str | Path) -> dict:
    """Read, check and normalise a study file.

    Raises
    ------
    SuspensionError
        A missing file, bad TOML, or a bad value (message ``FILE: key.path: ...``).
    """
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SuspensionError(f"study file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise SuspensionError(f"study file {str(path)!r} is a directory") from None
    except tomllib.TOMLDecodeError as exc:
        raise SuspensionError(f"study file {str(path)!r} is not valid TOML: {exc}") from None
    try:
        return normalise_study(raw)
    except SuspensionError as exc:
        raise SuspensionError(f"{path.name}: {exc}") from None
