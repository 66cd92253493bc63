"""Planner comparison: scalable instance families and a runner that records everything.

Three families, each seeded, with the same operators at every size:

* ``room``: grids from 3x3 to 10x10 rooms with 1-4 lock/key pairs, a sequential
  instruction over four rooms (the lifted Room rules learned once apply to any grid);
* ``blocks``: 3 to 20 blocks in random towers (symbolic, no physics), an instruction
  that builds a tower of up to four blocks in order;
* ``sequential``, ``or_sequential``, ``recursive``: the 4x4 Room with instructions
  of growing length — sequential over 2-8 rooms, and three of each other family.

Every engine runs in its own process with the same time and memory limit
(``planning.solve``). A record says whether it solved the instance, in how long, at
what peak memory, with what plan length, and whether the plan is valid (UP's
PlanValidator on the product, replay through the model and the automaton).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import random
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.options import WORKERS, backend_argument, engines_argument, planner_limits
from ltl2pddl.backends import Backend
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom, State, Universe
from ltl2pddl.engines import registry
from ltl2pddl.errors import EngineError
from ltl2pddl.io.files import atomic_write_text
from ltl2pddl.ltl.samplers import ROOM_SUBGOAL

ROOM_SIZES = (3, 4, 5, 6, 7, 8, 10)
BLOCK_COUNTS = (3, 4, 5, 6, 8, 10, 12, 15, 20)
FORMULA_LENGTHS = (2, 3, 4, 5, 6, 7, 8)


@dataclass(frozen=True)
class Instance:
    family: str
    size: int
    label: str
    model: LearnedModel = dataclasses.field(repr=False)
    universe: Universe = dataclasses.field(repr=False)
    init: State = dataclasses.field(repr=False)
    formula: str


@dataclass(frozen=True)
class Record:
    family: str
    size: int
    instance: str
    engine: str
    status: str
    seconds: float
    peak_mb: float | None
    length: int | None
    cost: float | None
    valid: bool | None
    message: str = ""
    engine_seconds: float | None = None
    """The engine's own run within ``seconds``: the rest is compiling for it, the process
    around it and validating its plan."""
    states: int | None = None
    """States the engine explored, where it says (``ltl2pddl-vi``)."""
    states_per_second: float | None = None


def _sequence(atoms: Sequence[Atom]) -> str:
    text = str(atoms[-1]).join(("F ", ""))
    for atom in reversed(atoms[:-1]):
        text = f"F({atom} & {text})"
    return text


def room_instances(model: LearnedModel, sizes: Iterable[int] = ROOM_SIZES,
                   seed: int = 0) -> list[Instance]:
    from skills.room import RoomWorld

    out = []
    for n in sizes:
        locks = max(1, min(4, n - 2))
        layout = _plain_layout(n, locks, seed)
        world = RoomWorld(layout)
        init = world.reset(seed=seed)
        rng = random.Random(seed * 1000 + n)
        rooms = rng.sample(world.universe.of_type("room"), 4)
        formula = _sequence([Atom("Visited", (r,)) for r in rooms])
        out.append(Instance("room", n * n, f"room {n}x{n}, {locks} lock(s)", model,
                            world.universe, init, formula))
    return out


def _plain_layout(n: int, locks: int, seed: int) -> Any:
    """A random n x n layout whose situations the default layout's data also shows.

    The rules are learned on the default layout, where no room holds two keys and
    no key lies beside a lock; a world with such a room does things the data never
    showed (picking up two keys at once), so such layouts are drawn again.
    """
    from skills.room import RoomLayout

    for attempt in range(1000):
        layout = RoomLayout.random(n, n, n_locks=locks, seed=seed * 7919 + n * 101 + attempt)
        key_rooms = [room for _, room, _ in layout.keys]
        lock_rooms = {room for a, b, _ in layout.locks for room in (a, b)}
        if len(set(key_rooms)) == len(key_rooms) and not lock_rooms & set(key_rooms):
            return layout
    raise EngineError(f"no {n}x{n} layout with {locks} separate keys found")


def blocks_instances(model: LearnedModel, counts: Iterable[int] = BLOCK_COUNTS,
                     seed: int = 0) -> list[Instance]:
    from skills.blocks import BlocksWorld

    out = []
    for n in counts:
        world = BlocksWorld(n)
        init = world.reset(seed=seed + n)
        tower = random.Random(seed * 1000 + n).sample(list(world.names), min(n, 4))
        atoms = [Atom("On", (a, b)) for b, a in zip(tower, tower[1:], strict=False)]
        out.append(Instance("blocks", n, f"blocks {n}", model, world.universe, init,
                            _sequence(atoms)))
    return out


def formula_instances(model: LearnedModel, lengths: Iterable[int] = FORMULA_LENGTHS,
                      seed: int = 0, per_family: int = 3,
                      subgoal: str = ROOM_SUBGOAL) -> list[Instance]:
    """The 4x4 Room with a sequential instruction of each length, and ``per_family``
    sampled instructions of the OR-of-sequences and recursive families, over
    ``subgoal(X)`` atoms: ``At`` by default, so that a sequence is an order; ``Visited``
    for the route comparison, as UP's PDDL3 route only expresses sequences of atoms
    that never become false."""
    from ltl2pddl.ltl.samplers import room_subgoals, sample_tasks
    from skills.room import RoomWorld

    world = RoomWorld()
    init = world.reset(seed=seed)
    rooms = room_subgoals(world.universe.of_type("room"), subgoal)
    out = []
    for k in lengths:
        rng = random.Random(seed * 1000 + k)
        out.append(Instance("sequential", k, f"sequential {k}", model, world.universe, init,
                            _sequence(rng.sample(rooms, k))))
    for family in ("or_sequential", "recursive"):
        for i, task in enumerate(sample_tasks(family, rooms, per_family, seed=seed)):
            out.append(Instance(family, len(task.formula.atoms()), f"{family} #{i + 1}",
                                model, world.universe, init, task.text))
    return out


def run_instance(instance: Instance, engines: Sequence[str], timeout: float,
                 memory_mb: int | None) -> Iterator[Record]:
    """Every engine on one instance, one record as each finishes; the product is
    compiled once for all of them."""
    cache: dict[str, Any] = {}
    for engine in engines:
        yield _engine_on(cache, (instance, engine, timeout, memory_mb))


def _engine_on(cache: dict[str, Any], job: tuple[Instance, str, float, int | None]) -> Record:
    """One engine on one instance: a backend's job. ``cache`` is the worker's (its warm
    state), so that a worker compiles each instance's product once for all its engines."""
    from ltl2pddl.app.bench.taskcheck import solve_and_check
    from ltl2pddl.compile.product import compile_product
    from ltl2pddl.ltl import ltl_to_automaton, parse_formula

    instance, engine, timeout, memory_mb = job
    key = f"{instance.family}/{instance.label}"
    if cache.get("key") != key:
        automaton = ltl_to_automaton(parse_formula(instance.formula, instance.universe))
        cache["key"] = key
        cache["product"] = compile_product(instance.model, instance.universe, instance.init,
                                           automaton)
    answer = solve_and_check(cache["product"], instance.model, engine, timeout, memory_mb)
    length = len(answer.plan) if answer.plan is not None else None
    metrics = answer.result.metrics if answer.result is not None else {}
    return Record(
        family=instance.family, size=instance.size, instance=instance.label, engine=engine,
        status=answer.status, seconds=answer.seconds, peak_mb=answer.peak_mb,
        engine_seconds=answer.engine_seconds,
        length=length, cost=None if length is None else float(length), valid=answer.valid,
        message=answer.message, states=_number(metrics, "expanded_states", int),
        states_per_second=_number(metrics, "states_per_second", float),
    )


