"""Studies: every scenario of a study file x many sampled cars, in-process or on Dask, resumable."""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import __version__
from ._blas import one_blas_thread
from ._checks import SuspensionError, check_int
from .controllers import registry
from .roads import Bump, RandomRoad
from .sensors import SensorNoise
from .simulation import simulate
from .study_schema import SCHEMA_VERSION, load_study_toml, normalise_study, study_hash
from .vehicle import ParameterRanges, QuarterCar

__all__ = [
    "Study",
    "Scenario",
    "Chunk",
    "StudyRun",
    "load_study",
    "run_chunk",
    "run_study",
    "read_results",
    "summarise",
    "study_status",
    "dask_client",
    "SCENARIO_COLUMNS",
]

#: Columns that describe a scenario in the results table (one value per scenario).
SCENARIO_COLUMNS = ("scenario", "controller", "controller_name", "road", "road_kind",
                    "road_class", "speed_kmh", "sensors", "travel_std", "acc_std",
                    "noise", "uncertainty", "seed")

_MANIFEST = "manifest.json"
_CHUNKS = "chunks"
_FORMAT = "suspensim-study-run"


def _need_pyarrow():
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("studies write Parquet, which needs pyarrow: "
                          "pip install 'suspensim[data]'") from None
    return pyarrow, pyarrow.parquet


def _need_pandas():
    try:
        import pandas
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("study tables need pandas: pip install 'suspensim[data]'") from None
    return pandas


def _road_seed(study_seed: int, road: dict) -> int:
    """The seed shared by every scenario on one road (kind, class, speed, parameters).

    A spawned child of ``SeedSequence(study_seed)`` whose spawn key is a digest of the
    road's content, so a road gets the same cars, profiles and noise whatever else the
    study holds, and different roads or speeds get independent streams. Controllers,
    sensor grades and uncertainty levels on that road share the streams (common random
    numbers), so their differences are not blurred by sampling different cars.
    """
    text = json.dumps(road, sort_keys=True, separators=(",", ":"))
    key = int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little")
    child = np.random.SeedSequence(study_seed, spawn_key=(key,))
    # 63 bits, so that the seed fits the int64 column of the results table
    return int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class Scenario:
    """One combination: a controller on one road, speed, sensor grade and uncertainty.

    Attributes
    ----------
    index : int
        Position in the study's scenario list (the ``scenario`` column).
    controller : str
        The controller's label; ``controller_name`` is its registry name and
        ``controller_settings`` what it was built with.
    road : dict
        The normalised road entry, with one ``road_class`` (random roads) and one
        ``speed_kmh``.
    sensors, uncertainty : dict
        The normalised sensor and uncertainty entries.
    seed : int
        The road's seed: car ``i`` of this scenario uses the streams
        ``SeedSequence(seed, spawn_key=(i, j))`` of :func:`~suspensim.sampling.vehicle_streams`.
    duration_s, warmup_s : float
        Recorded and warm-up time of this scenario.
    """

    index: int
    controller: str
    controller_name: str
    controller_settings: tuple
    road: tuple
    sensors: tuple
    uncertainty: tuple
    seed: int
    duration_s: float
    warmup_s: float

    def columns(self) -> dict:
        """This scenario's values of :data:`SCENARIO_COLUMNS`."""
        road, sensors = dict(self.road), dict(self.sensors)
        return {
            "scenario": self.index, "controller": self.controller,
            "controller_name": self.controller_name, "road": road["label"],
            "road_kind": road["kind"], "road_class": road.get("road_class", ""),
            "speed_kmh": road["speed_kmh"], "sensors": sensors["label"],
            "travel_std": sensors["travel_std"], "acc_std": sensors["acc_std"],
            "noise": sensors["enabled"], "uncertainty": dict(self.uncertainty)["label"],
            "seed": self.seed,
        }

    def build_road(self):
        road = dict(self.road)
        if road["kind"] == "random":
            return RandomRoad(road["road_class"], road["speed_kmh"], f0=road["f0"],
                              n0=road["n0"])
        return Bump(height_m=road["height_m"], length_m=road["length_m"],
                    speed_kmh=road["speed_kmh"], start_s=road["start_s"])

    def build_noise(self) -> SensorNoise:
        s = dict(self.sensors)
        return SensorNoise(s["travel_std"], s["acc_std"], enabled=s["enabled"])

    def build_ranges(self) -> ParameterRanges | None:
        u = dict(self.uncertainty)
        if u["ms"] is None and u["mu"] is None:
            return None
        return ParameterRanges(ms=None if u["ms"] is None else tuple(u["ms"]),
                               mu=None if u["mu"] is None else tuple(u["mu"]))


