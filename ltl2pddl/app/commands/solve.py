"""``ltl2pddl solve``: plan for an LTL instruction on a learned model (or ``--pddl``, the
user's own PDDL), check the plan both ways, write the product and the plan."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments, pddl_commands, reports
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError, TimeUp
from ltl2pddl.io.files import atomic_write_text, file_set

if TYPE_CHECKING:
    from unified_planning.plans import SequentialPlan

    from ltl2pddl.compile.product import ProductProblem
    from ltl2pddl.core.symbols import GroundAction
    from ltl2pddl.core.world import SymbolicWorld
    from ltl2pddl.execution.plan import PlannedTask
    from ltl2pddl.ltl import Automaton
    from ltl2pddl.ltl.formula import Formula
from ltl2pddl.app.options import (
    add_instruction_options,
    add_pddl_input,
    controller_argument,
    seed_argument,
    semantics_and_encoding,
)
from ltl2pddl.app.worlds import (
    automaton_of,
    formula_of,
    model_files,
    model_in_world,
    remove_owned,
    warn_order,
)

SOLVE_OUTPUTS = ("domain.pddl", "problem.pddl", "plan.txt")


def _solve(args: argparse.Namespace) -> int:
    """Plan for an instruction on a learned model: compile the product, solve, check both
    ways, print the plan with the automaton's states, optionally execute it. With
    ``--pddl``, on the user's own PDDL problem (``pddl_commands.solve_pddl``)."""
    if args.pddl:
        for option in ("execute", "domain", "layout"):
            if getattr(args, option):
                raise InputError(f"--{option} applies to a learned model (--model); a PDDL "
                                 f"problem has its own start state and no world to execute in")
        return pddl_commands.solve_pddl(args, model_files)
    if args.formula is None:
        raise InputError("--formula is required with --model")
    if args.no_goal:
        raise InputError("--no-goal applies to --pddl: a learned model's task has no goal "
                         "but the formula")
    registry.engine(args.planner)  # an unknown name now; whether it is installed below
    out = arguments.output_dir(args.out, "--out") if args.out else None
    if out is not None:
        arguments.refuse_existing(out, SOLVE_OUTPUTS, args.force)
    with model_in_world(args) as (model, domain_name, world):
        formula = formula_of(args, world)  # a typo answered before the planners' imports
        registry.require(args.planner)  # a missing engine is reported before any work
        from ltl2pddl.compile.product import compile_product
        from ltl2pddl.engines.status import PlanStatus
        from ltl2pddl.execution.plan import plan_task

        init = world.reset(seed=args.seed)
        # --timeout bounds the whole task: Spot's translation, the product's compilation
        # and the planner each get what is left of it.
        started = time.monotonic()
        deadline = started + args.timeout
        try:
            automaton = automaton_of(formula, args, seconds=args.timeout)
            if time.monotonic() > deadline:  # Spot kept to it; our minimisation may not have
                raise TimeUp(_late_automaton(automaton))
            product = compile_product(model, world.universe, init, automaton,
                                      name=f"{domain_name}-ltl", deadline=deadline)
        except TimeUp as stop:
            print(f"{args.planner}: timeout after {time.monotonic() - started:.1f} s ({stop})")
            return 3
        print(f"formula ({args.semantics}): {formula}")
        warn_order(formula, model)
        print(f"{reports.automaton_line(automaton)}, product adds {product.sync_actions} sync "
              f"actions")
        left = deadline - time.monotonic()
        if left <= 0:
            print(reports.no_time_to_plan(args.planner, started, args.timeout))
            if out is not None:
                _write_product(product, formula, out, args.force, None)
            return 3
        task = plan_task(model, product, args.planner, timeout=left)
        if not task.solved:
            print(f"{args.planner}: {task.status} after {task.seconds:.1f} s ({task.message})")
            if out is not None:
                _write_product(product, formula, out, args.force, None)
            # 1: the task has no plan; 3: the engine failed or ran out of time or memory
            return 1 if task.status is PlanStatus.UNSOLVABLE else 3
        _print_plan(task, automaton)
        if out is not None:
            _write_product(product, formula, out, args.force,
                           task.result.plan if task.result is not None else None)
        if args.execute:
            return _execute_plan(world, automaton, task.actions, args.seed, domain_name)
    return 0


