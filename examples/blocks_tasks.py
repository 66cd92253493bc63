"""End to end in PyBullet: random LTL tasks over On atoms, planned, executed by the skills.

    python examples/blocks_tasks.py [--tasks 50] [--planner fast-downward] [--controller learned]

For each of the paper's three families (sequential, OR of sequences, recursive), samples
``--tasks`` instructions over the 12 atoms On(X,Y) of 4 blocks and follows each from its
own random start with ``ltl2pddl.execution.follow``: plan on the learned model, execute with the
skills, let the automaton read the simulator's labels, replan on surprises. Edge costs
are the reaching policy's critic (``--costs unit`` for plan length). Prints the
success rate and the mean operators, replans and wall time per task; writes
out/bench/blocks_tasks.{md,csv}. The model is out/blocks-pybullet/model.json, written by
examples/learn_blocks_pybullet.py.
"""

from __future__ import annotations

import argparse
import csv
import functools
import io
from dataclasses import asdict, fields
from pathlib import Path

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom
from ltl2pddl.execution.follow import TaskRecord, follow_tasks, tasks_table
from ltl2pddl.io.files import atomic_write_text
from ltl2pddl.ltl.samplers import FAMILIES, sample_tasks
from skills.blocks.controllers import PolicyController
from skills.blocks.costs import critic_costs
from skills.blocks.pybullet_world import BulletBlocksWorld


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", type=int, default=50, help="per family")
    parser.add_argument("--model", default="out/blocks-pybullet/model.json")
    parser.add_argument("--planner", default="fast-downward")
    parser.add_argument("--controller", choices=("learned", "ik"), default="learned")
    parser.add_argument("--costs", choices=("critic", "unit"), default="critic",
                        help="edge costs: the reaching policy's critic (default) or unit")
    parser.add_argument("--disturb", type=float, default=0.0, metavar="P",
                        help="after each successful skill, someone else moves a cube with "
                        "probability P (replanning under surprises)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="out/bench")
    args = parser.parse_args()
    path = Path(args.model)
    if not path.exists():
        raise SystemExit(f"no model at {path}: make it with `ltl2pddl bench blocks-learning` "
                         "(examples/learn_blocks_pybullet.py), or pass --model to this script")
    model = LearnedModel.load(path)
    world = BulletBlocksWorld(4, controller=args.controller, disturbance=args.disturb)
    costs = None
    if args.costs == "critic":
        critic = world.controller if isinstance(world.controller, PolicyController) \
            else PolicyController.load()
        costs = functools.partial(critic_costs, world, critic)
    atoms = [Atom("On", (x, y)) for x in world.names for y in world.names if x != y]
    records: list[TaskRecord] = []

    def show(r: TaskRecord) -> None:
        verdict = "ok  " if r.accepted else "FAIL"
        print(f"  {verdict} {r.operators:2d} ops {r.replans} replans {r.seconds:5.1f} s  "
              f"{r.formula}" + ("" if r.accepted else f"  ({r.failure})"), flush=True)

    for k, family in enumerate(FAMILIES):
        tasks = sample_tasks(family, atoms, args.tasks, seed=args.seed + k)
        print(f"{family}: {len(tasks)} tasks")
        records += follow_tasks(world, model, tasks, args.planner,
                                seed=1000 * (k + 1) + args.seed, progress=show, costs=costs)
    table = tasks_table(records)
    print("\n" + table)
    out = Path(args.out)
    stem = "blocks_tasks" if not args.disturb else f"blocks_tasks_disturb{args.disturb:g}"
    print(f"cubes moved by someone else: {world.stats['disturbed']}")
    atomic_write_text(out / f"{stem}.md", table + "\n", overwrite=True)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, [f.name for f in fields(TaskRecord)])
    writer.writeheader()
    writer.writerows(asdict(r) for r in records)
    atomic_write_text(out / f"{stem}.csv", buffer.getvalue(), overwrite=True)
    print(f"\nwrote {out}/{stem}.md and {out}/{stem}.csv")
    world.close()
    worst = min(sum(r.accepted for r in records if r.family == f)
                / sum(r.family == f for r in records) for f in FAMILIES)
    return 0 if worst >= 0.9 else 1


if __name__ == "__main__":
    raise SystemExit(main())
