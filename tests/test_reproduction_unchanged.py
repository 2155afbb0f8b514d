"""The default rerun gives, to the last digit, the results.json of the code before the move."""

import json
from pathlib import Path

import pytest

from suspensim.reproduction import reproduce

BEFORE = Path(__file__).parent / "data" / "reproduce_results_before_reorganisation.json"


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
def test_default_reproduce_gives_the_results_of_before(tmp_path):
    reproduce(tmp_path)
    ours = json.loads((tmp_path / "results.json").read_text())
    before = json.loads(BEFORE.read_text())
    assert set(ours.pop("timings_s")) == set(before.pop("timings_s"))
    _assert_identical(ours, before)
