"""The Reacher on the command line: `learn --domain reacher`, its layouts and refusals."""

from __future__ import annotations

from pathlib import Path

import pytest

from ltl2pddl.app.cli import main
from ltl2pddl.app.domains import reacher_layout
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.errors import InputError

pytestmark = pytest.mark.pybullet


def test_learn_in_the_reacher_world_writes_the_rules(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["learn", "--domain", "reacher", "--controller", "ik", "--trajectories", "3",
                 "--max-steps", "15", "--workers", "1", "--out", str(tmp_path),
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "in reacher (seed 0, ik controller)" in out
    assert "goal of problem.pddl: GreenVisited() & YellowVisited()" in out
    model = LearnedModel.load(tmp_path / "model.json")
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
    (["--controller", "bfs"], "--controller bfs: reacher's operators are executed by ik"),
    (["--layout", "big"], "reacher layouts are default, a ball-layout seed N"),
    (["--policy", "nowhere.json"], "learned reaching policy is not shipped yet"),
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
