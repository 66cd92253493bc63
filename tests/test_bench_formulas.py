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
    # Fast Downward's own search time is read from its log, for the targets to compare
    assert all(r.search_seconds is not None for r in records), records


def _row(route: str, n: int, search: float | None, status: str = "solved",
         planner: str = "fast-downward", compile_s: float = 0.01) -> formulas.FormulaRecord:
    return formulas.FormulaRecord("room", "sequential", n, route, planner, compile_s, 10, 10,
                                  0.5, status, 5 if status == "solved" else None,
                                  search_seconds=search)


def test_the_targets_say_which_tasks_miss_them() -> None:
    rows = [_row("plan4past", 8, 0.20), _row("ours-linear", 8, 0.05),
            _row("plan4past", 16, 0.20), _row("ours-linear", 16, 0.50, compile_s=0.2),
            _row("ours-single", 16, 0.10), _row("plan4past", 32, 0.30),
            _row("ours-linear", 32, None, status="timeout")]
    told = formulas.targets(rows)
    compile16 = next(t for t in told if t.startswith("ours-linear: compile ≤ 0.05 s"))
    assert compile16.endswith("NOT met") and "0.200 s (room sequential)" in compile16
    peer = next(t for t in told if "plan4past's" in t)
    assert "1 of 3 tasks, NOT met" in peer
    assert "room sequential n=16 fast-downward (0.500 against 0.200 s)" in peer
    assert "n=32 fast-downward (timeout against 0.300 s)" in peer
    single = next(t for t in told if "single automaton" in t)
    assert "0 of 1 tasks, NOT met" in single  # 0.5 s is more than twice 0.1 s
    within = formulas.targets([_row("ours-single", 16, 0.10), _row("ours-linear", 16, 0.205)])
    assert any("1 of 1 tasks, met" in t for t in within)  # 2x plus the tie


def test_the_search_time_is_fast_downwards_own() -> None:
    from ltl2pddl.app.bench.pddl_goals import search_seconds_of

    log = ("[t=0.9s, 14408 KB] Plan length: 664 step(s).\n"
           "[t=0.9s, 14408 KB] Search time: 0.940561s\n[t=0.9s] Total time: 0.956848s")
    assert search_seconds_of(log) == pytest.approx(0.940561)
    assert search_seconds_of("no search ran") is None
