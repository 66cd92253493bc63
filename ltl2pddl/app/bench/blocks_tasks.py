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

import csv
import io
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING

from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

if TYPE_CHECKING:
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.execution.follow import TaskRecord
    from skills.blocks.pybullet_world import BulletBlocksWorld

WORST_RATE = 0.9
"""Every family must be satisfied this often for the benchmark to pass (exit 0)."""


@dataclass(frozen=True)
class BlocksTasksOptions:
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
    seed: int = 0
    out: Path = Path("out/bench")
    force: bool = False


QUICK = BlocksTasksOptions(tasks=2, learn_trajectories=6)
"""Two tasks per family, and a small model learned first where there is none (2-3 min)."""


def outputs(options: BlocksTasksOptions) -> tuple[Path, Path]:
    """The table and the CSV; a disturbed run has its own names, so both can be kept."""
    stem = "blocks_tasks" if not options.disturb else f"blocks_tasks_disturb{options.disturb:g}"
    return options.out / f"{stem}.md", options.out / f"{stem}.csv"


def _model(options: BlocksTasksOptions) -> LearnedModel:
    from ltl2pddl.app.bench.blocks_learning import QUICK as QUICK_LEARNING
    from ltl2pddl.app.bench.blocks_learning import collect, learn
    from ltl2pddl.core.model import LearnedModel

    path = options.model
    if path.exists():
        return LearnedModel.load(path)
    if options.learn_trajectories is None:
        raise InputError(f"no model at {path}: make it with `ltl2pddl bench blocks-learning`, "
                         "pass --model, or add --quick to learn a small one first")
    k, steps = options.learn_trajectories, QUICK_LEARNING.max_steps
    small = options.out / f"blocks_tasks_model_k{k}_seed{options.seed}.json"
    if small.exists():
        print(f"no model at {path}: using the small one learned before, {small}")
        return LearnedModel.load(small)
    print(f"no model at {path}: learning a small one first ({k} trajectories of at most "
          f"{steps} operators in PyBullet; `ltl2pddl bench blocks-learning` makes the K=100 one)")
    data = collect(k, steps, options.seed, controller=options.controller)
    model = learn(data, options.seed)
    model.save(small)
    print(f"learned {len(model.rules)} rules from {len(data)} transitions in "
          f"{model.metadata['learning_seconds']:.1f} s, saved to {small}")
    return model


def run(options: BlocksTasksOptions = BlocksTasksOptions()) -> int:
    """Follow the sampled tasks, print and write the table; exit 1 if a family is
    satisfied less than 90% of the time."""
    from ltl2pddl.app.domains import bullet_blocks_world
    from ltl2pddl.execution.follow import tasks_table

    _check_options(options)
    table_path, csv_path = outputs(options)
    _refuse_outputs((table_path, csv_path), options.force)
    model = _model(options)
    from skills.blocks.pybullet_world import BulletBlocksWorld  # after refusals: slow import

    world = bullet_blocks_world("4", controller=options.controller,
                                disturbance=options.disturb)
    assert isinstance(world, BulletBlocksWorld)
    records = _follow_families(world, model, options)
    table = tasks_table(records)
    print("\n" + table)
    print(f"cubes moved by someone else: {world.stats['disturbed']}")
    _write_outputs(table, records, table_path, csv_path, options.force)
    print(f"\nwrote {table_path} and {csv_path}")
    world.close()
    return 0 if _worst_rate(records) >= WORST_RATE else 1


def _check_options(options: BlocksTasksOptions) -> None:
    """Before any work: options that cannot run are refused, a missing engine reported."""
    from ltl2pddl.engines import registry

    if options.tasks < 1:
        raise InputError(f"--tasks must be at least 1, got {options.tasks}")
    if options.costs not in ("critic", "unit"):
        raise InputError(f"costs are 'critic' or 'unit', not {options.costs!r}")
    registry.require(options.planner)
    if options.costs == "critic" and not registry.takes_action_costs(options.planner):
        raise InputError(f"{options.planner} cannot minimise action costs; pass --costs unit "
                         f"or use {', '.join(registry.cost_engines())}")


def _refuse_outputs(paths: tuple[Path, ...], force: bool) -> None:
    existing = [str(p) for p in paths if p.exists()]
    if existing and not force:
        raise RefusingToOverwrite(f"{', '.join(existing)} already exist(s); "
                                  "pass --force to replace them")


def _follow_families(world: BulletBlocksWorld, model: LearnedModel,
                     options: BlocksTasksOptions) -> list[TaskRecord]:
    """Each family's sampled tasks over the On atoms, followed in the world, a line each."""
    from ltl2pddl.app.domains import bullet_critic_costs
    from ltl2pddl.core.symbols import Atom
    from ltl2pddl.execution.follow import follow_tasks
    from ltl2pddl.ltl.samplers import FAMILIES, sample_tasks

    costs = bullet_critic_costs(world, None) if options.costs == "critic" else None
    atoms = [Atom("On", (x, y)) for x in world.names for y in world.names if x != y]
    records: list[TaskRecord] = []
    for k, family in enumerate(FAMILIES):
        tasks = sample_tasks(family, atoms, options.tasks, seed=options.seed + k)
        print(f"{family}: {len(tasks)} tasks")
        records += follow_tasks(world, model, tasks, options.planner,
                                seed=1000 * (k + 1) + options.seed, progress=_show,
                                costs=costs)
    return records


def _show(r: TaskRecord) -> None:
    verdict = "ok  " if r.accepted else "FAIL"
    print(f"  {verdict} {r.operators:2d} ops {r.replans} replans {r.seconds:5.1f} s  "
          f"{r.formula}" + ("" if r.accepted else f"  ({r.failure})"), flush=True)


def _write_outputs(table: str, records: list[TaskRecord], table_path: Path, csv_path: Path,
                   force: bool) -> None:
    """The Markdown table and a CSV row per task."""
    from ltl2pddl.execution.follow import TaskRecord

    atomic_write_text(table_path, table + "\n", overwrite=force)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, [f.name for f in fields(TaskRecord)])
    writer.writeheader()
    writer.writerows(asdict(r) for r in records)
    atomic_write_text(csv_path, buffer.getvalue(), overwrite=force)


def _worst_rate(records: list[TaskRecord]) -> float:
    """The lowest success rate over the families, which decides the exit status."""
    from ltl2pddl.ltl.samplers import FAMILIES

    return min(sum(r.accepted for r in records if r.family == f)
               / sum(r.family == f for r in records) for f in FAMILIES)
