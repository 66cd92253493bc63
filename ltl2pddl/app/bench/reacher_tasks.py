"""End to end in PyBullet: random LTL tasks over the Reacher's At atoms, planned, executed.

For each of the paper's three families (sequential, OR of sequences, recursive), samples
``tasks`` instructions over the five non-monotone atoms ``AtRed()`` .. ``AtWhite()`` (the
Visited atoms never become false, so they could not order anything) and follows each
from its own random start pose with ``ltl2pddl.execution.follow``: plan on the learned
model, execute with the reaching skills, let the automaton read the simulator's labels,
replan on surprises. The formulas never mention the precedences (green needs red, yellow
needs blue); the learned rules make the plans respect them. Edge costs are the reaching
policy's critic (``costs="unit"`` for plan length); the planner is optimal by default,
since the Reacher's products are small enough for its search to be instant. Prints the
success rate and the mean operators, replans and wall time per task; writes
``reacher_tasks.{md,csv}``. The model is the one ``ltl2pddl bench reacher-learning``
writes; a quick run learns a small one where it is missing.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app.bench import common
from ltl2pddl.app.bench.common import BenchOptions
from ltl2pddl.app.bench.task_runs import (
    check_options,
    follow_families,
    model_or_small,
    refuse_outputs,
    worst_rate,
    write_outputs,
)
from ltl2pddl.app.options import COUNT

if TYPE_CHECKING:
    from ltl2pddl.core.model import LearnedModel

SUCCESS_RATE = 0.95
"""Every family must be satisfied this often for the benchmark to pass (exit 0)."""


@dataclass(frozen=True)
class ReacherTasksOptions(BenchOptions):
    tasks: int = 50
    """Tasks per family."""
    model: Path = Path("out/reacher/model.json")
    layout: str = "default"
    """The world's ``--layout`` (balls and precedences); the model must have been learned
    in a world with the same precedences."""
    learn_trajectories: int | None = None
    """Where ``model`` is missing: learn a small one from this many short trajectories and
    keep it beside the tables, never at ``model`` (``None``: refuse, and say how to make
    it)."""
    planner: str = "fast-downward-opt"
    controller: str = "learned"
    costs: str = "critic"
    """``critic`` (the reaching policy's cost-to-go) or ``unit`` (shortest plan)."""


QUICK = ReacherTasksOptions(tasks=3, learn_trajectories=8)
"""Three tasks per family, and a small model learned first where there is none (a minute)."""

QUICK_MAX_STEPS = 30
"""Operators per trajectory of a quick run's small model."""


def outputs(options: ReacherTasksOptions) -> tuple[Path, Path]:
    return options.out / "reacher_tasks.md", options.out / "reacher_tasks.csv"


def _model(options: ReacherTasksOptions) -> LearnedModel:
    from ltl2pddl.app.bench.reacher_learning import collect, learn

    k = options.learn_trajectories
    return model_or_small(
        options.model,
        options.out / f"reacher_tasks_model_{options.layout}_k{k}_seed{options.seed}.json",
        "reacher-learning", k,
        lambda: learn(collect(options.layout, k or 1, QUICK_MAX_STEPS, options.seed,
                              controller=options.controller, progress=False),
                      options.layout, options.seed),
        f"{k} trajectories of at most {QUICK_MAX_STEPS} operators in PyBullet")


def run(options: ReacherTasksOptions = ReacherTasksOptions()) -> int:
    """Follow the sampled tasks, print and write the table; exit 1 if a family is
    satisfied less than 95% of the time."""
    from ltl2pddl.app.domains import reacher_critic_costs, reacher_layout, reacher_world
    from ltl2pddl.execution.follow import tasks_table

    check_options(options.tasks, options.planner, options.costs)
    reacher_layout(options.layout)  # a bad layout is named before any work
    table_path, csv_path = outputs(options)
    refuse_outputs((table_path, csv_path), options.force)
    model = _model(options)
    from skills.reacher.layout import COLOURS  # after refusals: PyBullet is slow to import
    from skills.reacher.symbols import at_atom

    world = reacher_world(options.layout, controller=options.controller)
    try:
        costs = reacher_critic_costs(world, None) if options.costs == "critic" else None
        print(f"world: layout {options.layout}, {options.controller} controller; planner "
              f"{options.planner}, {options.costs} costs")
        records = follow_families(world, model, [at_atom(c) for c in COLOURS], options.tasks,
                                  options.planner, options.seed, costs)
    finally:
        world.close()
    table = tasks_table(records)
    print("\n" + table)
    write_outputs(table, records, table_path, csv_path, options.force)
    print(f"\nwrote {table_path} and {csv_path}")
    return 0 if worst_rate(records) >= SUCCESS_RATE else 1


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench reacher-tasks`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "reacher-tasks", "random LTL tasks over the At atoms per "
                "family executed by the Reacher in PyBullet (50, quick 3): "
                "reacher_tasks.{md,csv}", _main)
    p.add_argument("--tasks", type=COUNT, default=None, help="per family")
    p.add_argument("--model", default=None,
                   help="learned Reacher model (default: out/reacher/model.json; where it "
                   "is missing, --quick learns a small one and keeps it in --out)")
    p.add_argument("--layout", default=None,
                   help="default, a ball-layout seed N or dag-N (the model's precedences)")
    p.add_argument("--planner", default=None, help="default: fast-downward-opt")
    p.add_argument("--controller", choices=("learned", "ik"), default=None)
    p.add_argument("--costs", choices=("critic", "unit"), default=None,
                   help="edge costs: the reaching policy's critic (default) or unit")


def _main(args: argparse.Namespace) -> int:
    return run(common.options(args, ReacherTasksOptions(), QUICK))