def _number(metrics: Mapping[str, str], key: str, kind: type[int] | type[float]
            ) -> Any:
    try:
        return kind(metrics[key])
    except (KeyError, ValueError):
        return None


def run_comparison(
    instances: Sequence[Instance],
    engines: Sequence[str],
    timeout: float = 60.0,
    memory_mb: int | None = 4096,
    progress: Callable[[Record], None] | None = None,
    backend: Backend | None = None,
) -> list[Record]:
    """Every engine on every instance, in that order, one job per (instance, engine) on
    ``backend`` (default: one at a time, in this process, so that no two calls share the
    machine). A job that fails or whose worker died for good is an ``error`` record that
    says why; the others are kept."""
    from ltl2pddl.backends import Resources
    from ltl2pddl.backends.local import LocalBackend
    from ltl2pddl.engines.status import PlanStatus

    chosen = backend if backend is not None else LocalBackend(1)
    jobs = [(instance, engine, timeout, memory_mb) for instance in instances
            for engine in engines]
    records: dict[int, Record] = {}
    need = Resources(cpus=1.0, memory_mb=memory_mb)
    for outcome in chosen.run(_engine_on, jobs, setup=dict, resources=need):
        record = outcome.value
        if record is None:
            instance, engine, _, _ = jobs[outcome.index]
            record = Record(instance.family, instance.size, instance.label, engine,
                            PlanStatus.ERROR.value, outcome.seconds, None, None, None, None,
                            message=(outcome.error or "").strip().splitlines()[-1][:300])
        records[outcome.index] = record
        if progress is not None:
            progress(record)
    return [records[i] for i in range(len(jobs))]


