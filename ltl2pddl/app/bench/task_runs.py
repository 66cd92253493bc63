"""What the end-to-end task benchmarks share: sampling each family over a domain's atoms,
following the tasks in a simulated world, and writing the table and CSV.

``blocks_tasks`` (On atoms, the Panda) and ``reacher_tasks`` (At atoms, the 2-link arm)
differ only in their world, their atoms and where their model comes from.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import asdict, fields
from pathlib import Path
from typing import TYPE_CHECKING

from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text
from ltl2pddl.io.model_file import load_model, save_model

if TYPE_CHECKING:
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.core.symbols import Atom, GroundAction
    from ltl2pddl.core.world import SymbolicWorld
    from ltl2pddl.execution.follow import TaskRecord


def model_or_small(path: Path, small: Path, benchmark: str, learn_trajectories: int | None,
                   learn: Callable[[], LearnedModel], what: str) -> LearnedModel:
    """The model at ``path``; where it is missing, the small one kept at ``small`` from an
    earlier quick run, or one learned now by ``learn`` and kept there (never at ``path``,
    so a later full run does not take it for the K=100 one). ``learn_trajectories`` None:
    refuse, naming the benchmark that makes the model."""

    if path.exists():
        return load_model(path)
    if learn_trajectories is None:
        raise InputError(f"no model at {path}: make it with `ltl2pddl bench {benchmark}`, "
                         "pass --model, or add --quick to learn a small one first")
    if small.exists():
        print(f"no model at {path}: using the small one learned before, {small}")
        return load_model(small)
    print(f"no model at {path}: learning a small one first ({what}; `ltl2pddl bench "
          f"{benchmark}` makes the K=100 one)")
    model = learn()
    save_model(model, small)
    print(f"learned {len(model.rules)} rules in {model.metadata['learning_seconds']:.1f} s, "
          f"saved to {small}")
    return model


def check_options(tasks: int, planner: str, costs: str) -> None:
    """Before any work: options that cannot run are refused, a missing engine reported."""
    from ltl2pddl.engines import registry

    if tasks < 1:
        raise InputError(f"--tasks must be at least 1, got {tasks}")
    if costs not in ("critic", "unit"):
        raise InputError(f"costs are 'critic' or 'unit', not {costs!r}")
    registry.require(planner)
    if costs == "critic" and not registry.takes_action_costs(planner):
        raise InputError(f"{planner} cannot minimise action costs; pass --costs unit "
                         f"or use {', '.join(registry.cost_engines())}")


def refuse_outputs(paths: Sequence[Path], force: bool) -> None:
    existing = [str(p) for p in paths if p.exists()]
    if existing and not force:
        raise RefusingToOverwrite(f"{', '.join(existing)} already exist(s); "
                                  "pass --force to replace them")


def follow_families(world: SymbolicWorld, model: LearnedModel, atoms: Sequence[Atom],
                    tasks: int, planner: str, seed: int,
                    costs: Callable[[], Callable[[GroundAction], float]] | None
                    ) -> list[TaskRecord]:
    """Each family's ``tasks`` sampled instructions over ``atoms``, followed in the world
    (plan, execute, watch the labels, replan), a line printed per task."""
    from ltl2pddl.execution.follow import follow_tasks
    from ltl2pddl.ltl.samplers import FAMILIES, sample_tasks

    records: list[TaskRecord] = []
    for k, family in enumerate(FAMILIES):
        sampled = sample_tasks(family, list(atoms), tasks, seed=seed + k)
        print(f"{family}: {len(sampled)} tasks")
        records += follow_tasks(world, model, sampled, planner, seed=1000 * (k + 1) + seed,
                                progress=show, costs=costs)
    return records


def show(r: TaskRecord) -> None:
    verdict = "ok  " if r.accepted else "FAIL"
    print(f"  {verdict} {r.operators:2d} ops {r.replans} replans {r.seconds:5.1f} s  "
          f"{r.formula}" + ("" if r.accepted else f"  ({r.failure})"), flush=True)


def write_outputs(table: str, records: Sequence[TaskRecord], table_path: Path,
                  csv_path: Path, force: bool) -> None:
    """The Markdown table and a CSV row per task."""
    from ltl2pddl.execution.follow import TaskRecord

    atomic_write_text(table_path, table + "\n", overwrite=force)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, [f.name for f in fields(TaskRecord)])
    writer.writeheader()
    writer.writerows(asdict(r) for r in records)
    atomic_write_text(csv_path, buffer.getvalue(), overwrite=force)


def worst_rate(records: Sequence[TaskRecord]) -> float:
    """The lowest success rate over the families, which decides the exit status."""
    from ltl2pddl.ltl.samplers import FAMILIES

    return min(sum(r.accepted for r in records if r.family == f)
               / sum(r.family == f for r in records) for f in FAMILIES)
