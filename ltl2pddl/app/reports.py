"""Lines the commands print alike: automata and time (``solve``, ``run``, ``solve --pddl``),
noise read in the data (every ``learn``)."""

from __future__ import annotations

import time
from typing import Any


def state_name(automaton: Any, q: int) -> str:
    """An automaton state for people: ``q3``, or ``(q0,q2)`` for conjuncts side by side."""
    describe = getattr(automaton, "describe", None)
    return describe(q) if describe is not None else f"q{q}"


def automaton_line(automaton: Any) -> str:
    """How large the instruction's automaton is, or its conjuncts' automata side by side."""
    components = getattr(automaton, "components", None)
    if components is None:
        return f"automaton: {len(automaton.states)} states"
    sizes = "+".join(str(len(a.states)) for a in components)
    return (f"automata: {len(components)} conjuncts side by side ({sizes} states, against up "
            f"to {automaton.size} for one automaton)")


def no_time_to_plan(planner: str, started: float, timeout: float) -> str:
    """``--timeout`` used up before the planner could start (``started``: monotonic)."""
    return (f"{planner}: timeout after {time.monotonic() - started:.1f} s (the time was up "
            f"before planning: --timeout {timeout:g} s covers the automaton, the product and "
            f"the planner)")


def noise_line(metadata: dict[str, Any]) -> str | None:
    """How much of the data the clustering read as noise, for a user whose labels may miss
    or invent atoms; None where none was (clean data)."""
    noisy = sum(int(c.get("noisy", 0)) for c in metadata.get("clusters", []))
    total = int(metadata.get("transitions", 0))
    if not noisy or not total:
        return None
    return (f"{noisy} of {total} transitions ({100 * noisy / total:.1f}%) showed flipped "
            "atoms: each was read as its rule's effect seen through them")