def write_csv(records: Sequence[Record], path: str | Path) -> Path:
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with target.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=[f.name for f in dataclasses.fields(Record)])
        writer.writeheader()
        writer.writerows(dataclasses.asdict(r) for r in records)
    return target


def markdown_table(records: Sequence[Record]) -> str:
    engines = list(dict.fromkeys(r.engine for r in records))
    instances = list(dict.fromkeys((r.family, r.instance) for r in records))
    head = "| instance | " + " | ".join(engines) + " |"
    rows = [head, "|---|" + "---|" * len(engines)]
    cell: dict[tuple[str, str, str], Record] = {
        (r.family, r.instance, r.engine): r for r in records
    }
    for family, label in instances:
        parts = []
        for engine in engines:
            r = cell.get((family, label, engine))
            parts.append("" if r is None else _cell(r))
        rows.append(f"| {label} | " + " | ".join(parts) + " |")
    return "\n".join(rows)


def _cell(r: Record) -> str:
    if r.status == "solved":
        mark = "" if r.valid else " INVALID"
        mem = f", {r.peak_mb:.0f} MB" if r.peak_mb else ""
        own = f" (engine {r.engine_seconds:.1f} s)" if r.engine_seconds is not None else ""
        return f"{r.seconds:.1f} s{own}, len {r.length}{mem}{mark}"
    return r.status


