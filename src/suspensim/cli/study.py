"""``suspensim study run`` and ``suspensim study show``: campaigns from a study file."""

from __future__ import annotations

import json
from pathlib import Path

import click
import numpy as np

from .._checks import SuspensionError
from .._markdown import markdown_table
from . import cli
from ._common import emit, stdout_is_terminal, to_jsonable

__all__ = ["study", "study_run", "study_show", "plot_vs_speed", "plot_boxes",
           "write_figures", "write_study_md"]

_LEVELS = ("controller", "sensors", "uncertainty")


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


def plot_vs_speed(summary, quantity: str, *, road: str, road_class: str, ax):
    """Mean of ``quantity`` against speed, one line per controller (x sensors x uncertainty).

    Parameters
    ----------
    summary : pandas.DataFrame
        From :func:`suspensim.studies.summarise`.
    quantity : str
        E.g. ``"rms_acc"``.
    road, road_class : str
        The road group drawn (``road_class`` is ``""`` for a bump).
    ax : matplotlib Axes

    Returns
    -------
    ax
    """
    rows = summary[(summary["quantity"] == quantity) & (summary["road"] == road)
                   & (summary["road_class"] == road_class)]
    varying = [k for k in _LEVELS if summary[k].nunique() > 1] or ["controller"]
    for key, group in rows.groupby(varying, sort=False):
        group = group.sort_values("speed_kmh")
        label = " / ".join(map(str, key if isinstance(key, tuple) else (key,)))
        ax.plot(group["speed_kmh"], group["mean"], marker="o", label=label)
    title = road if not road_class else f"{road}, class {road_class}"
    ax.set_title(title)
    ax.set_xlabel("speed, km/h")
    ax.set_ylabel(f"mean {quantity}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return ax


def plot_boxes(table, quantity: str, *, uncertainty: str, ax):
    """Spread over the sampled cars of ``quantity``, one box per controller.

    ``table`` holds the rows of one condition (road, speed, sensors); ``uncertainty``
    selects the mass-uncertainty level drawn.
    """
    rows = table[(table["uncertainty"] == uncertainty) & (table["status"] == "ok")]
    labels, data = [], []
    for name, group in rows.groupby("controller", sort=False):
        labels.append(name)
        data.append(group[quantity].to_numpy())
    ax.boxplot(data, tick_labels=labels)
    ax.set_title(f"uncertainty {uncertainty}")
    ax.set_ylabel(quantity)
    ax.grid(True, axis="y", alpha=0.3)
    return ax


def _reference(table):
    """The condition of the boxplots: the study's first road, class, speed and sensors."""
    first = table.iloc[0]
    keys = ("road", "road_class", "speed_kmh", "sensors")
    mask = np.ones(len(table), dtype=bool)
    for k in keys:
        mask &= (table[k] == first[k]).to_numpy()
    return table[mask], {k: first[k] for k in keys}


def write_figures(out: Path, table, summary, metrics) -> list[Path]:
    """Metric-vs-speed and boxplot PNGs for every RMS metric of the study."""
    from matplotlib.figure import Figure

    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    written = []
    groups = summary[["road", "road_class"]].drop_duplicates().itertuples(index=False)
    groups = list(groups)
    ref, cond = _reference(table)
    levels = list(dict.fromkeys(table["uncertainty"]))
    for m in metrics:
        q = f"rms_{m}"
        fig = Figure(figsize=(5.0 * len(groups), 3.8), layout="constrained")
        axes = np.atleast_1d(fig.subplots(1, len(groups)))
        for ax, (road, road_class) in zip(axes, groups):
            plot_vs_speed(summary, q, road=road, road_class=road_class, ax=ax)
        path = figdir / f"{q}_vs_speed.png"
        fig.savefig(path, dpi=110)
        written.append(path)
        fig = Figure(figsize=(max(7.0, 4.5 * len(levels)), 4.0), layout="constrained")
        axes = np.atleast_1d(fig.subplots(1, len(levels)))
        for ax, level in zip(axes, levels):
            plot_boxes(ref, q, uncertainty=level, ax=ax)
        where = f"{cond['road']} {cond['road_class']} {cond['speed_kmh']:g} km/h, " \
                f"sensors {cond['sensors']}".replace("  ", " ")
        fig.suptitle(f"{q} over the sampled cars ({where})", fontsize="medium")
        path = figdir / f"{q}_boxplot.png"
        fig.savefig(path, dpi=110)
        written.append(path)
    return written


def _overview(summary, metrics):
    """Rows of mean RMS (and improvement over passive) per scenario, for people."""
    header = ["#", "controller", "road", "class", "km/h", "sensors", "uncertainty", "cars"]
    header += [f"RMS {m}" for m in metrics]
    rows = []
    for index, group in summary.groupby("scenario", sort=True):
        first = group.iloc[0]
        row = [str(index), first["controller"], first["road"], first["road_class"] or "-",
               f"{first['speed_kmh']:g}", first["sensors"], first["uncertainty"],
               f"{first['ok']}/{first['vehicles']}"]
        for m in metrics:
            r = group[group["quantity"] == f"rms_{m}"].iloc[0]
            cell = f"{r['mean']:.4g} ± {r['std']:.2g}"
            if np.isfinite(r["improvement_pct"]) and first["controller_name"] != "passive":
                cell += f" ({r['improvement_pct']:+.1f} %)"
            row.append(cell)
        rows.append(row)
    return header, rows


def write_study_md(out: Path, study, run, summary, figures) -> Path:
    """``study.md``: what was run, how to reproduce it, the results and the figures."""
    spec = study.spec
    sim = spec["simulation"]
    metrics = spec["outputs"]["metrics"]
    header, rows = _overview(summary, metrics)
    lines = [
        f"# Study: {spec['name']}", "",
        spec["description"] or "", "",
        f"- study hash (normalised file): `{study.hash}`",
        f"- scenarios: {len(study.scenarios)}; sampled cars per scenario: {sim['vehicles']} "
        f"(seed {sim['seed']}); chunks of {sim['chunk_size']} cars",
        f"- duration {sim['duration_s']:g} s after {sim['warmup_s']:g} s warm-up, "
        f"time step {sim['dt_s']:g} s (roads may override the durations)",
        f"- this invocation computed {run.computed} of {run.chunks} chunks "
        f"({run.skipped} found on disk) in {run.seconds:.1f} s",
        "",
        "Each cell: mean ± standard deviation over the cars that stayed stable and finite; "
        "in brackets the improvement over the passive car under the same conditions "
        "(positive is better, Table 4's sign). All percentiles are in `summary.csv`; every "
        "car is a row of `results.parquet`.", "",
        markdown_table(header, rows), "",
        "On each road and speed, every controller, sensor grade and uncertainty level meets "
        "the same sampled cars, road profile and unit noise draws (common random numbers); "
        "roads and speeds get independent streams spawned from the study seed.", "",
        "## Figures", "",
    ]
    lines += [f"![{p.stem}](figures/{p.name})" for p in figures]
    path = out / "study.md"
    path.write_text("\n".join(lines) + "\n")
    return path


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
@click.option("--json", "as_json", is_flag=True, help="Print what was done as JSON.")
def study_run(study_file, out_dir, resume, workers, scheduler, as_json):
    """Run every scenario of STUDY_FILE over its sampled cars and write the results.

    Without --workers or --scheduler it runs in this process (Dask is not imported).
    Finished chunks are on disk at once; after Ctrl-C or a crash, run again with --resume.

    \b
    Examples:
      suspensim study run examples/paper_section4.toml --out runs/paper
      suspensim study run examples/speed_sweep.toml --out runs/sweep --workers 2
      suspensim study run examples/speed_sweep.toml --out runs/sweep --resume
    """
    from ..studies import dask_client, load_study, read_results, run_study, study_status

    if workers is not None and scheduler is not None:
        raise click.UsageError("give --workers or --scheduler, not both")
    study_obj = load_study(study_file)
    out = Path(out_dir)
    initial = 0
    if resume and (out / "manifest.json").exists():
        status = study_status(out)
        initial = status["vehicles_done"] if status["hash"] == study_obj.hash else 0
    bar = None if as_json else _progress_bar(study_obj.total_vehicles, initial)
    progress = None if bar is None else bar.update
    try:
        if workers is None and scheduler is None:
            run = run_study(study_obj, out, resume=resume, progress=progress)
        else:
            with dask_client(workers=workers, scheduler=scheduler) as client:
                run = run_study(study_obj, out, resume=resume, client=client,
                                progress=progress)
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
    table = read_results(out)
    from ..studies import summarise

    summary = summarise(table, study_obj)
    figures = []
    if study_obj.spec["outputs"]["figures"]:
        figures = write_figures(out, table, summary, study_obj.spec["outputs"]["metrics"])
    md = write_study_md(out, study_obj, run, summary, figures)
    files = [*run.files, md, *figures]
    payload = {"out": str(out), "study_hash": study_obj.hash, "chunks": run.chunks,
               "computed": run.computed, "skipped": run.skipped, "vehicles": run.vehicles,
               "seconds": run.seconds, "vehicles_per_second": run.vehicles_per_second,
               "files": [str(p) for p in files]}
    text = [f"{study_obj.name}: {len(study_obj.scenarios)} scenarios x {study_obj.vehicles} "
            f"cars; computed {run.computed} of {run.chunks} chunks in {run.seconds:.1f} s"
            + (f" ({run.skipped} already on disk)" if run.skipped else "")]
    text += [f"wrote {p}" for p in files]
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
    from ..studies import read_results, study_status, summarise

    status = study_status(run_dir)
    study_obj = status["study"]
    table = read_results(run_dir, partial=True)
    if table.empty:
        raise SuspensionError(f"{run_dir}: no chunk finished yet (0 of {status['chunks']})")
    summary = summarise(table, study_obj)
    metrics = study_obj.spec["outputs"]["metrics"]
    state = "complete" if status["complete"] else "partial"
    head = (f"{status['name']} ({state}): {status['vehicles_done']} of {status['vehicles']} "
            f"cars, {status['chunks_done']} of {status['chunks']} chunks")
    if as_json:
        payload = {k: v for k, v in status.items() if k != "study"}
        payload["summary"] = json.loads(summary.to_json(orient="records"))
        click.echo(json.dumps(to_jsonable(payload), indent=2))
        return
    header, rows = _overview(summary, metrics)
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    lines = [head, "  ".join(h.ljust(w) for h, w in zip(header, widths))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    lines.append("mean ± std over the sampled cars; (improvement over passive, %)")
    click.echo("\n".join(lines))
