"""``bench formulas``: the families say what they are named for, and on a small task every
route finds a checked plan, the optimal ones of one length."""

from __future__ import annotations

import pytest

from ltl2pddl.app.bench import formulas
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.ltl import formula as ltl
from ltl2pddl.ltl.formula import parse_formula
from skills.room import RoomWorld


def _occurrences(f: ltl.Formula) -> int:
    return sum(1 for g in f.subformulas() if isinstance(g, ltl.Prop))


@pytest.mark.parametrize("family", formulas.FAMILIES)
@pytest.mark.parametrize("n", [2, 4, 8, 32])
def test_a_family_of_n_atoms_has_n_atom_occurrences(family: str, n: int) -> None:
    universe = RoomWorld().universe
    text = formulas.formula_text(family, n, [f"At({r})" for r in formulas.ROOMS])
    formula = parse_formula(text, universe)
    assert _occurrences(formula) == n
    temporal = {type(g) for g in formula.subformulas()}
    assert (ltl.Until in temporal) == (family == "mixed")
    if family == "sequential":  # nested: one eventuality inside the other, n deep
        depth, f = 0, formula
        while isinstance(f, ltl.Eventually):
            depth += 1
            f = f.operand.operands[-1] if isinstance(f.operand, ltl.And) else f.operand
        assert depth == n
    if n > len(formulas.ROOMS):  # repeated past the rooms, never twice in a row
        assert "At(r8) & F At(r8)" not in text


@pytest.mark.engines
@pytest.mark.parametrize("family", ["conjunctions", "recursive", "mixed"])
def test_every_route_finds_a_checked_plan_and_the_optimal_ones_agree(
        room_model: LearnedModel, family: str) -> None:
    inst = formulas.instance("room", model=room_model)
    [(n, task)] = formulas.tasks(inst, [family], [4])
    records = formulas.run_task(n, task, 60, None)
    routes = {r.route for r in records}
    assert {"ours-single", "ours-linear", "ours-auto"} <= routes
    assert ("ours-parallel" in routes) == (family == "conjunctions")
    assert all(r.status == "solved" for r in records), records
    assert not formulas.failures(records) and not formulas.disagreements(records)