def plot(records: Sequence[Record], path: str | Path) -> Path:
    """Time against instance size, one line per planner, one panel per family, log scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families = [f for f in dict.fromkeys(r.family for r in records)
                if len({r.size for r in records if r.family == f}) >= 3]
    engines = list(dict.fromkeys(r.engine for r in records))
    fig, axes = plt.subplots(1, len(families), figsize=(5 * len(families), 4), squeeze=False)
    for ax, family in zip(axes[0], families, strict=True):
        for engine in engines:
            pts = sorted((r.size, r.seconds) for r in records
                         if r.family == family and r.engine == engine and r.status == "solved")
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=engine)
        ax.set_yscale("log")
        ax.set_title(family)
        ax.set_xlabel({"room": "rooms in the grid", "blocks": "blocks"}.get(
            family, "atoms in the formula (4x4 Room)"))
        ax.set_ylabel("wall time (s), solved only")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(target, dpi=110)
    plt.close(fig)
    return target


def reading(records: Sequence[Record], limit: float = 60.0,
            fast: str = "fast-downward", slow: str = "ltl2pddl-vi") -> str:
    """The short reading the README quotes: the largest instance each planner solves
    within ``limit`` per family, where optimal planners agree, and the ratio of
    ``fast``'s time to ``slow``'s at the largest size both solve. Optimal planners are the
    ones whose UP class guarantees optimal plans (``registry.optimal``)."""
    from ltl2pddl.engines import registry
    from ltl2pddl.engines.status import PlanStatus

    lines = []
    families = list(dict.fromkeys(r.family for r in records if r.family in ("room", "blocks",
                                                                         "sequential")))
    engines = list(dict.fromkeys(r.engine for r in records))
    ok = [r for r in records if r.status == PlanStatus.SOLVED and r.valid and r.seconds <= limit]
    for family in families:
        best = {e: max((r.size for r in ok if r.family == family and r.engine == e),
                       default=None) for e in engines}
        unit = {"room": "rooms", "blocks": "blocks"}.get(family, "atoms")
        parts = [f"{e} {b} {unit}" if b is not None else f"{e} none" for e, b in best.items()]
        lines.append(f"- {family}: largest solved within {limit:g} s: " + ", ".join(parts))
        both = sorted({r.size for r in ok if r.family == family and r.engine == fast}
                      & {r.size for r in ok if r.family == family and r.engine == slow})
        if both:
            size = both[-1]
            t_fast = next(r.seconds for r in ok if (r.family, r.size, r.engine)
                          == (family, size, fast))
            t_slow = next(r.seconds for r in ok if (r.family, r.size, r.engine)
                          == (family, size, slow))
            lines.append(f"  at {size} {unit}, the largest both solve, {fast} takes "
                         f"{t_fast:.1f} s and {slow} {t_slow:.1f} s: ratio "
                         f"{t_fast / t_slow:.2f}")
    optimal_engines = [e for e in engines if e in registry.optimal_engines()]
    optimal = [r for r in records
               if r.status == PlanStatus.SOLVED and r.engine in optimal_engines]
    by_instance: dict[tuple[str, str], list[int | None]] = {}
    for r in optimal:
        by_instance.setdefault((r.family, r.instance), []).append(r.length)
    compared = {k: v for k, v in by_instance.items() if len(v) >= 2}
    disagree = [k for k, v in compared.items() if len(set(v)) > 1]
    invalid = [r for r in records if r.status == PlanStatus.INVALID
               or (r.status == PlanStatus.SOLVED and not r.valid)]
    for engine in engines:
        rates = sorted(r.states_per_second for r in ok
                       if r.engine == engine and r.states_per_second)
        if rates:
            most = max(r.states or 0 for r in ok if r.engine == engine)
            lines.append(f"- {engine} explored {rates[len(rates) // 2]:,.0f} product states "
                         f"per second (median over {len(rates)} solved instances; "
                         f"{rates[0]:,.0f}-{rates[-1]:,.0f}), at most {most:,} states")
    lines.append(f"- optimal planners ({', '.join(optimal_engines)}) agree on the "
                 f"plan length on {len(compared) - len(disagree)} of {len(compared)} instances "
                 f"that at least two of them solved; invalid plans: {len(invalid)}")
    return "\n".join(lines)


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench planners`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "planners", "every engine on growing Room, blocks and formula "
                "instances: planners.{csv,md,png}", _main)
    engines_argument(p, "default: all of " + ", ".join(registry.names()))
    planner_limits(p)
    p.add_argument("--workers", type=WORKERS, default=1,
                   help="planner calls at a time (default 1: no two calls share the "
                   "machine, so their times compare)")
    backend_argument(p)


def _main(args: argparse.Namespace) -> int:
    from ltl2pddl.backends import backend
    from ltl2pddl.engines.status import PlanStatus

    args.timeout = common.timeout(args)
    out = common.out_dir(args)
    names = ("planners.csv", "planners.md", "planners.png")
    common.check_engine_names(args.engines)
    arguments.refuse_existing(out, names, args.force)
    targets = [out / n for n in names]
    instances = _instances(args.seed, args.quick)
    engines = args.engines or list(registry.names())
    print(f"{len(instances)} instances x {len(engines)} engines, {args.timeout:g} s and "
          f"{args.memory_mb} MB each")
    records = run_comparison(instances, engines, args.timeout, args.memory_mb, _show,
                             backend(args.backend, args.workers))
    write_csv(records, targets[0])
    atomic_write_text(targets[1], markdown_table(records) + "\n", overwrite=True)
    plot(records, targets[2])
    print("\n" + markdown_table(records))
    print("\n" + reading(records, args.timeout))
    print(f"\nwrote {', '.join(str(t) for t in targets)}")
    invalid = [r for r in records if r.status == PlanStatus.INVALID
               or (r.status == PlanStatus.SOLVED and not r.valid)]
    return 1 if invalid else 0


def _instances(seed: int, quick: bool) -> list[Instance]:
    """Growing Room and blocks tasks and formula tasks, on rules learned once: lifted
    rules hold at every size."""
    from ltl2pddl.app.domains import room_model, symbolic_blocks_model

    print("learning the Room and blocks rules once (lifted: they hold at every size)")
    room, blocks = room_model(seed), symbolic_blocks_model(seed)
    return (
        room_instances(room, (3, 4, 5) if quick else ROOM_SIZES, seed)
        + blocks_instances(blocks, (3, 5, 8) if quick else BLOCK_COUNTS, seed)
        + formula_instances(room, (2, 4) if quick else FORMULA_LENGTHS, seed,
                            per_family=1 if quick else 3)
    )


def _show(r: Record) -> None:
    from ltl2pddl.engines.status import PlanStatus

    detail = f"len {r.length}" if r.status == PlanStatus.SOLVED else r.message[:60]
    print(f"  {r.instance:<28} {r.engine:<18} {r.status:<10} {r.seconds:6.1f} s  {detail}",
          flush=True)
