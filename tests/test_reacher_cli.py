"""The Reacher on the command line: `learn --domain reacher`, its layouts and refusals."""

from __future__ import annotations

from pathlib import Path

import pytest

from ltl2pddl.app.cli import main
from ltl2pddl.app.domains import reacher_layout
from ltl2pddl.errors import InputError
from ltl2pddl.io.model_file import load_model

pytestmark = pytest.mark.pybullet


def test_learn_in_the_reacher_world_writes_the_rules(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["learn", "--domain", "reacher", "--controller", "ik", "--trajectories", "3",
                 "--max-steps", "15", "--workers", "1", "--out", str(tmp_path),
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "in reacher (seed 0, ik controller)" in out
    assert "goal of problem.pddl: GreenVisited() & YellowVisited()" in out
    model = load_model(tmp_path / "model.json")
    assert {r.operator for r in model.rules} <= {
        "GoToRed", "GoToGreen", "GoToBlue", "GoToYellow", "GoToWhite"}
    assert "(:action gotored" in (tmp_path / "domain.pddl").read_text().lower()


def test_reacher_layouts_are_named_and_checked() -> None:
    assert reacher_layout(None) == reacher_layout("default") == (0, "paper")
    assert reacher_layout("7") == (7, "paper")
    assert reacher_layout("dag-3") == (3, "random")
    with pytest.raises(InputError, match="got 'dag-'"):
        reacher_layout("dag-")


@pytest.mark.parametrize("extra, message", [
    (["--controller", "bfs"],
     "--controller bfs: reacher's operators are executed by learned or ik"),
    (["--layout", "big"], "reacher layouts are default, a ball-layout seed N"),
    (["--policy", "nowhere.json"], "nowhere.json"),
    (["--policy", "skills/room/data/room_dqn.json"], "room_dqn.json"),
])
def test_bad_reacher_options_are_refused_before_any_work(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str],
        message: str) -> None:
    out = tmp_path / "out"
    assert main(["learn", "--domain", "reacher", *extra, "--out", str(out), "--quiet"]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists() or not any(out.iterdir())


def test_nothing_disturbs_the_reacher(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                      ) -> None:
    assert main(["run", "--domain", "reacher", "--formula", "F AtGreen()", "--disturb", "0.5",
                 "--model", str(tmp_path / "m.json"), "--controller", "ik"]) == 2
    assert "--disturb: nothing moves the Reacher's balls" in capsys.readouterr().err
    assert not (tmp_path / "m.json").exists()


def test_bench_skills_reacher_prints_both_controllers_and_writes_the_table(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "skills", "--domain", "reacher", "--trials", "6", "--chains", "2",
                 "--layouts", "2", "--out", str(tmp_path), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "learned (SAC+HER):" in printed and "IK + PD fallback:" in printed
    assert "single reaches: 6/6 succeeded" in printed
    table = (tmp_path / "reacher_skills.md").read_text()
    rows = [line for line in table.splitlines() if line.startswith("| learned")]
    assert rows and "| 6/6 (100.0%) |" in rows[0] and "| 2/2 (100.0%) |" in rows[0]
    assert main(["bench", "skills", "--domain", "reacher", "--trials", "6", "--out",
                 str(tmp_path)]) == 2  # never overwritten without --force
    assert "already exists" in capsys.readouterr().err
    assert main(["bench", "skills", "--domain", "reacher", "--blocked", "3", "--out",
                 str(tmp_path / "other")]) == 2
    assert "--blocked and --key-trials for --domain room" in capsys.readouterr().err


def test_train_skill_reacher_saves_a_policy_the_cli_runs_with(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """2000 steps is far too few to reach (the exit status says so), but the file is
    written, loads, is refused as a target without --force, and drives the world."""
    from skills.reacher.policy_file import read_reacher_description

    out = tmp_path / "reacher.json"
    assert main(["train-skill", "--domain", "reacher", "--steps", "2000", "--skill-trials",
                 "4", "--out", str(out), "--quiet"]) == 1
    captured = capsys.readouterr()
    assert "single reaches: " in captured.out and "chains of five: " in captured.out
    assert "below the marks (97% of reaches, 95% of chains)" in captured.err
    assert {p.name for p in tmp_path.iterdir()} == {"reacher.json", "reacher.pt"}
    assert read_reacher_description(out)["skill"]["steps"] == 2000
    assert main(["train-skill", "--domain", "reacher", "--steps", "2000", "--out",
                 str(out)]) == 2
    assert "already exist" in capsys.readouterr().err
    assert main(["learn", "--domain", "reacher", "--policy", str(out), "--trajectories", "1",
                 "--max-steps", "3", "--workers", "1", "--out", str(tmp_path / "learned"),
                 "--quiet"]) == 0
    assert "learned controller" in capsys.readouterr().out


@pytest.mark.engines  # Fast Downward plans every task
def test_bench_reacher_tasks_follows_every_family_and_keeps_the_small_model_apart(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, model = tmp_path / "out", tmp_path / "none" / "model.json"
    assert main(["bench", "reacher-tasks", "--model", str(model), "--out", str(out)]) == 2
    assert "ltl2pddl bench reacher-learning" in capsys.readouterr().err
    assert main(["bench", "reacher-tasks", "--quick", "--tasks", "1", "--model", str(model),
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "learning a small one first" in printed and not model.exists()
    rows = (out / "reacher_tasks.md").read_text().splitlines()[2:]
    assert [r.split(" | ")[:3] for r in rows] == [
        [f"| {family}", "1", "1 (100%)"] for family in ("sequential", "or_sequential",
                                                          "recursive")]
    lines = (out / "reacher_tasks.csv").read_text().splitlines()
    assert lines[0].startswith("family,formula,seed,accepted") and len(lines) == 4
    assert all("At" in line for line in lines[1:])
