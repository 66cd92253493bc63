"""Every engine on sampled Room tasks, checked against BFS over the explicit product.

    python examples/check_engines.py [--tasks 100] [--engines ...] [--csv out/engines.csv]

Learns Room (K=50, seed 0), samples ``--tasks`` instructions per family (sequential,
OR of sequences, recursive) over the atoms Visited(r1..r16), and solves each with
every engine on the compiled product. Prints a markdown summary; a task counts as
answered when the plan is valid (UP's PlanValidator on the product, and replay
through the model and automaton) or when unsolvability matches BFS, and optimal
engines must match BFS's plan length.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
from pathlib import Path

from tqdm.auto import tqdm

from learners import learn_model
from ltl2pddl.app.bench.taskcheck import ALL_ENGINES, check_tasks, summary_table
from ltl2pddl.core.symbols import Atom
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.ltl.samplers import FAMILIES, sample_tasks
from skills.room import RoomWorld


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=100, help="tasks per family")
    parser.add_argument("--engines", nargs="*", default=list(ALL_ENGINES))
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--csv", default=None, help="also write every outcome to this CSV")
    args = parser.parse_args(argv)

    world = RoomWorld()
    model = learn_model(collect_dataset(world, 50, 100, seed=0), seed=0, progress=False)
    init = world.reset(seed=0)
    atoms = [Atom("Visited", (f"r{i}",)) for i in range(1, 17)]
    outcomes = []
    for family in FAMILIES:
        tasks = sample_tasks(family, atoms, args.tasks, seed=0)
        for task in tqdm(tasks, desc=family, unit="task"):
            outcomes += check_tasks(model, world.universe, init, [task], args.engines,
                                    args.timeout)
    print(summary_table(outcomes))
    wrong = [o for o in outcomes if not o.ok]
    for o in wrong:
        print(f"WRONG: {o}")
    if args.csv:
        path = Path(args.csv)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as handle:
            fields = [f.name for f in dataclasses.fields(outcomes[0])]
            writer = csv.DictWriter(handle, fieldnames=fields)
            writer.writeheader()
            writer.writerows(dataclasses.asdict(o) for o in outcomes)
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())