def _frozen(d: dict) -> tuple:
    return tuple((k, tuple(v) if isinstance(v, list) else v) for k, v in d.items())


@dataclass(frozen=True)
class Chunk:
    """Cars ``[first_vehicle, first_vehicle + vehicles)`` of one scenario: a unit of work.

    Everything a worker needs travels with it, so it runs the same anywhere.
    """

    scenario: Scenario
    first_vehicle: int
    vehicles: int
    car: tuple
    dt_s: float
    metrics: tuple
    comfort: bool = False

    @property
    def name(self) -> str:
        return f"s{self.scenario.index:05d}-v{self.first_vehicle:09d}"


@dataclass(frozen=True, eq=False)
class Study:
    """A checked, normalised study file.

    Build it with :func:`load_study` (a TOML file) or :meth:`from_dict` (a parsed one).

    Attributes
    ----------
    spec : dict
        The normalised study (see :func:`~suspensim.study_schema.normalise_study`).
    """

    spec: dict
    _scenarios: list = field(init=False, repr=False)

    def __post_init__(self):
        if not isinstance(self.spec, dict) or self.spec.get("schema_version") != SCHEMA_VERSION:
            raise SuspensionError("Study needs a normalised study of schema version "
                                  f"{SCHEMA_VERSION}; build it with load_study or "
                                  "Study.from_dict")
        object.__setattr__(self, "_scenarios", self._expand())

    @classmethod
    def from_dict(cls, raw: dict) -> Study:
        """Check and normalise a parsed study file (see the schema in docs/studies.md)."""
        return cls(normalise_study(raw))

    @property
    def hash(self) -> str:
        return study_hash(self.spec)

    @property
    def name(self) -> str:
        return self.spec["name"]

    @property
    def car(self) -> QuarterCar:
        return QuarterCar(**self.spec["vehicle"])

    @property
    def vehicles(self) -> int:
        """Sampled cars per scenario."""
        return self.spec["simulation"]["vehicles"]

    @property
    def scenarios(self) -> list[Scenario]:
        return list(self._scenarios)

    @property
    def total_vehicles(self) -> int:
        return self.vehicles * len(self._scenarios)

    def _expand(self) -> list[Scenario]:
        spec, sim = self.spec, self.spec["simulation"]
        out = []
        for road in spec["roads"]:
            classes = road.get("road_class", [None])
            base = {k: v for k, v in road.items()
                    if k not in ("road_class", "speed_kmh", "duration_s", "warmup_s")}
            for road_class in classes:
                for speed in road["speed_kmh"]:
                    one = dict(base, speed_kmh=speed)
                    if road_class is not None:
                        one["road_class"] = road_class
                    seed = _road_seed(
                        sim["seed"], {k: v for k, v in one.items() if k != "label"})
                    for sensors in spec["sensors"]:
                        for unc in spec["uncertainty"]:
                            for ctrl in spec["controllers"]:
                                out.append(Scenario(
                                    index=len(out), controller=ctrl["label"],
                                    controller_name=ctrl["name"],
                                    controller_settings=_frozen(ctrl["settings"]),
                                    road=_frozen(one), sensors=_frozen(sensors),
                                    uncertainty=_frozen(unc), seed=seed,
                                    duration_s=road.get("duration_s", sim["duration_s"]),
                                    warmup_s=road.get("warmup_s", sim["warmup_s"]),
                                ))
        return out

    def chunks(self) -> list[Chunk]:
        """The work, scenario by scenario, in blocks of ``simulation.chunk_size`` cars."""
        size = self.spec["simulation"]["chunk_size"]
        car = tuple(self.spec["vehicle"].items())
        metrics = tuple(self.spec["outputs"]["metrics"])
        return [Chunk(sc, lo, min(size, self.vehicles - lo), car,
                      self.spec["simulation"]["dt_s"], metrics,
                      self.spec["outputs"]["comfort"])
                for sc in self._scenarios for lo in range(0, self.vehicles, size)]


