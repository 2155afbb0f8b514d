"""Study throughput: cars per second in-process and on a local Dask cluster, same work.

Usage::

    .venv/bin/python benchmarks/bench_studies.py                 # 100,000 cars, 2 workers
    .venv/bin/python benchmarks/bench_studies.py --vehicles 20000 --workers 2 --json

The study is one FSLQR scenario on an ISO 8608 class C road at 35 km/h with sensor noise
and Table 1's mass uncertainty, 1 s per car at 1 ms (1,000 steps), in chunks of
``--chunk-size`` cars. Both paths compute the same chunks and must give the same table;
the Dask figure excludes the cluster's start-up (and both exclude loading the compiled
kernels), which is reported apart.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import pandas as pd

from suspensim.studies import Study, dask_client, read_results, run_chunk, run_study


def bench_study(vehicles: int, duration: float, chunk_size: int) -> Study:
    return Study.from_dict({
        "schema_version": 1,
        "name": "bench",
        "controllers": [{"name": "fslqr"}],
        "roads": [{"kind": "random", "road_class": "C", "speed_kmh": 35.0}],
        "simulation": {"samples": vehicles, "duration": duration,
                       "chunk_size": chunk_size, "seed": 1},
        "outputs": {"figures": False},
    })


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicles", type=int, default=100_000)
    parser.add_argument("--duration", type=float, default=1.0, help="seconds per car")
    parser.add_argument("--chunk-size", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    study = bench_study(args.vehicles, args.duration, args.chunk_size)
    # a one-car chunk loads the compiled kernels and designs, on each side, before timing
    warm = bench_study(1, args.duration, 1).chunks()[0]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run_chunk(warm)
        c0 = time.process_time()
        local = run_study(study, tmp / "in-process")
        local_cpu = time.process_time() - c0
        t0 = time.perf_counter()
        with dask_client(workers=args.workers) as client:
            client.run(run_chunk, warm)
            startup = time.perf_counter() - t0
            w0 = sum(client.run(time.process_time).values())
            c0 = time.process_time()
            remote = run_study(study, tmp / "dask", client=client)
            client_cpu = time.process_time() - c0
            worker_cpu = sum(client.run(time.process_time).values()) - w0
        same = read_results(tmp / "in-process").equals(read_results(tmp / "dask"))
    cpu = os.cpu_count()
    # the in-process CPU time spread perfectly over the workers' cores
    ideal = local_cpu / min(args.workers, cpu)
    result = {
        "vehicles": args.vehicles, "steps_per_car": round(args.duration / 1e-3),
        "chunk_size": args.chunk_size, "chunks": local.chunks, "workers": args.workers,
        "cpu_count": cpu,
        "in_process_s": local.seconds, "in_process_cars_per_s": local.vehicles_per_second,
        "dask_s": remote.seconds, "dask_cars_per_s": remote.vehicles_per_second,
        "dask_startup_s": startup,
        "speedup": local.seconds / remote.seconds,
        # wall time beyond a perfect split of the in-process work over min(workers, cores)
        "dask_overhead_pct": 100.0 * (remote.seconds - ideal) / ideal,
        "dask_overhead_ms_per_chunk": 1e3 * (remote.seconds - ideal) * args.workers
        / local.chunks,
        # CPU seconds, which the other processes on a shared machine disturb far less than
        # wall time: the Dask path's workers plus its client, against the in-process run
        "in_process_cpu_s": local_cpu,
        "dask_worker_cpu_s": worker_cpu,
        "dask_client_cpu_s": client_cpu,
        "dask_cpu_overhead_pct": 100.0 * (worker_cpu + client_cpu - local_cpu) / local_cpu,
        "identical_tables": bool(same),
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(pd.Series(result).to_string())
    return result


if __name__ == "__main__":
    main()
