"""The Reacher's symbolic twin: its labels and operators without the arm.

``ReacherWorld`` as the symbolic layer sees it: ``reset`` starts with nothing visited and
the fingertip at no ball (a random start pose keeps clear of every ball), and ``GoToX()``
does what ``reacher_successor`` says, the true semantics the learned rules are checked
against. It lets the RL baselines, which need tens of thousands of operators, run
without a physics rollout per operator; ``skills.common.twin.FailingSkills`` adds the
skills' measured failure rate (``MEASURED_FAILURE_RATE``).
"""

from __future__ import annotations

from ltl2pddl.core.symbols import GroundAction, State, Universe
from ltl2pddl.core.world import ExecutionResult, WorldBase
from ltl2pddl.errors import expect_type
from skills.reacher.layout import Precedences
from skills.reacher.symbols import (
    ReacherLabels,
    at_atom,
    goal_colour,
    reacher_successor,
    reacher_universe,
    visited_atom,
)

MEASURED_FAILURE_RATE = 1 / 17_481
"""Operators of the learned policy that should have succeeded and did not, in PyBullet:
1 of 17,481 in the K = 100 data of ball layouts 0 and 4 (``ltl2pddl bench
reacher-learning``; every other failure there was a locked ball or the fingertip already
at the ball), and 0 of 450 in ``ltl2pddl bench skills --domain reacher``."""


class ReacherTwin(ReacherLabels, WorldBase):
    """Labels and operators of the Reacher under ``precedences`` (default: the paper's)."""

    def __init__(self, precedences: Precedences | None = None) -> None:
        expect_type(precedences, (Precedences, type(None)), "ReacherTwin: precedences")
        self.precedences = precedences if precedences is not None else Precedences.default()
        self._universe = reacher_universe()
        self.visited: frozenset[str] = frozenset()
        self.at: str | None = None

    @property
    def universe(self) -> Universe:
        return self._universe

    def reset(self, seed: int | None = None) -> State:
        """Every start is the same to the symbols: nothing visited, at no ball."""
        self.visited, self.at = frozenset(), None
        return self.labels()

    def execute(self, action: GroundAction) -> ExecutionResult:
        expect_type(action, GroundAction, "ReacherTwin.execute: action")
        after = reacher_successor(self.labels(), action, self.precedences)
        if after is None:
            return ExecutionResult(self.labels(), False)
        colour = goal_colour(action)
        assert visited_atom(colour) in after and at_atom(colour) in after
        self.visited, self.at = self.visited | {colour}, colour
        return ExecutionResult(after, True)
