"""Instructions whose automaton explodes: ``F At(r1) & ... & F At(rn)`` on the 4x4 Room,
compiled with one automaton (``2^n`` states) and with one automaton per conjunct run side
by side, then solved by Fast Downward. Each cell gets ``timeout`` seconds for the whole
task (translation, compilation, planning), as ``ltl2pddl solve --timeout`` does."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from ltl2pddl.ltl.spot_translate import (
    MAX_AUTOMATON_STATES,
    AutomatonTooLarge,
    TranslationTimeout,
)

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
