"""Running a study: each chunk of cars in this process or on a Dask cluster, then the tables."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._blas import one_blas_thread
from .._checks import SuspensionError, check_int, optional_import
from ..bodies import FullCar, HalfCar
from ..bodysim import exact_body_rms
from ..roads import RandomRoad
from ..signals import LIMIT_EVENTS, Status, corner_signals
from ..simulation import simulate
from ..vehicle import PAPER_VEHICLE, QuarterCar
from .scenarios import Chunk, Study
from .schema import ControllerSpec
from .store import (
    atomic_write,
    clean_temporaries,
    prepare,
    read_results,
    run_lock,
    write_chunk,
)
from .summary import problems, summarise, write_study_md

__all__ = ["StudyRun", "FigureWriter", "run_chunk", "run_study", "dask_client"]

#: Draws a run's figures: ``(out, table, summary, signals) -> paths written`` (the
#: study's ``StudySpec.signals``: its metrics on a quarter car, per signal on a whole car), e.g.
#: :func:`suspensim.plots.studies.write_study_figures` (the core draws nothing itself).
FigureWriter = Callable[[Path, object, object, Sequence[str]], list[Path]]


@functools.lru_cache(maxsize=64)
def _design(controller: ControllerSpec, car: QuarterCar | HalfCar | FullCar):
    """Designs are cached per process: every chunk of a scenario reuses one.

    A whole car's law is designed by :func:`~suspensim.simulate` on the whole car from the
    controller's settings; the controller object carries them (made on the paper's
    quarter car, as ``suspensim simulate --vehicle`` does).
    """
    return controller.make(PAPER_VEHICLE if isinstance(car, (HalfCar, FullCar)) else car)


def _within_limits(peak: dict, car) -> np.ndarray:
    """Travel inside z_max and the tyre on the road at every corner, over the whole record."""
    model = getattr(car, "model", "quarter")
    ok = np.ones(len(next(iter(peak.values()))), dtype=bool)
    for swsc, dtlc in zip(corner_signals("swsc", model), corner_signals("dtlc", model)):
        ok &= (peak[swsc] < 1.0) & (peak[dtlc] < 1.0)
    return ok


def _exact_rms(result, chunk: Chunk) -> dict[str, np.ndarray] | None:
    """Each car's exact stationary RMS at the result's instant, None where there is none.

    The simulator gives it when it knows it (the covariance each car's stationary start
    drew from); a whole car started at rest gives none, so it is the Lyapunov solution
    of each sampled car's loop (:func:`~suspensim.bodysim.exact_body_rms`), the same
    statistics ``suspensim simulate --vehicle`` reports.
    """
    if result.exact_rms is not None:
        return result.exact_rms
    road, s = chunk.scenario.road, result.settings
    if not isinstance(chunk.car, (HalfCar, FullCar)) or not isinstance(road, RandomRoad):
        return None
    each = []
    for car, rho in zip(s["cars"], result.spectral_radius):
        each.append(exact_body_rms([car], s["law"], road, dt=chunk.dt, tracks=s["tracks"],
                                   noise=s["noise"], actuator=s["actuator"],
                                   comfort=s["comfort"], instant=result.instant)
                    if rho < 1.0 else None)
    return {m: np.array([np.nan if e is None else e[m] for e in each]) for m in chunk.metrics}


def run_chunk(chunk: Chunk) -> dict[str, np.ndarray]:
    """Simulate one chunk and return its columns of the results table.

    A pure function of ``chunk``: the cars are ``vehicle_streams(seed, i)`` for the
    chunk's indices ``i``, so it gives the same numbers on any process or machine.
    A car whose closed loop is unstable is kept, with status ``Status.UNSTABLE``.
    """
    sc = chunk.scenario
    # a full car's tracks; the other models take simulate's default
    tracks = {} if sc.tracks is None else {"tracks": sc.tracks}
    with one_blas_thread():
        result = simulate(
            _design(sc.controller, chunk.car), sc.road, car=chunk.car, duration=sc.duration,
            dt=chunk.dt, samples=chunk.vehicles, seed=sc.seed, noise=sc.sensors.noise,
            ranges=sc.uncertainty.ranges, warmup=sc.warmup, record="stats",
            allow_unstable=True, first_vehicle=chunk.first_vehicle,
            chunk_size=chunk.vehicles, comfort=chunk.comfort, start=sc.start,
            damper=sc.damper.damper, bump_stops=sc.bump_stops, lift_off=sc.lift_off,
            **tracks,
        )
        exact = _exact_rms(result, chunk)
    status = np.where(result.spectral_radius >= 1.0, Status.UNSTABLE.value, result.status)
    n = chunk.vehicles
    cols = {
        "scenario": np.full(n, sc.index, dtype=np.int64),
        "vehicle": np.arange(chunk.first_vehicle, chunk.first_vehicle + n, dtype=np.int64),
        "ms": result.ms,
        "mu": result.mu,
        "status": status.astype(str),
        "spectral_radius": result.spectral_radius,
        "within_limits": _within_limits(result.peak, chunk.car),
    }
    for m in chunk.metrics:
        cols[f"rms_{m}"] = result.rms[m]
    for m in chunk.metrics:
        cols[f"peak_{m}"] = result.peak[m]
    for m in chunk.metrics:
        # each car's exact stationary RMS (the covariance its start drew from), NaN where
        # there is none: a deterministic road
        cols[f"exact_rms_{m}"] = np.full(n, np.nan) if exact is None else exact[m]
    for event in LIMIT_EVENTS:
        # bump_stop_hits, peak_stop_force, lift_off_fraction, longest_flight: zero where
        # the car has neither stops nor a tyre that can lift (the linear tyre)
        cols[event] = (np.zeros(n) if result.limits is None
                       else np.asarray(result.limits[event], dtype=float))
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


@contextlib.contextmanager
def dask_client(*, workers: int | None = None, scheduler: str | None = None) -> Iterator:
    """A Dask client: a local cluster of ``workers`` processes, or the one at ``scheduler``.

    Imports Dask only when called. The local cluster binds 127.0.0.1, one thread per
    worker (the simulator is single-threaded), and is shut down on exit.
    """
    if (workers is None) == (scheduler is None):
        raise SuspensionError("give exactly one of workers (a local cluster) or scheduler "
                              "(an existing one)")
    distributed = optional_import("distributed", "dask", "running a study on Dask")
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    if workers is not None:
        workers = check_int("workers", workers, minimum=1)
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          host="127.0.0.1", dashboard_address=None) as cluster, \
                Client(cluster) as client:
            yield client
    else:
        try:
            distributed.comm.get_address_host_port(scheduler)
        except (TypeError, ValueError) as exc:
            raise SuspensionError(f"scheduler must be an address such as tcp://HOST:PORT; "
                                  f"got {scheduler!r} ({exc})", argument="scheduler") from None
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
        The files written: ``results.parquet``, ``summary.csv``, ``study.md`` and the
        figures.
    problems : tuple of str
        One sentence per scenario with cars that went unstable or diverged
        (:func:`~suspensim.studies.summary.problems`); study.md lists them too.
    """

    out: Path
    chunks: int
    skipped: int
    computed: int
    vehicles: int
    computed_vehicles: int
    seconds: float
    files: tuple
    problems: tuple = ()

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
    figures: FigureWriter | None = None,
) -> StudyRun:
    """Run every chunk of ``study`` not yet on disk, then write the tables and study.md.

    Parameters
    ----------
    study : Study
    out : path
        The run directory: ``manifest.json``, ``chunks/`` (one Parquet file per finished
        chunk, written atomically), then ``results.parquet``, ``summary.csv`` and
        ``study.md``.
    resume : bool
        Continue a run in ``out`` of the same study, computing only the missing chunks.
    client : distributed.Client, optional
        Run the chunks on this Dask cluster (see :func:`dask_client`); in-process if None.
    progress : callable, optional
        Called with the number of cars of each chunk as it finishes.
    figures : callable, optional
        Draws the figures when the study's ``outputs.figures`` asks for them (a
        :data:`FigureWriter`); study.md shows what it wrote.

    Raises
    ------
    SuspensionError
        ``out`` cannot take this run (:func:`~suspensim.studies.store.prepare` says why),
        or another process runs a study in it now (:func:`~suspensim.studies.store.run_lock`).
    """
    out = Path(out)
    with run_lock(out):
        return _run_locked(study, out, resume, client, progress, figures)


