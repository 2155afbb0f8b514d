"""How the findings and report.md write numbers and metric names."""

from __future__ import annotations

import math

__all__ = ["METRIC_NAMES", "fmt_number", "fmt_percent"]

#: The metrics of the tables as the prose names them.
METRIC_NAMES = {"swsc": "SWSc", "dtlc": "DTLc", "acc": "acceleration"}


def fmt_number(x: float | None, digits: int = 4) -> str:
    """``x`` to ``digits`` significant digits, "n/a" for a missing or non-finite value."""
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def fmt_percent(x: float | None) -> str:
    """A signed percentage to one decimal, "n/a" for a missing or non-finite value."""
    return "n/a" if x is None or not math.isfinite(x) else f"{x:+.1f} %"
