"""`ltl2pddl bench ...`: the benchmarks run from the installed package, with their options.

The cheap variants run in-process with tiny settings; the IPC input is a small domain
written here, since the IPC set is a benchmark input outside the project.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from ltl2pddl.app.cli import build_parser, main

SWITCHES = """(define (domain switches)
  (:requirements :strips :typing)
  (:types switch)
  (:predicates (on ?s - switch) (off ?s - switch))
  (:action turn-on :parameters (?s - switch)
    :precondition (off ?s) :effect (and (on ?s) (not (off ?s))))
  (:action turn-off :parameters (?s - switch)
    :precondition (on ?s) :effect (and (off ?s) (not (on ?s)))))
"""

PROBLEM = """(define (problem {name}) (:domain switches)
  (:objects {objects} - switch)
  (:init {init})
  (:goal (and {goal})))
"""

HEADER = "| data | learner | plans valid | held-out accuracy | model | transitions | learn (s) |"


def _ipc(root: Path) -> Path:
    """A folder of domain folders, as ``--ipc`` takes: one domain, two problems."""
    folder = root / "ipc" / "switches"
    folder.mkdir(parents=True)
    (folder / "domain.pddl").write_text(SWITCHES)
    for i, n in enumerate((2, 3), 1):
        names = [f"s{k}" for k in range(1, n + 1)]
        (folder / f"prob{i:02d}.pddl").write_text(PROBLEM.format(
            name=f"switches-{n}", objects=" ".join(names),
            init=" ".join(f"(off {s})" for s in names[:-1]) + f" (on {names[-1]})",
            goal=" ".join(f"(on {s})" for s in names[:-1]) + f" (off {names[-1]})"))
    (folder / "notes.txt").write_text("not a problem")
    (root / "ipc" / "README.md").write_text("folders without domain.pddl are not domains")
    return root / "ipc"


def _one_line_error(capsys: pytest.CaptureFixture[str], *words: str) -> None:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("ltl2pddl") and "error:" in err
    for word in words:
        assert word in err


def test_every_benchmark_takes_quick_out_seed_and_force() -> None:
    parser = build_parser()
    for what in ("planners", "routes", "learning", "skills", "blocks-learning",
                 "blocks-tasks", "reacher-learning", "reacher-tasks", "engines", "overhead",
                 "conjunctions"):
        args = parser.parse_args(["bench", what, "--quick", "--out", "x", "--seed", "3",
                                  "--force"])
        assert (args.quick, args.out, args.seed, args.force) == (True, "x", 3, True)


@pytest.mark.engines  # Fast Downward plans for the Room instructions and the IPC problems
def test_learning_with_an_ipc_folder_writes_the_table(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Plan validity comes first: Room plans executed in the world, IPC plans validated on
    the original domain."""
    ipc, out = _ipc(tmp_path), tmp_path / "out"
    code = main(["bench", "learning", "--quick", "--methods", "intersect",
                 "--trajectories", "30", "--room-tasks", "2", "--ipc", str(ipc),
                 "--domains", "room", "switches", "--learners", "intersect",
                 "--out", str(out)])
    assert code == 0
    lines = (out / "learning.md").read_text().splitlines()
    assert lines[0] == HEADER
    assert lines[2].startswith("| room (seed 0) | intersect | **2 of 2** | 100.0% | 3 rules, ")
    assert " literals | 3000 | " in lines[2]
    assert lines[3].startswith("| switches | intersect | **2 of 2** | 100.0% | 2 rules, "
                               "2 literals | ")
    assert len(lines) == 4
    printed = capsys.readouterr().out
    assert "\n".join(lines) in printed and "no --ipc" not in printed
    # the IPC folder is swept too (the tests' domains were not asked for)
    sweep = (out / "learning-pddl.csv").read_text().splitlines()[1:]
    assert {row.split(",")[0] for row in sweep} == {"ipc/switches"}


