"""``suspensim study run`` and ``suspensim study show``: campaigns from a study file."""

from __future__ import annotations

import json
from pathlib import Path

import click

from . import cli
from ._common import emit, stdout_is_terminal, to_jsonable

__all__ = ["study", "study_run", "study_show"]


@cli.group("study")
def study():
    """Run a study file (scenarios x sampled cars) and inspect its results.

    \b
    Examples:
      suspensim study run examples/paper_section4.toml --out runs/paper
      suspensim study run big.toml --out runs/big --workers 2
      suspensim study run big.toml --out runs/big --scheduler tcp://10.0.0.5:8786 --resume
      suspensim study show runs/big
    """


def _progress_bar(total: int, initial: int):
    if not stdout_is_terminal():
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="car", desc="study", smoothing=0.05)


@study.command("run")
@click.argument("study_file", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="Run directory: manifest, chunks/, results.parquet, summary.csv, "
                   "figures/, study.md.")
@click.option("--resume", is_flag=True,
              help="Finish an interrupted run in --out, computing only the missing chunks.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Start a local Dask cluster of this many worker processes.")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Run on an existing Dask cluster.")
@click.option("--vehicle", "vehicle_file", type=click.Path(dir_okay=False), default=None,
              help="A vehicle file of any model (model = \"quarter\", \"half\" or "
                   "\"full\", docs/vehicle.md) in place of the study's vehicle; a resumed "
                   "run needs the same car.")
@click.option("--json", "as_json", is_flag=True, help="Print what was done as JSON.")
def study_run(study_file, out_dir, resume, workers, scheduler, vehicle_file, as_json):
    """Run every scenario of STUDY_FILE over its sampled cars and write the results.

    Without --workers or --scheduler it runs in this process (Dask is not imported).
    Finished chunks are on disk at once; after Ctrl-C or a crash, run again with --resume.

    \b
    Examples:
      suspensim study run examples/paper_section4.toml --out runs/paper
      suspensim study run examples/robustness.toml --out runs/robustness --workers 2
      suspensim study run examples/robustness.toml --out runs/robustness --resume
      suspensim study run examples/fullcar.toml --out runs/fullcar
      suspensim study run examples/fullcar.toml --out runs/mycar --vehicle mycar.toml
    """
    from ..plots.studies import write_study_figures
    from ..studies import dask_client, load_study, run_study, study_status

    if workers is not None and scheduler is not None:
        raise click.UsageError("give --workers or --scheduler, not both")
    study_obj = load_study(study_file, vehicle=vehicle_file)
    out = Path(out_dir)
    initial = 0
    if resume and (out / "manifest.json").exists():
        status = study_status(out)
        initial = status["vehicles_done"] if status["hash"] == study_obj.hash else 0
    bar = None if as_json else _progress_bar(study_obj.total_vehicles, initial)
    options = {"resume": resume, "progress": None if bar is None else bar.update,
               "figures": write_study_figures}
    try:
        if workers is None and scheduler is None:
            run = run_study(study_obj, out, **options)
        else:
            with dask_client(workers=workers, scheduler=scheduler) as client:
                run = run_study(study_obj, out, client=client, **options)
    except KeyboardInterrupt:
        if (out / "manifest.json").exists():
            status = study_status(out)
            click.echo(f"interrupted: {status['chunks_done']} of {status['chunks']} chunks are "
                       f"in {out}; finish with: suspensim study run {study_file} "
                       f"--out {out} --resume", err=True)
        raise
    finally:
        if bar is not None:
            bar.close()
    payload = {"out": str(out), "study_hash": study_obj.hash, "chunks": run.chunks,
               "computed": run.computed, "skipped": run.skipped, "vehicles": run.vehicles,
               "seconds": run.seconds, "vehicles_per_second": run.vehicles_per_second,
               "files": [str(p) for p in run.files], "problems": list(run.problems)}
    text = [f"{study_obj.name}: {len(study_obj.scenarios)} scenarios x {study_obj.samples} "
            f"cars; computed {run.computed} of {run.chunks} chunks in {run.seconds:.1f} s"
            + (f" ({run.skipped} already on disk)" if run.skipped else "")]
    text += [f"wrote {p}" for p in run.files]
    for line in run.problems:
        click.echo(f"suspensim: warning: {line}", err=True)
    emit(payload, as_json, "\n".join(text))


@study.command("show")
@click.argument("run_dir", type=click.Path(file_okay=False, exists=True))
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def study_show(run_dir, as_json):
    """Print the summary table of a finished or partial run in RUN_DIR.

    \b
    Example:
      suspensim study show runs/paper
    """
    from ..studies import headline, overview, run_summary

    status, summary = run_summary(run_dir)
    state = "complete" if status["complete"] else "partial"
    head = (f"{status['name']} ({state}): {status['vehicles_done']} of {status['vehicles']} "
            f"cars, {status['chunks_done']} of {status['chunks']} chunks")
    if as_json:
        payload = {k: v for k, v in status.items() if k != "study"}
        payload["summary"] = json.loads(summary.to_json(orient="records"))
        click.echo(json.dumps(to_jsonable(payload), indent=2))
        return
    header, rows = overview(summary, headline(status["study"]))
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    lines = [head, "  ".join(h.ljust(w) for h, w in zip(header, widths))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    lines.append("mean ± std over the sampled cars; (improvement over passive, %)")
    click.echo("\n".join(lines))
