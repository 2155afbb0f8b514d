"""A study's run directory: the manifest, one atomically written file per chunk, resume,
and the results table assembled from the chunks."""

from __future__ import annotations

import contextlib
import errno
import json
import fcntl
import os
import secrets
import socket
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from .._version import __version__
from .._checks import SuspensionError, optional_import
from .._files import read_json
from .scenarios import Chunk, Study
from .schema import SCHEMA_VERSION, StudySpec

__all__ = ["MANIFEST", "LOCK", "run_lock", "read_results", "study_status", "read_run"]

#: The run directory's description of what it holds.
MANIFEST = "manifest.json"
_CHUNKS = "chunks"
#: Held (``flock``) by the process that runs the study in the directory; the kernel lets
#: go when that process ends, however it ends, so a lock left by a killed run is free.
LOCK = ".lock"
#: The suffix of the files being written (:func:`atomic_write`).
_TMP = ".tmp"
_FORMAT = "suspensim-study-run"
#: What the numbers of a chunk mean. 1: RMS at the samples, noise per sample, cars started
#: at rest; 2: RMS over all time, noise as a density through the sensors' low-pass, cars
#: started in their loop's stationary state. A run is only resumed by the same version, so
#: one table never mixes two meanings; a manifest without the key is version 1.
RESULTS_VERSION = 2
#: A manifest holds the normalised study file (at most 1 MiB), written with indentation.
_MANIFEST_BYTES = 16 << 20


def need_pyarrow():
    """pyarrow and pyarrow.parquet, or an ImportError that names the extra."""
    purpose = "writing a study's Parquet tables"
    return (optional_import("pyarrow", "data", purpose),
            optional_import("pyarrow.parquet", "data", purpose))


def need_pandas():
    """pandas, or an ImportError that names the extra."""
    return optional_import("pandas", "data", "a study's tables")