def load_study(path: str | Path) -> Study:
    """Read and check a study file (TOML).

    Raises
    ------
    SuspensionError
        ``FILE: key.path: what is allowed, got value`` for the first problem found.
    """
    return Study(load_study_toml(path))


@functools.lru_cache(maxsize=64)
def _controller(name: str, settings: tuple, car: tuple):
    """Designs are cached per process: every chunk of a scenario reuses one."""
    opts = {k: list(v) if isinstance(v, tuple) else v for k, v in settings}
    return registry.make_controller(name, QuarterCar(**dict(car)), **opts)


def run_chunk(chunk: Chunk) -> dict[str, np.ndarray]:
    """Simulate one chunk and return its columns of the results table.

    A pure function of ``chunk``: the cars are ``vehicle_streams(seed, i)`` for the
    chunk's indices ``i``, so it gives the same numbers on any process or machine.
    A car whose closed loop is unstable is kept, with status ``"unstable"``.
    """
    sc = chunk.scenario
    car = QuarterCar(**dict(chunk.car))
    with one_blas_thread():
        controller = _controller(sc.controller_name, sc.controller_settings, chunk.car)
        result = simulate(
            controller, sc.build_road(), car=car, duration=sc.duration_s, dt=chunk.dt_s,
            samples=chunk.vehicles, seed=sc.seed, noise=sc.build_noise(),
            ranges=sc.build_ranges(), warmup=sc.warmup_s, record="stats",
            allow_unstable=True, first_vehicle=chunk.first_vehicle,
            chunk_size=chunk.vehicles, comfort=chunk.comfort,
        )
    status = np.where(result.spectral_radius >= 1.0, "unstable", result.status)
    n = chunk.vehicles
    cols = {
        "scenario": np.full(n, sc.index, dtype=np.int64),
        "vehicle": np.arange(chunk.first_vehicle, chunk.first_vehicle + n, dtype=np.int64),
        "ms": result.ms,
        "mu": result.mu,
        "status": status.astype(str),
        "spectral_radius": result.spectral_radius,
        # travel inside z_max and the tyre on the road, over the whole record
        "within_limits": (result.peak["swsc"] < 1.0) & (result.peak["dtlc"] < 1.0),
    }
    for m in chunk.metrics:
        cols[f"rms_{m}"] = result.rms[m]
    for m in chunk.metrics:
        cols[f"peak_{m}"] = result.peak[m]
    if chunk.comfort:
        # ISO 2631-1: Wk-weighted RMS, m/s^2, and vibration dose value, m/s^1.75
        cols["aw"] = result.rms["acc_weighted"]
        cols["vdv"] = result.vdv
    return cols


def _run_chunk_on_worker(chunk: Chunk) -> dict[str, np.ndarray]:
    """:func:`run_chunk` on one compiled-kernel thread: a Dask worker is one core's share.

    The simulator's kernel is parallel over cars; a cluster already runs one worker per
    core, so more threads per worker would only oversubscribe the cores. The numbers are
    the same on any number of threads (each car is computed alone).
    """
    import numba

    numba.set_num_threads(1)  # per calling thread: only this worker thread is affected
    return run_chunk(chunk)


def _atomic_write(path: Path, write: Callable[[str], None]) -> None:
    """Write through ``write(tmp)`` to a temporary file in the same directory, then rename.

    A reader (or a resumed run) sees the whole file or none of it.
    """
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _write_text(path: Path, text: str) -> None:
    def write(tmp):
        Path(tmp).write_text(text)
    _atomic_write(path, write)


