"""Improvement over passive (Table 4's sign) and the limit checks."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["improvement", "within_limits", "improvement_table"]


def improvement(value, passive):
    """Improvement over passive in %, positive when smaller (Table 4's convention).

    >>> round(improvement(0.1364, 0.8065), 2)
    83.09
    """
    value = np.asarray(value, dtype=float)
    passive = np.asarray(passive, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 100.0 * (passive - value) / passive
    return float(out) if out.ndim == 0 else out


def within_limits(peak_swsc, peak_dtlc) -> bool:
    """True when the travel stays inside z_max and the tyre never leaves the road.

    SWSc < 1 means |zs - zu| < z_max; DTLc < 1 means the dynamic tyre load is smaller
    than the static one, so the wheel keeps contact.
    """
    return bool(np.all(np.asarray(peak_swsc) < 1.0) and np.all(np.asarray(peak_dtlc) < 1.0))


def improvement_table(rms_by_controller: Mapping[str, Mapping[str, float]],
                      baseline: str = "passive") -> dict[str, dict[str, float]]:
    """Improvement over ``baseline`` of each metric, for each controller."""
    base = rms_by_controller[baseline]
    return {name: {k: improvement(v[k], base[k]) for k in v if k in base and k != "force"}
            for name, v in rms_by_controller.items()}
