"""results.json and the CSV tables of a rerun: its numbers and settings as files."""

from __future__ import annotations

import csv
import json
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from .._checks import to_jsonable
from ..roads import ROAD_CLASSES
from ..signals import PERFORMANCE
from .findings import Finding
from .run import ReproductionRun, ReproductionSettings
from .tables import ReproductionTables, optimised_rms

__all__ = ["settings_record", "results_record", "write_csv", "write_json"]


def settings_record(settings: ReproductionSettings, run: ReproductionRun) -> dict:
    """The settings of a rerun, with what each law reads and the controllers' designs."""
    case = settings.case
    road = case.random_road(case.road_classes[0])
    pid = case.controller("PID")
    return {
        "samples": settings.samples,
        "seed": settings.seed,
        "dt_s": case.dt,
        "speed_kmh": case.speed_kmh,
        "vehicle": case.car.to_dict(),
        "ranges": {"ms": list(case.ranges.ms or ()), "mu": list(case.ranges.mu or ())},
        "lqr_weights": list(case.lqr_weights),
        "fslqr_weights": list(case.fslqr_weights),
        "pid_gains": list(case.pid_gains),
        "pid_leak_hz": pid.leak_hz,
        "bump": {"height_m": case.bump_height_m, "length_m": case.bump_length_m,
                 "duration_on_bump_s": case.bump().duration,
                 "recorded_s": settings.bump_duration_s},
        "random_road": {"classes": list(case.road_classes),
                        "gq_m3": {c: ROAD_CLASSES[c] for c in case.road_classes},
                        "f0_hz": road.f0, "n0_per_m": road.n0,
                        "gain_form": "2 pi n0 sqrt(Gq(n0) V)",
                        "white_noise_one_sided_psd": 1.0,
                        "recorded_s": settings.random_duration_s,
                        "warmup_s": settings.warmup_s},
        "sensor_noise": {"travel_std_m": settings.noise.std[0],
                         "acc_std_m_s2": settings.noise.std[1]},
        "lqr_reads": "the ideal plant state x (no noise, no delay)",
        "fslqr_reads": "noisy travel and acceleration sensors and its last output (eq. 22), "
                       "force applied one step later",
        "pid_reads": "the noisy accelerometer (set-point 0)",
        "controllers": run.controllers,
    }


def results_record(run: ReproductionRun, tabs: ReproductionTables, found: Sequence[Finding],
                   timings: Mapping[str, float], files: Sequence[str]) -> dict:
    """What results.json holds (JSON-ready once passed through ``to_jsonable``).

    Parameters
    ----------
    run : ReproductionRun
    tabs : ReproductionTables
    found : sequence of Finding
    timings : mapping
        Wall-clock seconds of each stage, the writing of the files included.
    files : sequence of str
        The names of every file of the rerun.
    """
    opt = run.optimised
    return {
        "settings": settings_record(run.settings, run),
        "table3": tabs.table3,
        "table4": tabs.table4,
        "bump": tabs.bump,
        "bump_car0": tabs.bump_car0,
        "exact_noise_free": run.exact_noise_free,
        "exact_mass_corners": run.mass_corners,
        "exact_pid_slow_leak": run.pid_leak,
        "fslqr_optimised": {
            "weights": opt["weights"], "gain": opt["gain"], "k3_plus_k4": opt["k3_plus_k4"],
            "objective": opt["objective"], "rms": optimised_rms(run),
            "exact": {c: {m: v[m] for m in PERFORMANCE} for c, v in opt["exact"].items()},
        },
        "findings": [f.to_dict() for f in found],
        "timings_s": dict(timings),
        "files": list(files),
    }


def write_csv(path: Path, fields: Iterable[str], rows: Iterable[Mapping]) -> Path:
    """Write ``rows`` as CSV with the header ``fields``; floats keep every digit (``repr``)."""
    with Path(path).open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(fields))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v)
                             for k, v in row.items()})
    return Path(path)


def write_json(path: Path, record: Mapping) -> Path:
    """Write ``record`` as indented JSON, NumPy values as Python ones, non-finite as null."""
    path = Path(path)
    path.write_text(json.dumps(to_jsonable(record), indent=2, allow_nan=False) + "\n")
    return path