def _write_chunk(out: Path, chunk: Chunk, cols: dict) -> None:
    pa, pq = _need_pyarrow()
    table = pa.table(cols)
    _atomic_write(out / _CHUNKS / f"{chunk.name}.parquet",
                  lambda tmp: pq.write_table(table, tmp))


def _manifest(study: Study) -> dict:
    return {"format": _FORMAT, "schema_version": SCHEMA_VERSION, "study_hash": study.hash,
            "suspensim_version": __version__, "scenarios": len(study.scenarios),
            "vehicles_per_scenario": study.vehicles, "chunks": len(study.chunks()),
            "study": study.spec}


def _read_manifest(out: Path) -> dict | None:
    path = out / _MANIFEST
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SuspensionError(f"{path}: not a study manifest ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != _FORMAT:
        raise SuspensionError(f"{path}: not a suspensim study manifest")
    return manifest


def _prepare(study: Study, out: Path, resume: bool) -> None:
    manifest = _read_manifest(out)
    if manifest is not None:
        if manifest.get("study_hash") != study.hash:
            raise SuspensionError(
                f"{out} holds a run of a different study (the study file changed since); "
                "use a new --out directory"
            )
        if not resume:
            raise SuspensionError(f"{out} already holds a run of this study; pass --resume "
                                  "to finish it, or use a new --out directory")
        return
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise SuspensionError(f"{out} exists and is not an empty directory; "
                              "use a new --out directory")
    (out / _CHUNKS).mkdir(parents=True, exist_ok=True)
    _write_text(out / _MANIFEST, json.dumps(_manifest(study), indent=2, sort_keys=True))


def _done(out: Path) -> set[str]:
    folder = out / _CHUNKS
    for stale in folder.glob(".*.tmp"):
        # left by a run killed while writing; its chunk is not on disk, so it is redone
        with contextlib.suppress(OSError):
            stale.unlink()
    return {p.stem for p in folder.glob("*.parquet")}


@contextlib.contextmanager
def dask_client(*, workers: int | None = None, scheduler: str | None = None) -> Iterator:
    """A Dask client: a local cluster of ``workers`` processes, or the one at ``scheduler``.

    Imports Dask only when called. The local cluster binds 127.0.0.1, one thread per
    worker (the simulator is single-threaded), and is shut down on exit.
    """
    if (workers is None) == (scheduler is None):
        raise SuspensionError("give exactly one of workers (a local cluster) or scheduler "
                              "(an existing one)")
    try:
        from distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("running a study on Dask needs distributed: "
                          "pip install 'suspensim[dask]'") from None
    if workers is not None:
        workers = check_int("workers", workers, minimum=1)
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          host="127.0.0.1", dashboard_address=None) as cluster, \
                Client(cluster) as client:
            yield client
    else:
        with Client(scheduler, timeout="30s") as client:
            yield client


@dataclass(frozen=True)
class StudyRun:
    """What :func:`run_study` did.

    Attributes
    ----------
    out : Path
        The run directory.
    chunks, skipped, computed : int
        Chunks of the study, found on disk (resume) and computed now.
    vehicles : int
        Cars in the final table.
    computed_vehicles : int
        Cars simulated now.
    seconds : float
        Wall time of the computation (not of assembling the tables).
    files : tuple of Path
        The tables written: ``results.parquet`` and ``summary.csv``.
    """

    out: Path
    chunks: int
    skipped: int
    computed: int
    vehicles: int
    computed_vehicles: int
    seconds: float
    files: tuple

    @property
    def vehicles_per_second(self) -> float:
        """Cars simulated per second of wall time by this invocation."""
        return self.computed_vehicles / self.seconds if self.seconds > 0 else float("nan")


