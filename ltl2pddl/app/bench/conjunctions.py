"""Instructions whose automaton explodes: ``F At(r1) & ... & F At(rn)`` on the 4x4 Room,
compiled with one automaton (``2^n`` states) and with one automaton per conjunct run side
by side, then solved by Fast Downward. Each cell gets ``timeout`` seconds for the whole
task (translation, compilation, planning), as ``ltl2pddl solve --timeout`` does."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ltl2pddl.app import arguments
from ltl2pddl.app.bench import common
from ltl2pddl.app.options import bench_timeout_argument
from ltl2pddl.io.files import atomic_write_text
from ltl2pddl.ltl.spot_translate import MAX_AUTOMATON_STATES, AutomatonTooLarge, TranslationTimeout

COUNTS = (2, 4, 6, 8, 9, 10, 12)


@dataclass(frozen=True)
class ConjunctionRecord:
    conjuncts: int
    encoding: str
    automaton_states: int | None
    """States of the automaton (the joint states for the parallel encoding: how many the
    single automaton could need)."""
    sync_actions: int | None
    build_seconds: float
    """Spot's translation and the product's compilation."""
    plan_seconds: float | None
    status: str
    length: int | None


def run(model: Any, counts: Sequence[int] = COUNTS, planner: str = "fast-downward",
        timeout: float = 60.0, progress: Callable[[ConjunctionRecord], None] | None = None
        ) -> list[ConjunctionRecord]:
    from ltl2pddl.compile.product import ProductTimeout, compile_product
    from ltl2pddl.execution.plan import plan_task
    from ltl2pddl.ltl import parse_formula
    from ltl2pddl.ltl.conjunction import ConjunctionAutomaton, instruction_automaton
    from skills.room import RoomWorld

    world = RoomWorld()
    init = world.reset(seed=0)
    records = []
    for n in counts:
        formula = parse_formula(" & ".join(f"F At(r{i})" for i in range(1, n + 1)),
                                world.universe)
        for encoding in ("single", "parallel"):
            started = time.monotonic()
            deadline = started + timeout
            states = syncs = length = None
            plan_seconds = None
            try:
                automaton = instruction_automaton(formula, "cosafe", encoding, timeout)
                states = (automaton.size if isinstance(automaton, ConjunctionAutomaton)
                          else len(automaton.states))
                product = compile_product(model, world.universe, init, automaton,
                                          deadline=deadline)
                syncs = product.sync_actions
                built = time.monotonic() - started
                left = deadline - time.monotonic()
                if left <= 0:
                    status = "timeout"
                else:
                    task = plan_task(model, product, planner, timeout=left)
                    plan_seconds, status = task.seconds, str(task.status)
                    length = len(task.actions) if task.solved else None
            except ProductTimeout:
                built, status = time.monotonic() - started, "timeout (compiling)"
            except TranslationTimeout:
                built, status = time.monotonic() - started, "timeout (Spot)"
            except AutomatonTooLarge as error:  # Spot's own time cap or our state limit
                built = time.monotonic() - started
                status = ("timeout (Spot)" if "did not finish" in str(error)
                          else f"refused: over {MAX_AUTOMATON_STATES} automaton states")
            record = ConjunctionRecord(n, encoding, states, syncs, built, plan_seconds,
                                       status, length)
            records.append(record)
            if progress is not None:
                progress(record)
    return records


def table(records: Sequence[ConjunctionRecord]) -> str:
    lines = ["| conjuncts | encoding | automaton states | sync actions | translate + compile (s) "
             "| plan (s) | status | length |", "|---|---|---|---|---|---|---|---|"]
    for r in records:
        lines.append(
            f"| {r.conjuncts} | {r.encoding} | {r.automaton_states or '–'} | "
            f"{r.sync_actions if r.sync_actions is not None else '–'} | {r.build_seconds:.2f} | "
            f"{'–' if r.plan_seconds is None else f'{r.plan_seconds:.2f}'} | {r.status} | "
            f"{r.length if r.length is not None else '–'} |")
    return "\n".join(lines)


def add_parser(what: Any, command: Callable[..., argparse.ArgumentParser]) -> None:
    """``bench conjunctions`` and its options (``command``: the parser all benchmarks share)."""
    p = command(what, "conjunctions", "instructions whose automaton explodes (n "
                "eventualities: 2^n states), with one automaton and with one per conjunct "
                "side by side: conjunctions.md", _main)
    p.add_argument("--planner", default="fast-downward", help="default: %(default)s")
    bench_timeout_argument(p, "seconds per task, translation and compilation included")


def _main(args: argparse.Namespace) -> int:
    from ltl2pddl.app.domains import room_model
    from ltl2pddl.engines import registry

    out = common.out_dir(args)
    arguments.refuse_existing(out, ("conjunctions.md",), args.force)
    registry.require(args.planner)
    counts = (2, 6, 12) if args.quick else COUNTS
    timeout = common.timeout(args)
    print(f"F At(r1) & ... & F At(rn) for n in {', '.join(map(str, counts))}, both encodings, "
          f"{timeout:g} s each for the whole task; learning the Room rules once")

    def show(r: ConjunctionRecord) -> None:
        print(f"  n={r.conjuncts:<3} {r.encoding:<9} {r.status:<22} built in "
              f"{r.build_seconds:.2f} s", flush=True)

    records = run(room_model(args.seed), counts, args.planner, timeout, show)
    text = table(records)
    atomic_write_text(out / "conjunctions.md", text + "\n", overwrite=True)
    print("\n" + text + f"\n\nwrote {out / 'conjunctions.md'}")
    return 0
