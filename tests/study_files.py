"""Study files and a shared run of the tiny one, for the tests of the studies package."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from suspensim.cli import main
from suspensim.studies import load_study, read_results, run_study

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

TINY = """
schema_version = 1
name = "tiny"

[[uncertainty]]
label = "5pct"
ms_percent = 5.0
mu = [110.0, 118.0]

[[controllers]]
name = "passive"

[[controllers]]
name = "fslqr"
label = "FSLQR"

[[roads]]
kind = "random"
road_class = ["B", "C"]
speed_kmh = [35, 70]

[[roads]]
kind = "bump"
speed_kmh = 35
start = 0.1
duration = 0.6

[[sensors]]
label = "noisy"

[simulation]
samples = 20
duration = 0.4
warmup = 0.1
seed = 11
chunk_size = 8
"""

KILL_STUDY = """
schema_version = 1
name = "to-be-killed"
[[controllers]]
name = "passive"
[[controllers]]
name = "fslqr"
[[roads]]
kind = "random"
road_class = "C"
speed_kmh = 50
[simulation]
samples = 160
duration = 1.5
chunk_size = 8
seed = 5
[outputs]
figures = false
"""

_RUNS: dict = {}


def write(tmp_path: Path, text: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def main_ok(argv) -> int:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code


def tiny_run(tmp_path_factory):
    """The tiny study, run once per session in-process: (study, directory, results table)."""
    if "tiny" not in _RUNS:
        tmp = tmp_path_factory.mktemp("tiny")
        study = load_study(write(tmp, TINY))
        run = run_study(study, tmp / "run")
        assert run.computed == run.chunks == len(study.chunks())
        _RUNS["tiny"] = (study, tmp / "run", read_results(tmp / "run"))
    return _RUNS["tiny"]
