"""The Reacher end to end: plan on rules that name the precedences the formula does not,
execute with the reaching skills, read the world's labels, replan when a skill fails."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ltl2pddl.app.cli import main
from ltl2pddl.execution.follow import follow
from ltl2pddl.io.model_file import load_model, save_model
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from skills.reacher import Precedences
from skills.reacher.checks import true_model
from skills.reacher.controllers import IKPDController
from skills.reacher.world import ReacherWorld

pytestmark = [pytest.mark.pybullet, pytest.mark.engines]


@pytest.fixture
def model_file(tmp_path: Path) -> Path:
    """The paper's rules (green needs red, yellow needs blue) as a model file."""
    path = tmp_path / "model.json"
    save_model(true_model(Precedences.default()), path)
    return path


def test_run_visits_the_prerequisites_first_and_films_it(
        model_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    gif = tmp_path / "run.gif"
    assert main(["run", "--domain", "reacher", "--formula", "F(AtGreen() & F AtYellow())",
                 "--model", str(model_file), "--gif", str(gif), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "edge costs: the reaching policy's critic" in printed
    plan_line = next(line for line in printed.splitlines() if line.startswith("plan: "))
    assert "from fast-downward-opt" in plan_line
    plan = plan_line.split(": ", 2)[2].split(", ")
    assert len(plan) == 4  # the shortest way: both prerequisites, both targets
    assert plan.index("GoToRed()") < plan.index("GoToGreen()") < plan.index("GoToYellow()")
    assert plan.index("GoToBlue()") < plan.index("GoToYellow()")
    assert "instruction satisfied on the world's labels after 4 operators, 0 replans" in printed
    with Image.open(gif) as film:
        assert film.size == (320, 320)
        assert film.n_frames > 4


class FailsFirst:
    """The IK controller, except that the first reach applies no torque at all: that
    reach times out, the world restores itself, and the run must replan."""

    name = "fails-first"

    def __init__(self) -> None:
        self.inner = IKPDController()
        self.reaches = 0

    def begin(self, obs: dict[str, np.ndarray]) -> None:
        self.reaches += 1
        self.inner.begin(obs)

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return np.zeros(2) if self.reaches == 1 else self.inner.act(obs)


def test_a_failed_reach_is_seen_and_replanned(model_file: Path) -> None:

    model = load_model(model_file)
    controller = FailsFirst()
    with ReacherWorld(seed=0, controller=controller) as world:
        automaton = ltl_to_automaton(parse_formula("F(AtWhite() & F AtRed())", world.universe))
        result = follow(world, model, automaton, "fast-downward-opt", seed=0)
    assert result.accepted and result.replans == 1
    first = result.steps[0]
    assert first.surprise and not first.success  # seen on the labels, not assumed
    assert first.disturbed  # the ball was unlocked: the controller missed, not the rule
    assert [str(s.action) for s in result.steps[1:]] == ["GoToWhite()", "GoToRed()"]
    assert world.stats["effect_failed"] == 1 and controller.reaches == 3
