"""A study's run directory: the manifest, one atomically written file per chunk, resume,
and the results table assembled from the chunks."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .._version import __version__
from .._checks import SuspensionError, optional_import
from .._files import read_json
from .scenarios import Chunk, Study
from .schema import SCHEMA_VERSION, StudySpec

__all__ = ["MANIFEST", "read_results", "study_status", "read_run"]

#: The run directory's description of what it holds.
MANIFEST = "manifest.json"
_CHUNKS = "chunks"
_FORMAT = "suspensim-study-run"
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


def write_chunk(out: Path, chunk: Chunk, cols: dict) -> None:
    """One finished chunk's columns, as ``chunks/<name>.parquet``."""
    pa, pq = need_pyarrow()
    table = pa.table(cols)
    atomic_write(out / _CHUNKS / f"{chunk.name}.parquet", lambda tmp: pq.write_table(table, tmp))


def _manifest(study: Study) -> dict:
    return {"format": _FORMAT, "schema_version": SCHEMA_VERSION, "study_hash": study.hash,
            "suspensim_version": __version__, "scenarios": len(study.scenarios),
            "vehicles_per_scenario": study.samples, "chunks": len(study.chunks()),
            "study": study.normalised}


def _read_manifest(out: Path) -> dict | None:
    path = out / MANIFEST
    if not path.exists():
        return None
    manifest = read_json(path, "study manifest", limit=_MANIFEST_BYTES)
    if not isinstance(manifest, dict) or manifest.get("format") != _FORMAT:
        raise SuspensionError(f"{path}: not a suspensim study manifest")
    return manifest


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
        if manifest.get("study_hash") != study.hash:
            raise SuspensionError(
                f"{out} holds a run of a different study (the study file changed since); "
                "use a new output directory", argument="out"
            )
        if not resume:
            raise SuspensionError(f"{out} already holds a run of this study; resume it "
                                  "(resume=True) to finish it, or use a new output directory",
                                  argument="resume")
    else:
        if out.exists() and (not out.is_dir() or any(out.iterdir())):
            raise SuspensionError(f"{out} exists and is not an empty directory; "
                                  "use a new output directory", argument="out")
        (out / _CHUNKS).mkdir(parents=True, exist_ok=True)
        text = json.dumps(_manifest(study), indent=2, sort_keys=True)
        atomic_write(out / MANIFEST, lambda tmp: Path(tmp).write_text(text))
    folder = out / _CHUNKS
    for stale in folder.glob(".*.tmp"):
        # left by a run killed while writing; its chunk is not on disk, so it is redone
        with contextlib.suppress(OSError):
            stale.unlink()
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
    return Study(StudySpec.from_normalised(manifest["study"])), manifest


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
