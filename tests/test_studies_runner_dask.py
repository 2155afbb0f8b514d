"""Studies on Dask: a LocalCluster, and a scheduler plus workers as processes with one killed."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from suspensim.studies import dask_client, load_study, read_results, run_study

pytestmark = [pytest.mark.dask, pytest.mark.slow]

STUDY = """
schema_version = 1
name = "dask-check"

[[controllers]]
name = "passive"

[[controllers]]
name = "fslqr"

[[controllers]]
name = "pid"

[[roads]]
kind = "random"
road_class = ["B", "D"]
speed_kmh = 60

[[roads]]
kind = "bump"
speed_kmh = 35
duration = 1.0

[[sensors]]
label = "noisy"

[[sensors]]
label = "ideal"
enabled = false

[simulation]
samples = 40
duration = 1.0
warmup = 0.2
seed = 99
chunk_size = 10

[outputs]
figures = false
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The study run in this process: (study file, study, results table)."""
    tmp = tmp_path_factory.mktemp("dask")
    path = tmp / "study.toml"
    path.write_text(textwrap.dedent(STUDY))
    study = load_study(path)
    run_study(study, tmp / "in-process")
    return path, study, read_results(tmp / "in-process")


def test_local_cluster_gives_the_in_process_table(reference, tmp_path):
    path, study, table = reference
    with dask_client(workers=2) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        assert client.scheduler.address.startswith("tcp://127.0.0.1:")
        run = run_study(study, tmp_path / "cluster", client=client)
    assert run.computed == run.chunks == 3 * 3 * 2 * 4
    pd.testing.assert_frame_equal(read_results(tmp_path / "cluster"), table, check_exact=True)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def test_killed_worker_of_a_separate_cluster_loses_nothing(reference, tmp_path):
    from distributed import Client

    path, study, table = reference
    bindir = Path(sys.executable).parent
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = []
    try:
        procs.append(subprocess.Popen(
            [str(bindir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port),
             "--no-dashboard"], **quiet))
        # no nanny: each worker is one process, so killing it kills the worker
        workers = [subprocess.Popen(
            [str(bindir / "dask"), "worker", address, "--host", "127.0.0.1", "--nthreads", "1",
             "--no-nanny", "--no-dashboard", "--name", f"w{i}"], **quiet) for i in range(2)]
        procs += workers
        with Client(address, timeout="60s") as probe:
            probe.wait_for_workers(2, timeout=120)
        out = tmp_path / "remote"
        run = subprocess.Popen(
            [str(bindir / "suspensim"), "study", "run", str(path), "--out", str(out),
             "--scheduler", address], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        procs.append(run)
        chunks = out / "chunks"
        wait_for(lambda: chunks.exists() and len(list(chunks.glob("*.parquet"))) >= 3, 300,
                 "the first chunks")
        os.kill(workers[0].pid, signal.SIGKILL)
        workers[0].wait(timeout=30)
        done_at_kill = len(list(chunks.glob("*.parquet")))
        stdout, stderr = run.communicate(timeout=600)
        assert run.returncode == 0, stderr
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)
    assert done_at_kill < len(study.chunks()), "the worker must die mid-run"
    assert f"computed {len(study.chunks())} of {len(study.chunks())} chunks" in stdout
    remote = read_results(out)
    assert len(remote) == study.total_vehicles
    assert not remote.duplicated(["scenario", "vehicle"]).any()
    pd.testing.assert_frame_equal(remote, table, check_exact=True)


def test_dask_client_needs_exactly_one_target():
    from suspensim import SuspensionError

    with pytest.raises(SuspensionError, match="exactly one of workers"):
        with dask_client():
            pass
    with pytest.raises(SuspensionError, match="exactly one of workers"):
        with dask_client(workers=1, scheduler="tcp://127.0.0.1:1"):
            pass
    with pytest.raises(SuspensionError, match=r"workers must be an integer >= 1; got 0"):
        with dask_client(workers=0):
            pass