def run_study(
    study: Study,
    out: str | Path,
    *,
    resume: bool = False,
    client=None,
    progress: Callable[[int], None] | None = None,
) -> StudyRun:
    """Run every chunk of ``study`` not yet on disk, then write the tables.

    Parameters
    ----------
    study : Study
    out : path
        The run directory: ``manifest.json``, ``chunks/`` (one Parquet file per finished
        chunk, written atomically), then ``results.parquet`` and ``summary.csv``.
    resume : bool
        Continue a run in ``out`` of the same study, computing only the missing chunks.
    client : distributed.Client, optional
        Run the chunks on this Dask cluster (see :func:`dask_client`); in-process if None.
    progress : callable, optional
        Called with the number of cars of each chunk as it finishes.

    Raises
    ------
    SuspensionError
        ``out`` holds another study's run, or this study's without ``resume``, or is a
        non-empty directory that holds no run.
    """
    out = Path(out)
    _prepare(study, out, resume)
    done = _done(out)
    chunks = study.chunks()
    todo = [c for c in chunks if c.name not in done]
    start = time.perf_counter()
    if client is None:
        for chunk in todo:
            _write_chunk(out, chunk, run_chunk(chunk))
            if progress is not None:
                progress(chunk.vehicles)
    else:
        _run_on_dask(client, study, out, todo, progress)
    seconds = time.perf_counter() - start
    table = read_results(out)
    files = _write_tables(out, study, table)
    return StudyRun(out=out, chunks=len(chunks), skipped=len(chunks) - len(todo),
                    computed=len(todo), vehicles=len(table),
                    computed_vehicles=sum(c.vehicles for c in todo), seconds=seconds,
                    files=files)


def _run_on_dask(client, study: Study, out: Path, todo: list[Chunk], progress) -> None:
    from distributed import as_completed

    by_key = {}
    futures = []
    for chunk in todo:
        # pure keys: a chunk lost with a killed worker is recomputed, never duplicated
        key = f"suspensim-{study.hash[:16]}-{chunk.name}"
        fut = client.submit(_run_chunk_on_worker, chunk, key=key, pure=True, retries=2)
        by_key[fut.key] = chunk
        futures.append(fut)
    try:
        for fut, cols in as_completed(futures, with_results=True):
            chunk = by_key[fut.key]
            _write_chunk(out, chunk, cols)
            fut.release()
            if progress is not None:
                progress(chunk.vehicles)
    finally:
        client.cancel([f for f in futures if not f.done()])


def _study_of(out: Path) -> tuple[Study, dict]:
    manifest = _read_manifest(out)
    if manifest is None:
        raise SuspensionError(f"{out} holds no study run (no {_MANIFEST})")
    return Study(manifest["study"]), manifest


def read_results(out: str | Path, *, partial: bool = False):
    """The results table of a run: one row per scenario x car, scenario columns first.

    Parameters
    ----------
    out : path
        The run directory.
    partial : bool
        Accept a run with missing chunks (the rows of the finished ones).

    Returns
    -------
    pandas.DataFrame
        Sorted by scenario and vehicle.

    Raises
    ------
    SuspensionError
        No run in ``out``; chunks missing (unless ``partial``); a car twice or missing.
    """
    pd = _need_pandas()
    _, pq = _need_pyarrow()
    out = Path(out)
    study, _ = _study_of(out)
    chunks = study.chunks()
    present = {p.stem for p in (out / _CHUNKS).glob("*.parquet")}
    missing = [c.name for c in chunks if c.name not in present]
    if missing and not partial:
        raise SuspensionError(f"{out}: {len(missing)} of {len(chunks)} chunks missing "
                              f"(first {missing[0]}); finish the run with --resume")
    parts = []
    for c in chunks:
        if c.name not in present:
            continue
        part = pq.read_table(out / _CHUNKS / f"{c.name}.parquet").to_pandas()
        expected = np.arange(c.first_vehicle, c.first_vehicle + c.vehicles)
        if (len(part) != c.vehicles or not np.array_equal(part["vehicle"].to_numpy(), expected)
                or not np.all(part["scenario"].to_numpy() == c.scenario.index)):
            raise SuspensionError(f"{out}: chunk {c.name} does not hold its cars; delete it "
                                  "and resume")
        parts.append(part)
    scen = pd.DataFrame([s.columns() for s in study.scenarios])
    if not parts:
        body = pd.DataFrame({"scenario": pd.Series(dtype="int64")})
    else:
        body = pd.concat(parts, ignore_index=True)
    table = scen.merge(body, on="scenario", how="inner", validate="one_to_many")
    table["road_class"] = table["road_class"].astype(str)
    return table.reset_index(drop=True)


