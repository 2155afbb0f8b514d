"""The default rerun gives the pinned results.json: every number to 1e-9 (it was to the last
digit until a NumPy/SciPy release moved the last bits), everything else exactly.

The pin was made from the code before the reorganisation of issue 10 (which changed no
number) and made again, on purpose, when issue 11 changed what the defaults compute:
continuous-time RMS, sensor noise as a density through the sensors' low-pass, each car
starting in its loop's stationary state, FSLQR-family descriptions with their weights'
source. A change of a default that moves a number must regenerate it the same way,
saying why in the commit.
"""

import json
from pathlib import Path

import pytest

from suspensim.reproduction import reproduce

BEFORE = Path(__file__).parent / "data" / "reproduce_results.json"


def _assert_identical(ours, before, path="results"):
    assert type(ours) is type(before), path
    if isinstance(before, dict):
        assert list(ours) == list(before), path
        for key in before:
            _assert_identical(ours[key], before[key], f"{path}.{key}")
    elif isinstance(before, list):
        assert len(ours) == len(before), path
        for i, (a, b) in enumerate(zip(ours, before)):
            _assert_identical(a, b, f"{path}[{i}]")
    elif isinstance(before, float):
        # to the last digits that NumPy's and SciPy's releases leave alone: a new release
        # moves the last bit of an LQR gain (-36635.777781836056 for ...04 with numpy
        # 2.4.6 / scipy 1.17.1), which no change of ours does by less than 1e-9
        # k3 + k4 is the cancellation of two gains of about 470 N s/m: to 1e-9 of them
        small = 1e-6 if path.endswith("k3_plus_k4") else 1e-300
        assert ours == pytest.approx(before, rel=1e-9, abs=small), \
            f"{path}: {ours!r} != {before!r}"
    else:
        assert ours == before, f"{path}: {ours!r} != {before!r}"


@pytest.mark.slow
def test_default_reproduce_gives_the_pinned_results(tmp_path):
    reproduce(tmp_path)
    ours = json.loads((tmp_path / "results.json").read_text())
    before = json.loads(BEFORE.read_text())
    assert set(ours.pop("timings_s")) == set(before.pop("timings_s"))
    _assert_identical(ours, before)