def _late_automaton(automaton: Automaton) -> str:
    """Why the time was up after the automaton was built."""
    from ltl2pddl.compile.timeouts import size_advice

    states = len(automaton.states)
    return f"the time was up while building the automaton ({states} states)" \
        f"{size_advice(states)}"


def _write_product(product: ProductProblem, formula: Formula, out: Path, force: bool,
                   plan: SequentialPlan | None) -> None:
    """The product's PDDL and, if there is one, its plan, as one set (``file_set``),
    written once the planner has answered: a full disk costs the files, not the answer,
    which is printed already."""
    from ltl2pddl.io.pddl_writer import write_pddl
    from ltl2pddl.io.plans import plan_to_pddl_text

    names = SOLVE_OUTPUTS if plan is not None else SOLVE_OUTPUTS[:2]
    with file_set(out, names, overwrite=force) as stage:
        write_pddl(product.exported, stage / "domain.pddl", stage / "problem.pddl",
                   comment=f"ltl2pddl product for: {formula}")
        if plan is not None:
            atomic_write_text(stage / "plan.txt", plan_to_pddl_text(product.exported, plan))
    if plan is None:  # no old plan beside the new PDDL
        remove_owned(out, [out / "plan.txt"])
    print(f"product PDDL written to {out}/domain.pddl and {out}/problem.pddl")
    if plan is not None:
        print(f"plan written to {out}/plan.txt (a plan of domain.pddl and problem.pddl)")


def _print_plan(task: PlannedTask, automaton: Automaton) -> None:
    """The checked plan, one operator a line, with the automaton state after it."""
    assert task.replay is not None  # a solved task has been replayed
    states = task.replay.automaton_states
    print(f"{task.planner}: plan of {len(task.actions)} operators in {task.seconds:.1f} s, "
          f"validated by UP's PlanValidator and by replay through the automaton")
    print(f"   {'start':<20} automaton {reports.state_name(automaton, states[0])}")
    for step, (action, q) in enumerate(zip(task.actions, states[1:], strict=True), 1):
        accept = "  (accepting)" if q in automaton.accepting else ""
        print(f"{step:3d}. {str(action):<20} automaton {reports.state_name(automaton, q)}{accept}")


def _execute_plan(world: SymbolicWorld, automaton: Automaton,
                  plan: tuple[GroundAction, ...], seed: int, domain_name: str) -> int:
    """Run the plan in the world; the formula is judged on the labels the world produces."""
    from ltl2pddl.execution.replay import execute

    run = execute(world, automaton, plan, seed=seed)
    verdict = "satisfied" if run.accepted else f"NOT satisfied ({run.failure})"
    print(f"executed in the {domain_name} world: formula {verdict} on the observed labels")
    return 0 if run.accepted else 1


def add_parser(sub: Any) -> None:
    solve = sub.add_parser("solve", help="plan for an LTL instruction on a learned model or "
                           "on a PDDL domain and problem")
    add_pddl_input(solve, "model.json written by `learn`")
    solve.add_argument("--formula", default=None,
                       help="LTL over the domain's atoms, e.g. 'F(Visited(r3) & F Visited(r4))' "
                       "or 'F(car-at(car1,port2) & F aboard(car2))' (with --pddl, optional "
                       "when the problem has PDDL3 constraints)")
    solve.add_argument("--planner", default="fast-downward",
                       help="one of " + ", ".join(registry.names()) + " (default: %(default)s)")
    semantics_and_encoding(solve, "co-safe LTL (default: a satisfying finite prefix) or LTLf "
                           "(finite traces, so G constraints hold along the whole plan)")
    solve.add_argument("--domain", default=None, help="world (default: the model's)")
    solve.add_argument("--layout", default=None, help="layout (default: the model's)")
    seed_argument(solve, "seed of the start state")
    solve.add_argument("--timeout", type=arguments.positive_seconds, default=60.0,
                       help="seconds for the whole task, a hard limit: Spot's translation, "
                       "the product's compilation and the planner")
    add_instruction_options(solve)
    solve.add_argument("--out", default=None, help="write the product PDDL and the plan here "
                       "(with --pddl: the plan, in the original domain's actions)")
    solve.add_argument("--force", action="store_true", help="replace existing outputs")
    solve.add_argument("--execute", action="store_true",
                       help="run the plan in the world and check the formula on its labels")
    controller_argument(solve)
    solve.set_defaults(func=_solve)