def summarise(table, study: Study):
    """Per scenario and metric: cars, mean, std and the study's percentiles.

    Statistics are over the cars with status ``ok``; ``unstable`` and ``diverged`` count
    them apart. ``improvement_pct`` compares the mean RMS with the first passive
    controller's on the same road, sensors and uncertainty (Table 4's sign: positive is better).

    Returns
    -------
    pandas.DataFrame
        One row per scenario x quantity (``rms_acc``, ``peak_swsc``, ..., and ISO 2631-1
        ``aw`` and ``vdv`` with ``outputs.comfort``).
    """
    pd = _need_pandas()
    pct = study.spec["outputs"]["percentiles"]
    quantities = ([f"rms_{m}" for m in study.spec["outputs"]["metrics"]]
                  + [f"peak_{m}" for m in study.spec["outputs"]["metrics"]]
                  + (["aw", "vdv"] if study.spec["outputs"]["comfort"] else []))
    scen = pd.DataFrame([s.columns() for s in study.scenarios])
    rows = []
    for index, group in table.groupby("scenario", sort=True):
        ok = group[group["status"] == "ok"]
        base = {"scenario": index, "vehicles": len(group), "ok": len(ok),
                "unstable": int((group["status"] == "unstable").sum()),
                "diverged": int((group["status"] == "diverged").sum()),
                "within_limits_pct": 100.0 * float(ok["within_limits"].mean())
                if len(ok) else np.nan}
        for q in quantities:
            values = ok[q].to_numpy()
            row = dict(base, quantity=q)
            row["mean"] = float(values.mean()) if values.size else np.nan
            row["std"] = float(values.std(ddof=1)) if values.size > 1 else np.nan
            for p in pct:
                row[f"p{p:g}"] = float(np.percentile(values, p)) if values.size else np.nan
            rows.append(row)
    summary = scen.merge(pd.DataFrame(rows), on="scenario", how="inner")
    summary["road_class"] = summary["road_class"].astype(str)
    summary["improvement_pct"] = np.nan
    passive = [c["label"] for c in study.spec["controllers"] if c["name"] == "passive"]
    if passive:
        env = ["road", "road_class", "speed_kmh", "sensors", "uncertainty", "quantity"]
        ref = summary[summary["controller"] == passive[0]][env + ["mean"]]
        merged = summary.merge(ref, on=env, how="left", suffixes=("", "_passive"))
        # aw is an RMS too (of the weighted acceleration); lower VDV is better as well
        rms = ((merged["quantity"].str.startswith("rms_") & (merged["quantity"] != "rms_force"))
               | merged["quantity"].isin(["aw", "vdv"]))
        imp = 100.0 * (merged["mean_passive"] - merged["mean"]) / merged["mean_passive"]
        summary["improvement_pct"] = np.where(rms, imp, np.nan)
    return summary


def _write_tables(out: Path, study: Study, table) -> tuple[Path, ...]:
    results, summary_path = out / "results.parquet", out / "summary.csv"
    _atomic_write(results, lambda tmp: table.to_parquet(tmp, index=False))
    summary = summarise(table, study)
    _atomic_write(summary_path, lambda tmp: summary.to_csv(tmp, index=False))
    return results, summary_path


def study_status(out: str | Path) -> dict:
    """Progress of the run in ``out``: the study, and chunks and cars done of the total."""
    out = Path(out)
    study, manifest = _study_of(out)
    chunks = study.chunks()
    present = {p.stem for p in (out / _CHUNKS).glob("*.parquet")}
    done = [c for c in chunks if c.name in present]
    return {"study": study, "name": study.name, "hash": manifest["study_hash"],
            "chunks": len(chunks), "chunks_done": len(done),
            "vehicles": study.total_vehicles,
            "vehicles_done": sum(c.vehicles for c in done),
            "complete": len(done) == len(chunks)}