def _run_locked(study: Study, out: Path, resume: bool, client, progress, figures) -> StudyRun:
    done = prepare(study, out, resume)
    chunks = study.chunks()
    todo = [c for c in chunks if c.name not in done]
    start = time.perf_counter()
    if client is None:
        for chunk in todo:
            write_chunk(out, chunk, run_chunk(chunk))
            if progress is not None:
                progress(chunk.vehicles)
    else:
        _run_on_dask(client, study, out, todo, progress)
    seconds = time.perf_counter() - start
    table = read_results(out)
    results, summary_path = out / "results.parquet", out / "summary.csv"
    atomic_write(results, lambda tmp: table.to_parquet(tmp, index=False))
    summary = summarise(table, study)
    atomic_write(summary_path, lambda tmp: summary.to_csv(tmp, index=False))
    drawn = []
    if figures is not None and study.spec.outputs.figures:
        drawn = list(figures(out, table, summary, study.spec.signals))
    run = StudyRun(out=out, chunks=len(chunks), skipped=len(chunks) - len(todo),
                   computed=len(todo), vehicles=len(table),
                   computed_vehicles=sum(c.vehicles for c in todo), seconds=seconds,
                   files=(results, summary_path), problems=tuple(problems(summary)))
    md = write_study_md(out, study, run, summary, drawn)
    clean_temporaries(out)
    return dataclasses.replace(run, files=(results, summary_path, md, *drawn))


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
            write_chunk(out, chunk, cols)
            fut.release()
            if progress is not None:
                progress(chunk.vehicles)
    finally:
        client.cancel([f for f in futures if not f.done()])
