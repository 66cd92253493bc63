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

import csv
import dataclasses
import io
from dataclasses import dataclass
from pathlib import Path

from ltl2pddl.app.bench.taskcheck import ALL_ENGINES
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import RefusingToOverwrite, atomic_write_text

OUTPUTS = ("engines.md", "engines.csv")


@dataclass(frozen=True)
class EnginesOptions:
    tasks: int = 100
    """Tasks per family."""
    engines: tuple[str, ...] = ALL_ENGINES
    timeout: float = 60.0
    seed: int = 0
    """Seed of the Room data, the start state and the sampled tasks."""
    subgoal: str = "At"
    """Room predicate of the subgoal atoms; ``At`` so that sequences order visits."""
    out: Path = Path("out/bench")
    force: bool = False
    progress: bool = True
    backend: str = "local"
    """Where the tasks run (``ltl2pddl.backends``), one job per task."""
    workers: int = 1
    """Tasks at a time (1: no two planner calls share the machine)."""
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
    from ltl2pddl.engines import registry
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
