"""End to end in PyBullet: random LTL tasks over On atoms, planned, executed by the skills.

For each of the paper's three families (sequential, OR of sequences, recursive), samples
``tasks`` instructions over the 12 atoms On(X,Y) of 4 blocks and follows each from its
own random start with ``ltl2pddl.execution.follow``: plan on the learned model, execute
with the skills, let the automaton read the simulator's labels, replan on surprises.
Edge costs are the reaching policy's critic (``costs="unit"`` for plan length). Prints
the success rate and the mean operators, replans and wall time per task; writes
``blocks_tasks.{md,csv}``. The model is the one ``ltl2pddl bench blocks-learning``
writes; a quick run learns a small one where it is missing.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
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
    from ltl2pddl.execution.follow import TaskRecord
    from skills.blocks.pybullet_world import BulletBlocksWorld

WORST_RATE = 0.9
"""Every family must be satisfied this often for the benchmark to pass (exit 0)."""


@dataclass(frozen=True)
class BlocksTasksOptions(BenchOptions):
    tasks: int = 50
    """Tasks per family."""
    model: Path = Path("out/blocks-pybullet/model.json")
    learn_trajectories: int | None = None
    """Where ``model`` is missing: learn a small one from this many short trajectories and
    keep it beside the tables, never at ``model``, so that a later full run does not take a
    quick model for the K=100 one (``None``: refuse, and say how to make it)."""
    planner: str = "fast-downward"
    controller: str = "learned"
    costs: str = "critic"
    """``critic`` (the reaching policy's cost-to-go) or ``unit`` (shortest plan)."""
    disturb: float = 0.0
    """After each successful skill, someone else moves a cube with this probability."""


QUICK = BlocksTasksOptions(tasks=2, learn_trajectories=6)
"""Two tasks per family, and a small model learned first where there is none (2-3 min)."""


def outputs(options: BlocksTasksOptions) -> tuple[Path, Path]:
    """The table and the CSV; a disturbed run has its own names, so both can be kept."""
    stem = "blocks_tasks" if not options.disturb else f"blocks_tasks_disturb{options.disturb:g}"
    return options.out / f"{stem}.md", options.out / f"{stem}.csv"


def _model(options: BlocksTasksOptions) -> LearnedModel:
    from ltl2pddl.app.bench.blocks_learning import QUICK as QUICK_LEARNING
    from ltl2pddl.app.bench.blocks_learning import collect, learn

    k, steps = options.learn_trajectories, QUICK_LEARNING.max_steps
    return model_or_small(
        options.model, options.out / f"blocks_tasks_model_k{k}_seed{options.seed}.json",
        "blocks-learning", k,
        lambda: learn(collect(k or 1, steps, options.seed, controller=options.controller),
                      options.seed),
        f"{k} trajectories of at most {steps} operators in PyBullet")


def run(options: BlocksTasksOptions = BlocksTasksOptions()) -> int:
    """Follow the sampled tasks, print and write the table; exit 1 if a family is
    satisfied less than 90% of the time."""
    from ltl2pddl.app.domains import bullet_blocks_world
    from ltl2pddl.execution.follow import tasks_table

    _check_options(options)
    table_path, csv_path = outputs(options)
    refuse_outputs((table_path, csv_path), options.force)
    model = _model(options)
    from skills.blocks.pybullet_world import BulletBlocksWorld  # after refusals: slow import

    world = bullet_blocks_world("4", controller=options.controller,
                                disturbance=options.disturb)
    assert isinstance(world, BulletBlocksWorld)
    records = _follow_families(world, model, options)
    table = tasks_table(records)
    print("\n" + table)
    print(f"cubes moved by someone else: {world.stats['disturbed']}")
    write_outputs(table, records, table_path, csv_path, options.force)
    print(f"\nwrote {table_path} and {csv_path}")
    world.close()
    return 0 if worst_rate(records) >= WORST_RATE else 1


def _check_options(options: BlocksTasksOptions) -> None:
    check_options(options.tasks, options.planner, options.costs)


def _follow_families(world: BulletBlocksWorld, model: LearnedModel,
                     options: BlocksTasksOptions) -> list[TaskRecord]:
    """Each family's sampled tasks over the On atoms of the world's blocks."""
    from ltl2pddl.app.domains import bullet_critic_costs
    from ltl2pddl.core.symbols import Atom

    costs = bullet_critic_costs(world, None) if options.costs == "critic" else None
    atoms = [Atom("On", (x, y)) for x in world.names for y in world.names if x != y]
    return follow_families(world, model, atoms, options.tasks, options.planner,
                           options.seed, costs)


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench blocks-tasks`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "blocks-tasks", "random LTL tasks per family executed in "
                "PyBullet (50, quick 2): blocks_tasks.{md,csv}", _main)
    p.add_argument("--tasks", type=COUNT, default=None, help="per family")
    p.add_argument("--model", default=None,
                   help="learned blocks model (default: out/blocks-pybullet/model.json; "
                   "where it is missing, --quick learns a small one and keeps it in --out)")
    p.add_argument("--planner", default=None, help="default: fast-downward")
    p.add_argument("--controller", choices=("learned", "ik"), default=None)
    p.add_argument("--costs", choices=("critic", "unit"), default=None,
                   help="edge costs: the reaching policy's critic (default) or unit")
    p.add_argument("--disturb", type=arguments.probability, default=None, metavar="P",
                   help="after each successful skill, someone else moves a cube with "
                   "probability P (replanning under surprises)")


def _main(args: argparse.Namespace) -> int:
    return run(common.options(args, BlocksTasksOptions(), QUICK))
