"""Every engine on sampled Room tasks, checked against BFS over the explicit product.

Learns Room (K=50), samples ``tasks`` instructions per family (sequential, OR of
sequences, recursive) over the atoms At(r1..r16) (``subgoal="Visited"`` for the paper's
monotone atoms, which order nothing: see ltl2pddl.ltl.monotone), and solves each with every engine
on the compiled product. Prints a markdown summary; a task counts as answered when the
plan is valid (UP's PlanValidator on the product, and replay through the model and
automaton) or when unsolvability matches BFS, and optimal engines must match BFS's plan
length. Writes the summary (``engines.md``) and every outcome (``engines.csv``).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.bench.common import JobOptions
from ltl2pddl.app.bench.taskcheck import ALL_ENGINES
from ltl2pddl.app.options import COUNT, WORKERS, backend_argument, engines_argument, quiet_argument
from ltl2pddl.engines import registry
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

OUTPUTS = ("engines.md", "engines.csv")


@dataclass(frozen=True)
class EnginesOptions(JobOptions):
    """``seed`` draws the Room data, the start state and the sampled tasks; one job per task,
    one at a time by default (no two planner calls share the machine)."""

    tasks: int = 100
    """Tasks per family."""
    engines: tuple[str, ...] = ALL_ENGINES
    timeout: float = 60.0
    subgoal: str = "At"
    """Room predicate of the subgoal atoms; ``At`` so that sequences order visits."""
    encoding: str = "single"
    """How the instructions go into the products (``ltl.conjunction.ENCODINGS``)."""
    families: tuple[str, ...] = ("sequential", "or_sequential", "recursive")
    """Task families (``ltl.samplers``; ``ltlf`` adds G, U and X under LTLf)."""


QUICK = EnginesOptions(tasks=1)
"""One task per family: every engine still answers all three families (about 2 min)."""


def run(options: EnginesOptions = EnginesOptions()) -> int:
    """Check every engine's answers; exit 1 if any answer is wrong or missing."""
    from ltl2pddl.app.bench.taskcheck import check_tasks, summary_table
    from ltl2pddl.app.domains import room_model
    from ltl2pddl.ltl.samplers import room_subgoals, sample_tasks
    from skills.room import RoomWorld

    if options.tasks < 1 or not options.engines:
        raise InputError("the engine check needs at least one task per family and one engine")
    for engine in options.engines:  # a missing engine is reported before any work
        registry.require(engine)
    targets = [options.out / name for name in OUTPUTS]
    existing = [str(t) for t in targets if t.exists()]
    if existing and not options.force:
        raise RefusingToOverwrite(f"{', '.join(existing)} already exist(s); "
                                  "pass --force to replace them")
    world = RoomWorld()
    model = room_model(options.seed)
    init = world.reset(seed=options.seed)
    atoms = room_subgoals([f"r{i}" for i in range(1, 17)], options.subgoal)
    from ltl2pddl.backends import backend

    tasks = [task for family in options.families
             for task in sample_tasks(family, atoms, options.tasks,  # type: ignore[arg-type]
                                      seed=options.seed)]
    outcomes = check_tasks(model, world.universe, init, tasks, options.engines,
                           options.timeout, encoding=options.encoding,
                           backend=backend(options.backend, options.workers),
                           progress=options.progress)
    table = summary_table(outcomes)
    print(table)
    wrong = [o for o in outcomes if not o.ok]
    for o in wrong:
        print(f"WRONG: {o}")
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=[f.name for f in dataclasses.fields(outcomes[0])])
    writer.writeheader()
    writer.writerows(dataclasses.asdict(o) for o in outcomes)
    atomic_write_text(targets[0], table + "\n", overwrite=options.force)
    atomic_write_text(targets[1], buffer.getvalue(), overwrite=options.force)
    print(f"\nwrote {targets[0]} and {targets[1]}")
    return 1 if wrong else 0


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench engines`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "engines", "every engine on sampled Room tasks, checked "
                "against BFS (100 per family, quick 1): engines.{md,csv}",
                _main)
    p.add_argument("--tasks", type=COUNT, default=None, help="per family")
    engines_argument(p)
    p.add_argument("--timeout", type=arguments.positive_seconds, default=None,
                   help="seconds per planner call")
    p.add_argument("--workers", type=WORKERS, default=None,
                   help="tasks at a time (default 1)")
    from ltl2pddl.ltl.conjunction import ENCODINGS

    p.add_argument("--encoding", choices=ENCODINGS, default=None,
                   help="how the instructions go into the products (default single; "
                   "BFS, the reference, reads Spot's automaton)")
    p.add_argument("--families", nargs="+",
                   choices=("sequential", "or_sequential", "recursive", "ltlf"),
                   default=None, help="task families (default: the paper's three; "
                   "ltlf: G, U and X under LTLf)")
    backend_argument(p)
    quiet_argument(p)


def _main(args: argparse.Namespace) -> int:
    return run(common.options(args, EnginesOptions(), QUICK))
