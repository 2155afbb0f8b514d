"""Rerun the paper's section 4 and write Tables 3-4, Figures 3-9, results.json and report.md."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from .._checks import SuspensionError
from .findings import FINDINGS, Finding, Verdict, findings
from .markdown import report_markdown
from .results import results_record, write_csv, write_json
from .run import ReproductionRun, ReproductionSettings, run_reproduction
from .tables import (
    TABLE3_FIELDS,
    TABLE4_FIELDS,
    ReproductionTables,
    pooled_rms,
    table3_rows,
    table4_rows,
    tables,
)

__all__ = [
    "reproduce",
    "ReproductionSettings",
    "ReproductionRun",
    "run_reproduction",
    "ReproductionTables",
    "tables",
    "table3_rows",
    "table4_rows",
    "pooled_rms",
    "TABLE3_FIELDS",
    "TABLE4_FIELDS",
    "Finding",
    "Verdict",
    "FINDINGS",
    "findings",
    "report_markdown",
]


def reproduce(out_dir: Path, *, samples: int = 200, seed: int = 0,
              log: Callable[[str], None] | None = None, **options) -> list[Path]:
    """Rerun the paper's section 4 and write its tables, figures and a report.

    Parameters
    ----------
    out_dir : Path
        Directory to write into (created if missing).
    samples, seed : int
        Monte Carlo cars and seed.
    log : callable, optional
        Called with one line per stage (progress).
    **options
        Further :class:`ReproductionSettings` fields (e.g. ``random_duration_s``).

    Returns
    -------
    list of Path
        The files written: table3.csv, table4.csv, bump.csv, results.json, the figures
        fig3..fig9 (PNG) and report.md.

    Raises
    ------
    SuspensionError
        Bad settings, or ``out_dir`` is a file.
    """
    allowed = set(ReproductionSettings.__dataclass_fields__) - {"samples", "seed"}
    unknown = set(options) - allowed
    if unknown:
        raise SuspensionError(f"unknown reproduction option(s) {sorted(unknown)}; allowed: "
                              f"{', '.join(sorted(allowed))}")
    settings = ReproductionSettings(samples=samples, seed=seed, **options)
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise SuspensionError(f"out_dir must be a directory; {str(out_dir)!r} is a file",
                              argument="out_dir")
    say = log or (lambda msg: None)
    clock = time.perf_counter()
    run = run_reproduction(settings, say)
    tabs = tables(run)
    found = findings(run, tabs)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = [write_csv(out_dir / "table3.csv", TABLE3_FIELDS, tabs.table3),
               write_csv(out_dir / "table4.csv", TABLE4_FIELDS, tabs.table4),
               write_csv(out_dir / "bump.csv", tabs.bump[0].keys(), tabs.bump)]
    say("drawing Figures 3-9")
    # matplotlib is loaded only when figures are drawn, so that importing the package is light
    from .figures import write_figures

    figure_clock = time.perf_counter()
    figures = write_figures(run, out_dir)
    timings = {**run.timings, "figures_s": time.perf_counter() - figure_clock,
               "total_s": time.perf_counter() - clock}
    files = [p.name for p in written + figures] + ["results.json", "report.md"]
    written.append(write_json(out_dir / "results.json",
                              results_record(run, tabs, found, timings, files)))
    written += figures
    path = out_dir / "report.md"
    path.write_text(report_markdown(run, tabs, found, figures))
    written.append(path)
    say(f"done in {timings['total_s']:.1f} s")
    return written
