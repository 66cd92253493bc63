"""Value iteration with a stochastic model, beside the determinised PDDL route.

    python examples/stochastic_vi.py [--slip 0.2] [--runs 500]

Room doors "slip": a FromTo that could succeed fails with probability ``--slip``
(the agent is put back, as for any failed operator). The learner estimates the
success probability of each rule from the data; value iteration plans over the
product MDP and returns a policy. We then run that policy in the slippery world
many times and compare its simulated success rate and mean number of operators with
the values VI computed. Beside it: the determinised route (most likely outcome per
rule, exported to PDDL, Fast Downward), executed open-loop and with replanning after
every surprise.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys

from learners import learn_model
from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import GroundAction, State
from ltl2pddl.core.world import ExecutionResult
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.engines.vi.mdp import VIResult, value_iteration
from ltl2pddl.execution.plan import plan_task
from ltl2pddl.ltl import Automaton, ltl_to_automaton, parse_formula
from skills.room import RoomLayout, RoomWorld

FORMULA = "F(At(r3) & F(At(r2) & F(At(r1) & F At(r4))))"


class SlipperyRoomWorld(RoomWorld):
    """Room whose operators fail at random even when they could work."""

    def __init__(self, slip: float, seed: int, layout: RoomLayout | None = None) -> None:
        super().__init__(layout)
        self.slip, self.rng = slip, random.Random(seed)

    def execute(self, action: GroundAction) -> ExecutionResult:
        snapshot = self.env.get_snapshot()
        result = super().execute(action)
        if result.success and self.rng.random() < self.slip:
            self.env.set_snapshot(snapshot)
            return ExecutionResult(self.labels(), False, result.cost)
        return result


def step(world: SlipperyRoomWorld, automaton: Automaton, q: int, action: GroundAction
         ) -> tuple[State, int]:
    """One operator in the world, the automaton reading the label it leaves. A failed
    operator (a slip) restored the world and is not a step of the trace, so the automaton
    does not read it, as in ``ltl2pddl.execution.replay`` and ``follow``."""
    outcome = world.execute(action)
    return outcome.state, automaton.step(q, outcome.state) if outcome.success else q


def policy_run(world: SlipperyRoomWorld, automaton: Automaton, vi: VIResult,
               horizon: int) -> int | None:
    """Operators until VI's policy satisfies the instruction, or None within ``horizon``."""
    state = world.reset(seed=0)
    q = automaton.step(automaton.initial, frozenset(state))
    for steps in range(1, horizon + 1):
        state, q = step(world, automaton, q, vi.policy[(q, state)])
        if q in automaton.accepting:
            return steps
    return None


def open_loop_run(world: SlipperyRoomWorld, automaton: Automaton,
                  plan: tuple[GroundAction, ...]) -> bool:
    """Every operator of the plan in turn, whatever happens: does the instruction hold?"""
    state = world.reset(seed=0)
    q = automaton.step(automaton.initial, frozenset(state))
    for action in plan:
        state, q = step(world, automaton, q, action)
    return q in automaton.accepting


def replanning_run(model: LearnedModel, world: SlipperyRoomWorld, horizon: int) -> int | None:
    """Follow FD's plan on the determinised product, replanning after each surprise."""
    state = world.reset(seed=0)
    automaton = ltl_to_automaton(parse_formula(FORMULA, world.universe))
    q = automaton.step(automaton.initial, frozenset(state))
    steps = 0
    while steps < horizon:
        product = compile_product(model, world.universe, state, automaton, start=q)
        task = plan_task(model, product, "fast-downward", timeout=30)
        if not task.solved:
            return None
        for action in task.actions:
            expected = model.predict(state, action, world.universe)
            state, q = step(world, automaton, q, action)
            steps += 1
            if q in automaton.accepting:
                return steps
            if state != expected or steps >= horizon:
                break
    return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slip", type=float, default=0.2)
    parser.add_argument("--runs", type=int, default=500)
    parser.add_argument("--horizon", type=int, default=60)
    args = parser.parse_args(argv)
    layout = RoomLayout.named("counterexample")

    data = collect_dataset(SlipperyRoomWorld(args.slip, 1), 50, 100, seed=0)
    model = learn_model(data, seed=0, progress=False)
    print(f"learned from {len(data)} slippery transitions (slip = {args.slip}):")
    for line in model.format_rules(kept=False).splitlines():
        print("   " + line)

    world = SlipperyRoomWorld(args.slip, 2, layout)
    init: State = world.reset(seed=0)
    automaton = ltl_to_automaton(parse_formula(FORMULA, world.universe))
    vi = value_iteration(model, world.universe, init, automaton)
    print(f"\nvalue iteration: {vi.status}, {vi.expanded} product states, "
          f"expected operators {vi.value:.2f}, P(success) {vi.success_probability:.3f}, "
          f"P(success within {args.horizon}) {vi.success_within(args.horizon):.3f}")

    runs = [policy_run(world, automaton, vi, args.horizon) for _ in range(args.runs)]
    lengths = [n for n in runs if n is not None]
    rate = len(lengths) / args.runs
    print(f"VI policy, {args.runs} simulated runs: success {rate:.3f}, mean operators "
          f"{statistics.mean(lengths):.2f} (computed {vi.value:.2f})")

    product = compile_product(model, world.universe, init, automaton)
    task = plan_task(model, product, "fast-downward", timeout=60)
    if not task.solved:
        print(f"determinised PDDL + Fast Downward: no plan: {task.failure}")
        return 1
    plan = task.actions
    open_loop = sum(open_loop_run(world, automaton, plan) for _ in range(args.runs))
    print(f"determinised PDDL + Fast Downward: plan of {len(plan)} operators; open-loop "
          f"success {open_loop / args.runs:.3f} (expected {(1 - args.slip) ** len(plan):.3f})")
    replans = [replanning_run(model, world, args.horizon) for _ in range(min(args.runs, 50))]
    done = [r for r in replans if r is not None]
    print(f"determinised PDDL with replanning after each surprise, {len(replans)} runs: "
          f"success {len(done) / len(replans):.3f}, mean operators {statistics.mean(done):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