@pytest.mark.engines  # the Room plans
def test_learning_without_ipc_is_room_only_and_says_how_to_add_domains(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    argv = ["bench", "learning", "--domains", "room", "--methods", "intersect",
            "--room-seeds", "2", "--trajectories", "2", "--room-tasks", "1", "--seed", "5",
            "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "--ipc DIR" in printed.splitlines()[0]
    rows = (out / "learning.md").read_text().splitlines()[2:]
    assert [r.split(" | ")[0] for r in rows] == ["| room (seed 5)", "| room (seed 6)"]
    before = (out / "learning.md").read_text()
    assert main(argv) == 2  # refuses to replace the table, before any work
    _one_line_error(capsys, "--force")
    assert (out / "learning.md").read_text() == before


def test_learning_refuses_a_missing_ipc_folder_in_one_line(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["bench", "learning", "--ipc", str(tmp_path / "nowhere"),
                 "--out", str(out)]) == 2
    _one_line_error(capsys, "nowhere", "no such directory")
    assert main(["bench", "learning", "--domains", "room", "gripper", "--out", str(out)]) == 2
    _one_line_error(capsys, "gripper", "--ipc DIR")
    assert main(["bench", "learning", "--ipc", str(_ipc(tmp_path)), "--domains", "depot",
                 "--out", str(out)]) == 2
    _one_line_error(capsys, "depot", "switches")
    assert not out.exists()


def test_blocks_tasks_without_a_model_says_how_to_make_one(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    model = tmp_path / "missing" / "model.json"
    assert main(["bench", "blocks-tasks", "--model", str(model), "--out",
                 str(tmp_path / "out")]) == 2
    _one_line_error(capsys, str(model), "blocks-learning", "--quick")
    assert main(["bench", "blocks-tasks", "--quick", "--planner", "pyperplan", "--model",
                 str(model), "--out", str(tmp_path / "out")]) == 2  # before learning one
    _one_line_error(capsys, "pyperplan", "--costs unit")
    assert not model.exists() and not (tmp_path / "out").exists()


@pytest.mark.engines  # Fast Downward in forked calls
def test_overhead_prints_a_row_per_engine_and_size_and_keeps_what_it_wrote(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "bench"
    argv = ["bench", "overhead", "--quick", "--repeat", "1", "--out", str(out),
            "--engines", "fast-downward", "ltl2pddl-vi"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    rows = [line for line in (out / "overhead.md").read_text().splitlines()
            if line.startswith(("| fast-downward |", "| ltl2pddl-vi |"))]
    assert [row.split(" | ")[:2] for row in rows] == [
        ["| fast-downward", "room 3x3, 1 lock(s)"], ["| fast-downward", "room 4x4, 2 lock(s)"],
        ["| ltl2pddl-vi", "room 3x3, 1 lock(s)"], ["| ltl2pddl-vi", "room 4x4, 2 lock(s)"]]
    assert all("– (" not in row for row in rows), rows  # every cell solved both ways
    assert "of 4 cells" in printed
    assert main(argv) == 2  # not overwritten without --force
    assert "--force" in capsys.readouterr().err


@pytest.mark.engines  # Fast Downward
def test_conjunctions_solves_every_size_side_by_side_where_one_automaton_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "conjunctions", "--quick", "--out", str(tmp_path)]) == 0
    rows = [line.split(" | ") for line in (tmp_path / "conjunctions.md").read_text()
            .splitlines() if line.startswith("| ") and line[2].isdigit()]
    by = {(int(r[0][2:]), r[1]): r for r in rows}
    assert sorted(by) == [(n, e) for n in (2, 6, 12) for e in ("parallel", "single")]
    for n in (2, 6, 12):
        assert by[n, "parallel"][6] == "solved" and by[n, "parallel"][3] == str(3 * n)
    assert by[2, "single"][6] == by[6, "single"][6] == "solved"
    # Spot's 4096 states are refused, or, on a loaded machine, Spot runs out of the
    # benchmark's time first: one automaton fails either way, side by side solves
    assert by[12, "single"][6].startswith(("refused: over 2000", "timeout (Spot)"))



@pytest.mark.parametrize(("make", "words"), [
    (lambda root: root, ("no domain folders in it", "each with a domain.pddl")),
    (lambda root: _garbage(root), ("domain.pddl: not PDDL that unified-planning can read",)),
    (lambda root: _problemless(root), ("has a domain.pddl but no problem files",)),
    (lambda root: Path("/proc"), ("--ipc /proc: not a folder of PDDL domains",)),
])
def test_a_bad_ipc_folder_is_refused_before_rooms_rows(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], make: Any,
        words: tuple[str, ...]) -> None:
    """An empty folder, garbage PDDL, a domain without problems, ``/proc``: each was found
    only after Room's learning had run."""
    folder = make(tmp_path / "ipc")
    if folder != Path("/proc"):
        folder.mkdir(exist_ok=True)
    assert main(["bench", "learning", "--ipc", str(folder), "--out",
                 str(tmp_path / "out")]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("ltl2pddl: error: --ipc "), err
    assert all(word in err for word in words), err
    assert captured.out == "" and not (tmp_path / "out").exists()


def _garbage(root: Path) -> Path:
    (root / "dom").mkdir(parents=True)
    (root / "dom" / "domain.pddl").write_text("(define garbage")
    (root / "dom" / "p01.pddl").write_text("(define (problem p)")
    return root


def _problemless(root: Path) -> Path:
    (root / "dom").mkdir(parents=True)
    (root / "dom" / "domain.pddl").write_text(SWITCHES)
    return root
