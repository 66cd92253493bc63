"""Lines the commands print alike: automata and time (``solve``, ``run``, ``solve --pddl``),
noise read in the data and operators left without rules (every ``learn``)."""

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


def rule_warnings(model: Any) -> list[str]:
    """What a user should hear about a model's rules before planning on it: none at all
    (nothing can be planned), or operators without one (the exported domain leaves them
    out, which a comment in domain.pddl alone hides)."""
    if not model.rules:
        return ["warning: the model has no rules, so no operator can be planned with: no "
                "transition in the data changed the state; collect more (--trajectories, "
                "--max-steps) or check that the operators can succeed"]
    missing = [op.name for op in model.signature.operators if not model.rules_for(op.name)]
    if not missing:
        return []
    names = ", ".join(missing)
    return [f"warning: no rule was learned for {names}: no transition in the data applied "
            f"{'it' if len(missing) == 1 else 'them'} successfully, so the exported domain "
            f"leaves {'it' if len(missing) == 1 else 'them'} out and no plan will use "
            f"{'it' if len(missing) == 1 else 'them'}"]
