"""A report one can skim: summary first, headings in words, the sampling behind each verdict."""

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from suspensim.cli import main
from suspensim.metrics import improvement

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_report_opens_with_one_table_of_every_finding_and_its_verdict(short_reproduction):
    out = short_reproduction[0]
    text = (out / "report.md").read_text()
    found = json.loads((out / "results.json").read_text())["findings"]
    sections = re.findall(r"^## (.+)$", text, flags=re.M)
    assert sections[0] == "Summary of the findings"
    summary = text.split("## Summary of the findings", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in summary.splitlines() if re.match(r"^\| \d+ \|", line)]
    assert len(rows) == len(found)
    for row, f in zip(rows, found):
        assert f"**{f['verdict']}**" in row
        assert row.split("|")[2].strip() != f["id"]  # the claim in words, not its key
    # no heading is a bare key
    for heading in re.findall(r"^### \d+\. (.+?):", text, flags=re.M):
        assert " " in heading


def test_each_sampled_verdict_gives_its_95_percent_interval(short_run):
    """The acceleration verdict's interval, recomputed by hand from the per-car RMS."""
    from suspensim.reproduction import findings, report_markdown, tables

    tabs = tables(short_run)
    text = report_markdown(short_run, tabs, findings(short_run, tabs), [])
    widths = []
    for c in ("C", "B"):
        base = short_run.random[c]["Passive control"]
        for m in ("LQR", "FSLQR", "PID"):
            r = short_run.random[c][m]
            ok = r.ok & base.ok
            per_car = improvement(r.rms["acc"][ok], base.rms["acc"][ok])
            widths.append(1.959964 * np.std(per_car, ddof=1) / np.sqrt(ok.sum()))
    row = next(line for line in text.splitlines() if "cuts the body acceleration" in line
               and line.startswith("| 3 |"))
    assert f"± {max(widths):.1f} points at most" in row
    assert "none: more cars can only raise a maximum" in text
    assert "can change with `--samples`" in text


def test_table3_and_table4_share_one_header_style(short_reproduction):
    out = short_reproduction[0]
    pattern = re.compile(r"^(swsc|dtlc|acc)_(C|B)_(ours|paper|exact|std|p05|p95)$")
    for name in ("table3.csv", "table4.csv"):
        with open(out / name, newline="") as f:
            header = next(csv.reader(f))
        assert header[0] == "method"
        assert all(pattern.match(h) for h in header[1:]), name


def test_study_help_names_only_example_files_that_exist(capsys):
    for argv in (["study", "--help"], ["study", "run", "--help"]):
        with pytest.raises(SystemExit):
            main(argv)
        names = re.findall(r"examples/[\w.]+\.toml", capsys.readouterr().out)
        assert names
        for name in names:
            assert (ROOT / name).is_file(), name


def _run_example(name):
    done = subprocess.run([sys.executable, str(ROOT / "examples" / name)], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.slow
def test_quickstart_labels_exact_and_simulated_columns():
    out = _run_example("quickstart.py")
    header = out.splitlines()
    i = next(k for k, line in enumerate(header) if line.startswith("controller"))
    assert header[i + 1].split() == ["exact", "exact", "exact", "exact", "simulated"]
    assert "no sampling error" in out


def test_beyond_the_paper_says_where_each_law_wins_and_loses():
    import importlib.util

    spec = importlib.util.spec_from_file_location("beyond", ROOT / "examples"
                                                  / "beyond_the_paper.py")
    beyond = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(beyond)
    fslqr = {"cost": 0.15, "worst": 0.152, "aw": 0.127, "decay": 0.36}
    h2 = {"cost": 0.136, "worst": 0.138, "aw": 0.104, "decay": 0.06}
    text = beyond.in_words("h2", h2, fslqr)
    wins, losses = text.split("; loses on ")
    assert "the paper's cost" in wins and "weighted acceleration" in wins
    assert "decay" in losses and "decay" not in wins
    same = beyond.in_words("robust", fslqr, fslqr)
    assert same.endswith("wins on nothing; loses on nothing.")
