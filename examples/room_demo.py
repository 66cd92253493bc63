"""The main demo: learn Room's hidden rules, plan past a lock with Fast Downward, walk it.

    python examples/room_demo.py [--seed 0] [--out out/room_demo]

1. A random high-level policy explores the Room world (K=50 trajectories).
2. The logic network learns the rules of FromTo and prints them in the paper's notation.
3. The rules become a PDDL domain; the task "visit a room behind a lock" becomes a
   problem; Fast Downward (through unified-planning) solves it, and the plan is
   validated by UP's PlanValidator.
4. The plan runs in the Room environment with the learned low-level controller (a DQN
   policy that sees the current room only); the route is drawn in the terminal and
   saved as a PNG.
5. The same rules follow an LTL instruction on the paper's counter-example layout:
   the automaton is compiled into the domain, the controller's Q-values price each
   FromTo in expected steps, and SymK finds the cheapest plan, which fetches a key the
   instruction never mentions; the learned controller walks it.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

from learners import learn_model
from ltl2pddl.app.domains import rooms_behind_locks
from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom, GroundAction, State, format_state
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.engines.solve import solve
from ltl2pddl.execution.plan import plan_task
from ltl2pddl.execution.replay import execute
from ltl2pddl.io.pddl_writer import model_to_up_problem, write_pddl
from ltl2pddl.io.plans import plan_to_ground_actions
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from skills.room import LearnedRoomController, RoomLayout, RoomWorld, render_ascii, render_png
from skills.room.costs import SCALE, learned_costs


def main(argv: list[str] | None = None) -> int:
    """The five parts in order, each printing its section; 1 as soon as one fails."""
    args = _parse_args(argv)
    out = Path(args.out)
    world = RoomWorld()
    data = _explore(world, args.trajectories, args.seed)
    model = _learn(data, args.seed)
    route = _plan_past_a_lock(world, model, args.seed, out)
    if route is None or not _walk(world, model, route, args.seed, out):
        return 1
    return ltl_instruction(model, out)


def _parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--trajectories", type=int, default=50)
    parser.add_argument("--out", default="out/room_demo")
    return parser.parse_args(argv)


def _explore(world: RoomWorld, trajectories: int, seed: int) -> Dataset:
    """Part 1: the random high-level policy's transitions, failed operators included."""
    print("== 1. exploring the Room world with a random policy")
    data = collect_dataset(world, trajectories, 100, seed=seed, progress=True)
    print(f"   {len(data)} transitions, {sum(not t.changed for t in data)} failed operators")
    return data


def _learn(data: Dataset, seed: int) -> LearnedModel:
    """Part 2: the rules, printed in the paper's notation."""
    print("\n== 2. learning the rules (logic network)")
    model = learn_model(data, seed=seed)
    for line in model.format_rules(kept=False).splitlines():
        print("   " + line)
    return model


@dataclass(frozen=True)
class _Route:
    """A checked plan from the start room to a room behind a lock."""

    start: str
    target: str
    goal: tuple[Atom, ...]
    plan: tuple[GroundAction, ...]


def _plan_past_a_lock(world: RoomWorld, model: LearnedModel, seed: int, out: Path
                      ) -> _Route | None:
    """Part 3: export the rules as PDDL with the goal "visit a room behind a lock" and let
    Fast Downward solve it (``None``: no plan)."""
    print("\n== 3. planning with Fast Downward on the exported PDDL")
    init = world.reset(seed=seed)
    start = next(a.args[0] for a in init if a.predicate == "At")
    target = rooms_behind_locks(init)[0]
    goal = (Atom("Visited", (target,)),)
    lock = min(a for a in init if a.predicate == "Lock")  # sets have no stable order
    print(f"   start in {start}; goal Visited({target}), behind a locked door "
          f"(e.g. {lock}); the goal never mentions a key")
    exported = model_to_up_problem(model, world.universe, init, goal, name="room-demo")
    write_pddl(exported, out / "domain.pddl", out / "problem.pddl", overwrite=True)
    result = solve(exported.problem, "fast-downward", timeout=60)
    if not result.solved:
        print(f"   no plan: {result.status} {result.message}")
        return None
    plan = tuple(plan_to_ground_actions(exported, result.plan))
    print(f"   plan ({len(plan)} operators, validated by UP's PlanValidator, "
          f"{result.seconds:.2f} s):")
    for step, action in enumerate(plan, 1):
        print(f"   {step:2d}. {action}")
    return _Route(start, target, goal, plan)


