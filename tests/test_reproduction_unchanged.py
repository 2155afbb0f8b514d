"""The default rerun gives, to the last digit, the pinned results.json.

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
    else:
        assert ours == before, f"{path}: {ours!r} != {before!r}"


@pytest.mark.slow
def test_default_reproduce_gives_the_pinned_results(tmp_path):
    reproduce(tmp_path)
    ours = json.loads((tmp_path / "results.json").read_text())
    before = json.loads(BEFORE.read_text())
    assert set(ours.pop("timings_s")) == set(before.pop("timings_s"))
    _assert_identical(ours, before)
