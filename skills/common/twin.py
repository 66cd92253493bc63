"""Skills that fail at a measured rate: how a symbolic world stands in for a simulated one.

The RL baselines need tens of thousands of operator executions, and in PyBullet each is a
physics rollout. Their curves therefore run on the domain's symbolic *twin*: the true
semantics (``skills.reacher.twin.ReacherTwin``, ``skills.blocks.BlocksWorld``), with
each skill that would succeed failing with the probability measured for the learned
skills in the simulator. A failure changes nothing, as a failed skill in the simulator
is rolled back (``ltl2pddl.core.world.ExecutionResult``), so the twin is the simulated
world as the symbolic layer sees it, minus its cost.
"""

from __future__ import annotations

import random
from collections.abc import Mapping

from ltl2pddl.core.symbols import GroundAction, State, Universe
from ltl2pddl.core.world import ExecutionResult, SymbolicWorld, WorldBase
from ltl2pddl.errors import InputError, expect_float, expect_int


class FailingSkills(WorldBase):
    """``world`` with every successful operator turned into a failure with probability
    ``failure_rate``, drawn from its own stream (``seed``; ``reset(seed)`` reseeds it, so
    an episode is reproducible from its seed alone). ``failure_rate`` is one rate for
    every operator, or a rate per operator name (an operator not named never fails)."""

    def __init__(self, world: SymbolicWorld, failure_rate: float | Mapping[str, float],
                 seed: int = 0) -> None:
        self.world = world
        if isinstance(failure_rate, Mapping):
            self.rates: dict[str, float] | None = {
                str(name): _rate(rate, f"FailingSkills: failure rate of {name}")
                for name, rate in failure_rate.items()}
            self.failure_rate = max(self.rates.values(), default=0.0)
        else:
            self.rates = None
            self.failure_rate = _rate(failure_rate, "FailingSkills: failure_rate")
        self._rng = random.Random(expect_int(seed, "FailingSkills: seed", 0))
        self.injected = 0
        """Operators made to fail (some of which would have failed anyway)."""

    @property
    def universe(self) -> Universe:
        return self.world.universe

    def reset(self, seed: int | None = None) -> State:
        if seed is not None:
            self._rng = random.Random(f"failing-skills:{seed}")
        return self.world.reset(seed)

    def labels(self) -> State:
        return self.world.labels()

    def local_actions(self) -> list[GroundAction]:
        return self.world.local_actions()

    def all_actions(self) -> list[GroundAction]:
        return self.world.all_actions()

    def execute(self, action: GroundAction) -> ExecutionResult:
        """With probability ``failure_rate`` the skill fails without running. An operator
        that would have failed anyway looks the same (labels unchanged, failure), so a
        skill that would succeed fails with exactly that probability, and nothing needs
        undoing."""
        rate = (self.failure_rate if self.rates is None
                else self.rates.get(action.operator, 0.0))
        if rate and self._rng.random() < rate:
            self.injected += 1
            return ExecutionResult(self.world.labels(), False, disturbed=True)
        return self.world.execute(action)

    def close(self) -> None:
        self.world.close()


def _rate(value: object, what: str) -> float:
    rate = expect_float(value, what, 0.0)
    if rate > 1.0:
        raise InputError(f"{what} must lie in [0, 1], got {value!r}")
    return rate
