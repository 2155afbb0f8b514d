"""Metrics: improvement over passive (Table 4's sign) and the limit checks."""

import math

import numpy as np
import pytest

from suspensim.signals import METRICS
from suspensim.metrics import improvement, improvement_table, within_limits


def test_improvement_sign_convention_of_table4():
    # Table 3, class C: acceleration LQR 0.1364 vs passive 0.8065 -> better, positive
    assert improvement(0.1364, 0.8065) == pytest.approx(100 * (0.8065 - 0.1364) / 0.8065)
    assert improvement(0.1364, 0.8065) > 0
    # SWSc LQR 0.2285 vs passive 0.1774 -> worse, negative (Table 4 prints -28.76)
    assert improvement(0.2285, 0.1774) == pytest.approx(-28.80, abs=0.01)
    assert improvement(0.5, 0.5) == 0.0
    out = improvement(np.array([1.0, 2.0, 3.0]), np.array([2.0, 2.0, 2.0]))
    np.testing.assert_allclose(out, [50.0, 0.0, -50.0])
    assert isinstance(improvement(1.0, 2.0), float)
    assert math.isnan(improvement(0.0, 0.0))


def test_within_limits():
    assert within_limits(0.99, 0.5)
    assert not within_limits(1.0, 0.5)  # travel reaches z_max
    assert not within_limits(0.2, 1.2)  # the tyre leaves the road
    assert within_limits(np.array([0.1, 0.9]), np.array([0.3, 0.2]))
    assert not within_limits(np.array([0.1, 1.1]), np.array([0.3, 0.2]))
    assert isinstance(within_limits(0.1, 0.1), bool)


def test_improvement_table():
    rms_by = {"passive": {"swsc": 0.2, "dtlc": 0.1, "acc": 0.8, "force": 0.0},
              "fslqr": {"swsc": 0.25, "dtlc": 0.08, "acc": 0.16, "force": 700.0}}
    table = improvement_table(rms_by)
    assert set(table["fslqr"]) == {"swsc", "dtlc", "acc"}
    assert table["fslqr"]["swsc"] == pytest.approx(-25.0)
    assert table["fslqr"]["dtlc"] == pytest.approx(20.0)
    assert table["fslqr"]["acc"] == pytest.approx(80.0)
    assert table["passive"] == {"swsc": 0.0, "dtlc": 0.0, "acc": 0.0}
    assert METRICS == ("swsc", "dtlc", "acc", "force")
