"""Hostile command lines: out-of-range numbers, wrong paths and conflicting options are
refused in one line before any work, ``--force`` leaves no stale output, and ``plan.txt``
is a plan of the written domain that other PDDL tools read."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest
from unified_planning.io import PDDLReader

from ltl2pddl.app.cli import main
from ltl2pddl.app.commands import run as run_command
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.io.model_file import save_model
from skills.recording import FrameRecorder


@pytest.fixture(scope="module")
def model_file(room_model: LearnedModel, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("model") / "model.json"
    save_model(room_model, path)
    return path


def _usage_error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """argparse's refusal: exit 2 and one error line, which points to --help."""
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ltl2pddl ") and "--help`)" in err[0], err
    return err[-1]


def _error(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[str, str]:
    """A project error: exit 2 and one ``ltl2pddl: error:`` line; (stderr, stdout)."""
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ltl2pddl: error: "), captured.err
    return lines[0], captured.out


LEARN = ["learn", "--domain", "room", "--trajectories", "2", "--method", "intersect",
         "--quiet"]
SOLVE = ["solve", "--formula", "F Visited(r2)"]
RUN = ["run", "--domain", "room", "--formula", "F Visited(r2)", "--planner", "fast-downward"]


# ------------------------------------------------------------------------ numbers

@pytest.mark.parametrize(("argv", "option", "allowed"), [
    (["learn", "--out", "x", "--seed", "-1"], "--seed", "from 0 to 4294967295"),
    (["learn", "--out", "x", "--seed", str(2**32)], "--seed", "from 0 to 4294967295"),
    (["learn", "--out", "x", "--seed", "1.5"], "--seed", "expected an integer"),
    (["solve", "--model", "m", "--formula", "true", "--timeout", "inf"], "--timeout", "finite"),
    (["solve", "--model", "m", "--formula", "true", "--timeout", "nan"], "--timeout", "finite"),
    (["solve", "--model", "m", "--formula", "true", "--timeout", "0"], "--timeout", "above 0"),
    (["solve", "--model", "m", "--formula", "true", "--timeout", "-5"], "--timeout", "above 0"),
    (["learn", "--out", "x", "--trajectories", "0"], "--trajectories", "from 1 to 100000"),
    (["learn", "--out", "x", "--trajectories", "1000000000"], "--trajectories",
     "from 1 to 100000"),
    (["learn", "--out", "x", "--workers", "0"], "--workers", "from 1 to 256"),
    (["learn", "--out", "x", "--workers", "-2"], "--workers", "from 1 to 256"),
    (["learn", "--out", "x", "--epochs", "0"], "--epochs", "from 1"),
    (["learn", "--out", "x", "--conjunctions", "0"], "--conjunctions", "from 1"),
    (["learn", "--out", "x", "--max-steps", "0"], "--max-steps", "from 1"),
    (["learn", "--out", "x", "--local-probability", "1.5"], "--local-probability",
     "probability from 0 to 1"),
    (["run", "--formula", "true", "--max-replans", "-1"], "--max-replans", "from 0 to 1000"),
    (["run", "--formula", "true", "--disturb", "nan"], "--disturb", "finite"),
    (["train-skill", "--steps", "0"], "--steps", "from 2000"),
    (["bench", "engines", "--tasks", "0"], "--tasks", "from 1"),
    (["bench", "planners", "--memory-mb", "0"], "--memory-mb", "from 64"),
    (["bench", "skills", "--trials", "0"], "--trials", "from 1"),
    (["bench", "blocks-tasks", "--disturb", "-0.1"], "--disturb", "from 0 to 1"),
])
def test_numbers_out_of_range_are_refused_by_argparse(
        argv: list[str], option: str, allowed: str, capsys: pytest.CaptureFixture[str]) -> None:
    line = _usage_error(argv, capsys)
    assert f"argument {option}" in line and allowed in line, line


def test_the_largest_seed_is_accepted(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                      ) -> None:
    assert main([*LEARN, "--seed", str(2**32 - 1), "--out", str(tmp_path)]) == 0
    assert "seed 4294967295" in capsys.readouterr().out
    assert (tmp_path / "model.json").exists()


# ------------------------------------------------------------------------ paths

def test_learn_out_that_is_a_file_is_refused_before_collecting(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "out"
    target.write_text("mine\n")
    started = time.perf_counter()
    err, out = _error([*LEARN, "--out", str(target)], capsys)
    assert "--out" in err and "is a file" in err
    assert "collecting" not in out and time.perf_counter() - started < 5
    assert target.read_text() == "mine\n"


def test_outputs_under_system_trees_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    err, _ = _error([*LEARN, "--out", "/proc/self/ltl2pddl"], capsys)
    assert "/proc is not a place for outputs" in err
    err, _ = _error(["train-skill", "--out", "/sys/reach.zip"], capsys)
    assert "/sys is not a place for outputs" in err


def test_output_file_that_is_a_folder_is_refused(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    err, _ = _error(["train-skill", "--out", str(tmp_path)], capsys)
    assert "is a folder; it must be a file name" in err


def test_output_under_a_file_is_refused(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "plain").write_text("")
    err, _ = _error([*LEARN, "--out", str(tmp_path / "plain" / "sub")], capsys)
    assert "is a file, not a folder" in err


def test_an_output_name_taken_by_a_folder_is_refused(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "model.json").mkdir()
    err, out = _error([*LEARN, "--out", str(tmp_path), "--force"], capsys)
    assert "folders named model.json" in err and "collecting" not in out


def test_unwritable_out_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """The permission bits do not stop root (CI runs as root), so the operating system's
    answer for the locked folder is given here: what matters is what the command does
    with a no."""
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    access = os.access
    monkeypatch.setattr(os, "access", lambda path, mode, **kw: (
        False if Path(path) == locked and mode & os.W_OK else access(path, mode, **kw)))
    err, out = _error([*LEARN, "--out", str(locked / "run")], capsys)
    assert "not writable" in err and "collecting" not in out


def test_model_that_is_a_folder_or_missing_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err, _ = _error([*SOLVE, "--model", str(tmp_path)], capsys)
    assert "--model" in err and "is a folder, not a file" in err
    err, _ = _error([*SOLVE, "--model", str(tmp_path / "none.json")], capsys)
    assert "no such file" in err
    err, out = _error([*RUN, "--model", str(tmp_path)], capsys)
    assert "is a folder, not a file" in err and "learning" not in out


def test_run_recordings_are_checked_before_the_run(
        tmp_path: Path, model_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    film = tmp_path / "film"
    film.write_text("")
    err, out = _error([*RUN, "--model", str(model_file), "--frames", str(film)], capsys)
    assert "--frames" in err and "is a file" in err and "plan" not in out
    err, out = _error([*RUN, "--model", str(model_file), "--gif", str(tmp_path)], capsys)
    assert "--gif" in err and "is a folder" in err and "plan" not in out


# ------------------------------------------------------------------------ conflicts

def test_run_refuses_critic_costs_with_a_planner_without_costs_before_learning(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = tmp_path / "model.json"
    err, out = _error(["run", "--domain", "blocks", "--formula", "F On(red,blue)",
                       "--planner", "pyperplan", "--costs", "critic", "--model", str(model)],
                      capsys)
    assert "pyperplan cannot minimise action costs" in err
    assert "learning" not in out and not model.exists()


def test_misspelt_engines_get_the_nearest_name_before_any_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err, _ = _error([*RUN, "--planner", "fast-downwrd"], capsys)
    assert "did you mean fast-downward?" in err
    err, out = _error(["bench", "planners", "--quick", "--out", str(tmp_path),
                       "--engines", "symk-op"], capsys)
    assert "did you mean symk-opt?" in err and "learning" not in out
    err, out = _error(["bench", "routes", "--quick", "--out", str(tmp_path),
                       "--engines", "fastdownward-opt"], capsys)
    assert "did you mean fast-downward-opt?" in err
    err, out = _error(["bench", "engines", "--quick", "--out", str(tmp_path),
                       "--engines", "fast-downward", "pyperplam"], capsys)
    assert "did you mean pyperplan?" in err and not list(tmp_path.iterdir())


def test_bench_blocks_tasks_refuses_conflicting_costs_before_any_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err, out = _error(["bench", "blocks-tasks", "--quick", "--out", str(tmp_path),
                       "--planner", "pyperplan", "--costs", "critic"], capsys)
    assert "pyperplan cannot minimise action costs" in err and "learning" not in out


# ------------------------------------------------------------------------ --force

def test_force_removes_old_frames_and_keeps_other_files(tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    frames.mkdir()
    for i in range(75):
        (frames / f"frame_{i:04d}.png").write_bytes(b"old")
    (frames / "notes.txt").write_text("mine")
    recorder = FrameRecorder()
    recorder.add(np.zeros((20, 20, 3)), repeat=2)
    run_command._write_recording(recorder, world=object(), accepted=True,  # type: ignore[arg-type]
                         gif=None, frames=frames, force=True)
    names = sorted(p.name for p in frames.iterdir())
    assert names == ["frame_0000.png", "frame_0001.png", "notes.txt"]
    assert (frames / "frame_0000.png").read_bytes() != b"old"


@pytest.mark.engines
def test_force_rerun_leaves_no_old_plan_beside_new_pddl(
        tmp_path: Path, model_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    base = ["solve", "--model", str(model_file), "--out", str(tmp_path), "--planner",
            "fast-downward"]
    assert main([*base, "--formula", "F Visited(r2)"]) == 0
    assert (tmp_path / "plan.txt").exists()
    before = (tmp_path / "domain.pddl").read_text()
    main([*base, "--force", "--formula", "false"])  # no plan: plan.txt must go
    capsys.readouterr()
    assert (tmp_path / "domain.pddl").exists() and (tmp_path / "problem.pddl").exists()
    assert not (tmp_path / "plan.txt").exists()
    assert (tmp_path / "domain.pddl").read_text() != before


# ------------------------------------------------------------------------ plan.txt

@pytest.mark.engines
def test_plan_txt_is_a_plan_of_the_written_domain(
        tmp_path: Path, model_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", "--model", str(model_file), "--out", str(tmp_path),
                 "--formula", "F(Visited(r3) & F Visited(r2))",
                 "--planner", "fast-downward"]) == 0
    capsys.readouterr()
    reader = PDDLReader()
    problem = reader.parse_problem(str(tmp_path / "domain.pddl"),
                                   str(tmp_path / "problem.pddl"))
    plan = reader.parse_plan(problem, str(tmp_path / "plan.txt"))
    from unified_planning.shortcuts import PlanValidator

    with PlanValidator(problem_kind=problem.kind) as validator:
        assert validator.validate(problem, plan).status.name == "VALID"
    text = (tmp_path / "plan.txt").read_text().splitlines()
    assert all(line.startswith("(") for line in text[:-1])
    assert text[-1] == f"; cost = {len(text) - 1} (unit cost)"
