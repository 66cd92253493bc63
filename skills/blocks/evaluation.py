"""How reliable the blocks skills are: trials from random states where the precondition holds.

A trial draws a random start (towers included), brings the world into a state where
the operator's precondition holds with the same skills (a Place or PutOnTable trial
first picks a random clear block; if that set-up pick fails the start is redrawn and
not counted), then runs the operator once. Success is the world's own check: the
labels after the skill are exactly the operator's effect, nothing else disturbed.
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass

from tqdm.auto import tqdm

from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.errors import EngineError, UnknownName
from skills.blocks.pybullet_world import BulletBlocksWorld

OPERATORS = ("Pick", "Place", "PutOnTable")


@dataclass(frozen=True)
class SkillReport:
    operator: str
    controller: str
    trials: int
    successes: int
    mean_sim_steps: float
    mean_seconds: float

    @property
    def rate(self) -> float:
        return self.successes / self.trials if self.trials else 0.0


def _prepare(world: BulletBlocksWorld, operator: str, rng: random.Random) -> bool:
    """Bring the world to a state where ``operator`` has a grounding that applies."""
    world.reset(rng.randrange(2**31))
    if operator == "Pick":
        return True
    picks = world.local_actions()
    return world.execute(rng.choice(picks)).success


def _draw(world: BulletBlocksWorld, operator: str, rng: random.Random) -> GroundAction:
    options = [a for a in world.local_actions() if a.operator == operator]
    return rng.choice(options)


def skill_trials(world: BulletBlocksWorld, operator: str, trials: int = 100, seed: int = 0,
                 progress: bool = False) -> SkillReport:
    """Run ``trials`` executions of ``operator`` from random applicable states."""
    if operator not in OPERATORS:
        raise UnknownName(f"unknown blocks operator {operator!r}; one of {', '.join(OPERATORS)}")
    rng = random.Random(seed)
    successes = 0
    steps = 0
    seconds = 0.0
    bar = tqdm(total=trials, desc=f"{operator} ({world.controller.name})", disable=not progress,
               unit="trial")
    done = attempts = 0
    while done < trials:
        attempts += 1
        if attempts > 5 * trials + 10:
            raise EngineError(f"{operator} trials: the {world.controller.name} controller "
                              f"could not even pick a block to set up {attempts - 1} starts; "
                              "is the policy trained?")
        if not _prepare(world, operator, rng):
            continue
        action = _draw(world, operator, rng)
        start, before = time.perf_counter(), world.steps
        result = world.execute(action)
        seconds += time.perf_counter() - start
        steps += world.steps - before
        successes += result.success
        done += 1
        bar.update()
    bar.close()
    return SkillReport(operator, world.controller.name, trials, successes, steps / trials,
                       seconds / trials)
