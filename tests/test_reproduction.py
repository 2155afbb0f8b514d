"""Tests of ``reproduce``: every file written and listed, bad calls refused."""

import json

import pytest

from suspensim import SuspensionError
from suspensim.reproduction import reproduce

FIGURES = ("fig3_bump_swsc.png", "fig4_bump_dtlc.png", "fig5_bump_acc.png",
           "fig6_road_profiles.png", "fig7_random_swsc.png", "fig8_random_dtlc.png",
           "fig9_random_acc.png")


def test_every_file_is_written_and_listed(short_reproduction):
    out, paths, messages = short_reproduction
    names = {p.name for p in paths}
    assert names == {"table3.csv", "table4.csv", "bump.csv", "results.json", "report.md",
                     *FIGURES}
    assert all(p.parent == out and p.stat().st_size > 0 for p in paths)
    for name in FIGURES:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert set(json.loads((out / "results.json").read_text())["files"]) == names
    assert any("bump" in m for m in messages) and messages[-1].startswith("done in")


def test_timings_cover_every_stage(short_reproduction):
    timings = json.loads((short_reproduction[0] / "results.json").read_text())["timings_s"]
    assert list(timings) == ["random_roads_s", "bump_s", "optimised_fslqr_s", "figures_s",
                             "total_s"]
    assert timings["total_s"] >= sum(v for k, v in timings.items() if k != "total_s") > 0


def test_bad_reproduce_calls_are_refused(tmp_path):
    with pytest.raises(SuspensionError, match=r"unknown reproduction option\(s\) \['speed'\]"):
        reproduce(tmp_path, samples=1, speed=3)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(SuspensionError, match="out_dir must be a directory; .* is a file"):
        reproduce(blocker, samples=1)