def _walk(world: RoomWorld, model: LearnedModel, route: _Route, seed: int, out: Path) -> bool:
    """Part 4: the plan executed by the room controllers and drawn; whether the goal was
    reached."""
    print("\n== 4. executing the plan with the learned room controller (DQN, 32x32 MLP)")
    walked = _execute_checked(world, model, route, seed)
    if walked is None:
        return False
    state, steps = walked
    reached = all(g in state for g in route.goal)
    print(f"   goal {'reached' if reached else 'NOT reached'} in {steps} low-level steps\n")
    print(render_ascii(world.layout, world, route=world.route))
    png = render_png(world, out / "route.png", route=world.route,
                     title=f"Plan to Visited({route.target}) from {route.start}")
    print(f"\nroute drawn in {png}; PDDL in {out}/domain.pddl and {out}/problem.pddl")
    return reached


def _execute_checked(world: RoomWorld, model: LearnedModel, route: _Route, seed: int
                     ) -> tuple[State, int] | None:
    """Each operator executed and compared with the model's prediction, a line each with
    the keys and doors it gained; the final state and the low-level steps taken
    (``None``: an outcome the model did not expect)."""
    state = world.reset(seed=seed)
    steps = 0
    for action in route.plan:
        expected = model.predict(state, action, world.universe)
        outcome = world.execute(action)
        steps += int(outcome.cost)
        gained = sorted(str(a) for a in outcome.state - state
                        if a.predicate in ("HasKey", "Connect") and a.args[-1] != route.start)
        note = f"  (+ {', '.join(gained)})" if gained else ""
        mark = "ok" if outcome.success and outcome.state == expected else "UNEXPECTED"
        print(f"   {action}: {mark}, {int(outcome.cost)} steps{note}")
        if mark != "ok":
            print(f"   expected {format_state(expected - state)}, got "
                  f"{format_state(outcome.state - state)}")
            return None
        state = outcome.state
    return state, steps


COUNTER_FORMULA = "F(At(r3) & F(At(r2) & F(At(r1) & F At(r4))))"
"""Visit r3, r2, r1, then r4, in that order (``At``, unlike ``Visited``, can become false,
so the formula orders the visits)."""


def ltl_instruction(model: LearnedModel, out: Path) -> int:
    """Part 5: the paper's counter-example, an instruction that never names the key."""
    print("\n== 5. an LTL instruction on the counter-example layout (same learned rules)")
    world = RoomWorld(RoomLayout.named("counterexample"))
    init = world.reset(seed=0)
    automaton = ltl_to_automaton(parse_formula(COUNTER_FORMULA, world.universe))
    controller = world.controller
    assert isinstance(controller, LearnedRoomController)
    costs = learned_costs(world, controller)
    product = compile_product(model, world.universe, init, automaton, name="counterexample",
                              costs=costs)
    task = plan_task(model, product, "symk-opt", timeout=60)
    if not task.solved:
        print(f"   no plan: {task.failure}")
        return 1
    plan = task.actions
    print(f"   {COUNTER_FORMULA}\n   r4 lies behind a red lock; the red key is in r8")
    expected = sum(costs(a) for a in plan) / SCALE
    print(f"   symk-opt plan ({len(plan)} operators, {expected:.0f} steps by the controller's "
          f"Q-values): {', '.join(map(str, plan))}")
    run = execute(world, automaton, plan, seed=0)
    verdict = "satisfied" if run.accepted else f"NOT satisfied ({run.failure})"
    print(f"   walked by the learned controller in {len(world.route) - 1} steps")
    png = render_png(world, out / "counterexample.png", route=world.route,
                     title="Visit r3, r2, r1, then r4")
    print(f"   executed: formula {verdict} on the world's labels; route in {png}")
    return 0 if run.accepted else 1


if __name__ == "__main__":
    sys.exit(main())
