"""`ltl2pddl experiments`: the sweep runs every part, and Ctrl-C half-way then a second
run gives the CSVs an uninterrupted run gives."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ltl2pddl.app.cli import main

SMALL = ["experiments", "--quick", "--tasks", "1", "--quiet"]
"""The quick sweep on one task per family: 2 jobs of ours (a data budget each), 6 of the
baselines."""


def test_an_interrupted_sweep_resumes_to_the_uninterrupted_csvs(tmp_path: Path) -> None:
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert main([*SMALL, "--out", str(whole), "--workers", "1"]) == 0
    ours = (whole / "ours.csv").read_text().splitlines()
    assert ours[0].startswith("domain,method,seed,family,split,task,formula,steps")
    assert {line.split(",")[1] for line in ours[1:]} == {"ours-ltl2pddl-vi"}
    baselines = (whole / "baselines.csv").read_text().splitlines()
    assert {line.split(",")[1] for line in baselines[1:]} == {"q-learning", "qrm"}
    # the log-spaced grid: the first checkpoints lie well below 500 operators
    with (whole / "baselines.csv").open(newline="") as handle:
        counts = {int(row["steps"]) for row in csv.DictReader(handle)}
    assert counts >= {0, 25, 50, 100, 200}
    summary = (whole / "summary.md").read_text().splitlines()
    assert summary[0].startswith("| domain | family | ours-ltl2pddl-vi: data to 90% |")
    table = summary[2:summary.index("")]
    assert [row.split(" | ")[1] for row in table] == ["or_sequential", "recursive", "sequential"]
    spent = summary.index(next(line for line in summary if line.startswith("Operators to solve")))
    assert summary[spent + 2].startswith("| domain | family | tasks | ours-ltl2pddl-vi: "
                                         "operators to solve them (solved) |")
    assert "Planner timeouts in our method's episodes: 0 of 12 (0%)." in summary
    assert (whole / "reacher.png").read_bytes()[:4] == b"\x89PNG"
    assert (whole / "reacher_generalisation.png").read_bytes()[:4] == b"\x89PNG"

    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    run = subprocess.Popen([sys.executable, "-m", "ltl2pddl.app.cli", *SMALL, "--out",
                            str(cut), "--workers", "1"], env=env, stderr=subprocess.PIPE,
                           text=True)
    jobs = cut / "jobs"
    deadline = time.monotonic() + 120
    while not (list(jobs.glob("*.csv")) if jobs.exists() else []):
        assert run.poll() is None and time.monotonic() < deadline, "finished before Ctrl-C"
        time.sleep(0.05)
    # Frozen, the sweep cannot finish between our count and the Ctrl-C, however loaded
    # the machine is: the signal waits, pending, and lands in the job the sweep is in.
    run.send_signal(signal.SIGSTOP)
    frozen = len(list(jobs.glob("*.csv")))
    assert 1 <= frozen < 8, "the sweep finished before Ctrl-C"
    run.send_signal(signal.SIGINT)
    run.send_signal(signal.SIGCONT)
    _, err = run.communicate(timeout=60)
    assert run.returncode == 130 and "interrupted by SIGINT" in err
    finished = len(list(jobs.glob("*.csv")))
    assert frozen <= finished < 8 and not (cut / "baselines.csv").exists()

    assert main([*SMALL, "--out", str(cut), "--workers", "2"]) == 0
    for name in ("ours.csv", "baselines.csv"):
        assert (cut / name).read_bytes() == (whole / name).read_bytes(), name


def test_one_part_runs_alone_and_the_report_shows_what_there_is(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*SMALL, "--out", str(tmp_path), "--workers", "1", "--parts", "ours"]) == 0
    assert (tmp_path / "ours.csv").exists() and not (tmp_path / "baselines.csv").exists()
    printed = capsys.readouterr().out
    assert "ours: 2 jobs run, 0 finished before" in printed and "baselines:" not in printed
    summary = (tmp_path / "summary.md").read_text().splitlines()
    assert summary[0] == ("| domain | family | ours-ltl2pddl-vi: data to 90% | "
                          "ours-ltl2pddl-vi: unseen, final success |")
    assert (tmp_path / "reacher.png").read_bytes()[:4] == b"\x89PNG"


def test_an_unknown_part_is_refused_with_the_known_ones(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main([*SMALL, "--out", str(tmp_path), "--parts", "qlearning"])
    assert "invalid choice: 'qlearning'" in capsys.readouterr().err