def atomic_write(path: Path, write: Callable[[str], None]) -> None:
    """Write through ``write(tmp)`` to a temporary file in the same directory, then rename.

    A reader (or a resumed run) sees the whole file or none of it. The file gets the mode of
    any file this process creates (0666 less the umask), not ``mkstemp``'s 0600.
    """
    tmp = str(path.parent / f".{path.name}.{secrets.token_hex(6)}{_TMP}")
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    try:
        write(tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_chunk(out: Path, chunk: Chunk, cols: dict) -> None:
    """One finished chunk's columns, as ``chunks/<name>.parquet``."""
    pa, pq = need_pyarrow()
    table = pa.table(cols)
    atomic_write(out / _CHUNKS / f"{chunk.name}.parquet", lambda tmp: pq.write_table(table, tmp))


def _manifest(study: Study) -> dict:
    return {"format": _FORMAT, "schema_version": SCHEMA_VERSION, "study_hash": study.hash,
            "results_version": RESULTS_VERSION, "suspensim_version": __version__, "scenarios": len(study.scenarios),
            "vehicles_per_scenario": study.samples, "chunks": len(study.chunks()),
            "study": study.normalised}


#: The manifest's keys and their types (what a reader relies on).
_MANIFEST_KEYS = {"format": str, "schema_version": int, "study_hash": str,
                  "suspensim_version": str, "scenarios": int, "vehicles_per_scenario": int,
                  "chunks": int, "study": dict}


def _read_manifest(out: Path) -> dict | None:
    path = out / MANIFEST
    if not path.exists():
        return None
    manifest = read_json(path, "study manifest", limit=_MANIFEST_BYTES)
    if not isinstance(manifest, dict) or manifest.get("format") != _FORMAT:
        raise SuspensionError(f"{path}: not a suspensim study manifest")
    for key, kind in _MANIFEST_KEYS.items():
        if key not in manifest:
            raise SuspensionError(f"{path}: damaged manifest: {key!r} is missing")
        value = manifest[key]
        if isinstance(value, bool) or not isinstance(value, kind):
            raise SuspensionError(f"{path}: damaged manifest: {key!r} must be "
                                  f"{'an integer' if kind is int else f'a {kind.__name__}'}; "
                                  f"got {type(value).__name__}")
    return manifest


def _manifest_study(out: Path, manifest: dict) -> Study:
    """The study a manifest holds, refused unless it is the one its hash and counts name."""
    path = out / MANIFEST
    try:
        study = Study(StudySpec.from_normalised(manifest["study"]))
    except (SuspensionError, KeyError, TypeError, AttributeError) as exc:
        what = f"{exc.args[0]!r} is missing" if isinstance(exc, KeyError) else str(exc)
        raise SuspensionError(f"{path}: damaged manifest: its study: {what}") from None
    if study.hash != manifest["study_hash"]:
        raise SuspensionError(f"{path}: damaged manifest: its study does not match its "
                              "study_hash (the file was edited)")
    sim = study.spec.simulation
    # counted, not listed: an absurd count is refused before any list of that length exists
    counts = {"scenarios": len(study.scenarios), "vehicles_per_scenario": study.samples,
              "chunks": len(study.scenarios) * -(-sim.samples // sim.chunk_size)}
    for key, value in counts.items():
        if manifest[key] != value:
            raise SuspensionError(f"{path}: damaged manifest: {key} is {manifest[key]}, but "
                                  f"its study has {value}")
    return study


def _pid_of_lock(path: Path) -> str:
    with contextlib.suppress(OSError, UnicodeDecodeError):
        return path.read_text().strip() or "unknown"
    return "unknown"


@contextlib.contextmanager
def run_lock(out: Path) -> Iterator[None]:
    """Hold the run directory ``out`` (created if missing) for this process.

    Raises
    ------
    SuspensionError
        Another process runs a study in ``out`` now; ``out`` is a file.
    """
    if out.exists() and not out.is_dir():
        raise SuspensionError(f"{out} exists and is not a directory; use a new output "
                              "directory", argument="out")
    out.mkdir(parents=True, exist_ok=True)
    path = out / LOCK
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(fd)
            if exc.errno not in (errno.EAGAIN, errno.EACCES):
                raise
            raise SuspensionError(f"{out} is in use by another study run (process "
                                  f"{_pid_of_lock(path)}, see {path}); wait for it to finish",
                                  argument="out") from None
        # the holder before us may have removed the file we opened: lock the one on disk
        with contextlib.suppress(FileNotFoundError):
            if os.stat(path).st_ino == os.fstat(fd).st_ino:
                break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()} on {socket.gethostname()}\n".encode())
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
        os.close(fd)


def clean_temporaries(out: Path) -> None:
    """Remove the temporary files that a killed run left in ``out`` (call under
    :func:`run_lock`: no other run is writing there)."""
    for folder in (out, out / _CHUNKS, out / "figures"):
        for stale in folder.glob(f".*{_TMP}"):
            with contextlib.suppress(OSError):
                stale.unlink()


def _holds_nothing(out: Path) -> bool:
    """``out`` holds no run and nothing of anyone else's: at most the lock, temporary
    files and an empty ``chunks/`` (what a run killed before its manifest leaves)."""
    for entry in out.iterdir():
        if entry.name == LOCK or (entry.name.startswith(".") and entry.name.endswith(_TMP)):
            continue
        if entry.name == _CHUNKS and entry.is_dir() and not any(
                p for p in entry.iterdir() if not p.name.endswith(_TMP)):
            continue
        return False
    return True


def prepare(study: Study, out: Path, resume: bool) -> set[str]:
    """Make ``out`` ready for ``study``; the names of the chunks already on disk.

    Raises
    ------
    SuspensionError
        ``out`` holds another study's run, or this study's without ``resume``, or is a
        non-empty directory that holds no run.
    """
    manifest = _read_manifest(out)
    if manifest is not None:
        _manifest_study(out, manifest)
        if manifest["study_hash"] != study.hash:
            raise SuspensionError(
                f"{out} holds a run of a different study (the study file changed since); "
                "use a new output directory", argument="out"
            )
        found = manifest.get("results_version", 1)
        if found != RESULTS_VERSION:
            raise SuspensionError(
                f"{out} holds a run whose numbers mean something else (results version "
                f"{found!r}, this suspensim writes {RESULTS_VERSION}: RMS over all time, "
                "sensor noise as a density, stationary start); use a new output directory",
                argument="out")
        if not resume:
            raise SuspensionError(f"{out} already holds a run of this study; resume it "
                                  "(resume=True) to finish it, or use a new output directory",
                                  argument="resume")
    else:
        if out.exists() and (not out.is_dir() or not _holds_nothing(out)):
            raise SuspensionError(f"{out} exists and is not an empty directory; "
                                  "use a new output directory", argument="out")
        (out / _CHUNKS).mkdir(parents=True, exist_ok=True)
        text = json.dumps(_manifest(study), indent=2, sort_keys=True)
        atomic_write(out / MANIFEST, lambda tmp: Path(tmp).write_text(text))
    # left by a run killed while writing; their chunks are not on disk, so they are redone
    clean_temporaries(out)
    return _present(out)


def _present(out: Path) -> set[str]:
    return {p.stem for p in (out / _CHUNKS).glob("*.parquet")}


def read_run(out: str | Path) -> tuple[Study, dict]:
    """The study of the run in ``out`` and its manifest.

    Raises
    ------
    SuspensionError
        ``out`` holds no run.
    """
    out = Path(out)
    manifest = _read_manifest(out)
    if manifest is None:
        raise SuspensionError(f"{out} holds no study run (no {MANIFEST})")
    return _manifest_study(out, manifest), manifest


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
    pd = need_pandas()
    _, pq = need_pyarrow()
    out = Path(out)
    study, _ = read_run(out)
    chunks = study.chunks()
    present = _present(out)
    missing = [c.name for c in chunks if c.name not in present]
    if missing and not partial:
        raise SuspensionError(f"{out}: {len(missing)} of {len(chunks)} chunks missing "
                              f"(first {missing[0]}); finish the run by resuming it",
                              argument="resume")
    parts = []
    for c in chunks:
        if c.name not in present:
            continue
        path = out / _CHUNKS / f"{c.name}.parquet"
        try:
            part = pq.read_table(path).to_pandas()
        except (OSError, ValueError) as exc:  # pyarrow's ArrowInvalid is a ValueError
            raise SuspensionError(f"{path}: damaged chunk, not a readable Parquet table "
                                  f"({str(exc).splitlines()[0]}); delete it and resume") from None
        missing_columns = [k for k in _chunk_columns(c) if k not in part]
        if missing_columns:
            raise SuspensionError(f"{path}: damaged chunk, column {missing_columns[0]!r} is "
                                  "missing; delete it and resume")
        expected = np.arange(c.first_vehicle, c.first_vehicle + c.vehicles)
        if (len(part) != c.vehicles
                or not np.array_equal(part["vehicle"].to_numpy(), expected)
                or not np.all(part["scenario"].to_numpy() == c.scenario.index)):
            raise SuspensionError(f"{path}: damaged chunk, it does not hold its cars; "
                                  "delete it and resume")
        parts.append(part)
    scen = pd.DataFrame([s.columns() for s in study.scenarios])
    if not parts:
        body = pd.DataFrame({"scenario": pd.Series(dtype="int64")})
    else:
        body = pd.concat(parts, ignore_index=True)
    table = scen.merge(body, on="scenario", how="inner", validate="one_to_many")
    table["road_class"] = table["road_class"].astype(str)
    return table.reset_index(drop=True)


def _chunk_columns(chunk: Chunk) -> list[str]:
    """The columns the tables read from a chunk (see ``runner.run_chunk``)."""
    return (["scenario", "vehicle", "status", "within_limits"]
            + [f"{kind}_{m}" for kind in ("rms", "peak") for m in chunk.metrics]
            + (["aw", "vdv"] if chunk.comfort else []))


def study_status(out: str | Path) -> dict:
    """Progress of the run in ``out``: the study, and chunks and cars done of the total."""
    out = Path(out)
    study, manifest = read_run(out)
    chunks = study.chunks()
    present = _present(out)
    done = [c for c in chunks if c.name in present]
    return {"study": study, "name": study.name, "hash": manifest["study_hash"],
            "chunks": len(chunks), "chunks_done": len(done),
            "vehicles": study.total_vehicles,
            "vehicles_done": sum(c.vehicles for c in done),
            "complete": len(done) == len(chunks)}
