"""``suspensim reproduce``: rerun the paper's section 4 and write tables, figures, report."""

from __future__ import annotations

from pathlib import Path

import click

from . import cli
from ._common import emit, stdout_is_terminal

__all__ = ["reproduce_cmd"]


@cli.command("reproduce")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results",
              show_default=True, help="Directory for tables, figures and report.md.")
@click.option("--samples", type=click.IntRange(min=1), default=200, show_default=True,
              help="Sampled cars of the Monte Carlo over the mass ranges.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Monte Carlo seed.")
@click.option("--json", "as_json", is_flag=True, help="Print the written files as JSON.")
def reproduce_cmd(out_dir, samples, seed, as_json):
    """Rerun section 4: bump and random roads (B, C at 35 km/h), four controllers,
    sensor noise and mass uncertainty; write table3.csv, table4.csv, figures, report.md.

    \b
    Example:
      suspensim reproduce --out results
    """
    from ..reproduction import reproduce

    say = None if as_json or not stdout_is_terminal() else (lambda msg: click.echo(msg, err=True))
    written = reproduce(Path(out_dir), samples=samples, seed=seed, log=say)
    emit({"out": str(out_dir), "files": [str(p) for p in written]}, as_json,
         "\n".join(f"wrote {p}" for p in written))
