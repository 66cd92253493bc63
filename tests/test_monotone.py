"""The warning for formulas that seem to order atoms that never become false (Visited)."""

from __future__ import annotations

from pathlib import Path

import pytest

from ltl2pddl.app.cli import main
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom
from ltl2pddl.io.model_file import save_model
from ltl2pddl.ltl import parse_formula
from ltl2pddl.ltl.monotone import monotone_order_warnings, unordered_pairs
from ltl2pddl.ltl.samplers import ROOM_SUBGOAL, room_subgoals, sample_tasks, sequence
from skills.room import RoomWorld

ORDERED_VISITS = "F(Visited(r3) & F Visited(r2))"


def _warnings(text: str, model: LearnedModel) -> list[str]:
    formula = parse_formula(text, RoomWorld().universe, semantics="ltlf")
    return monotone_order_warnings(formula, model)


def test_ordered_visits_warn_and_suggest_at(room_model: LearnedModel) -> None:
    (message,) = _warnings(ORDERED_VISITS, room_model)
    assert message == (
        "Visited(r3) and Visited(r2) never become false once true (no rule deletes Visited), "
        "so F(Visited(r3) & F Visited(r2)) does not order them; to order them use "
        "At(r3), At(r2)"
    )


@pytest.mark.parametrize("text", [
    "F(At(r3) & F At(r2))",  # At becomes false again: a real order
    "F Visited(r3)",  # nothing to order
    "F Visited(r3) & F Visited(r2)",  # a conjunction states no order
    "F(Visited(r3) & F At(r2))",  # at r2 after having visited r3: the later atom can change
    "!Visited(r2) U (Visited(r3) & F Visited(r2))",  # the order stated by a guard
    "!F(Visited(r3) & F Visited(r2))",  # negated: not an instruction to order
])
def test_no_warning_where_the_order_is_real_or_absent(
    room_model: LearnedModel, text: str
) -> None:
    assert _warnings(text, room_model) == []


def test_only_the_later_atom_needs_to_be_monotone(room_model: LearnedModel) -> None:
    """Being at r3 after r2 was visited at any time: visiting r2 first satisfies it too."""
    (message,) = _warnings("F(At(r3) & F Visited(r2))", room_model)
    assert message.startswith("Visited(r2) never becomes false once true")
    assert message.endswith("to order them use At(r3), At(r2)")


def test_one_warning_per_chain_naming_every_link(room_model: LearnedModel) -> None:
    text = ("F(Visited(r3) & F(Visited(r2) & F Visited(r1)))"
            " | F((Visited(r5) | Visited(r6)) & X F Visited(r7))")
    universe = RoomWorld().universe
    pairs = {(str(p.earlier), str(p.later))
             for p in unordered_pairs(parse_formula(text, universe), room_model)}
    assert pairs == {("Visited(r3)", "Visited(r2)"), ("Visited(r2)", "Visited(r1)"),
                     ("Visited(r5)", "Visited(r7)"), ("Visited(r6)", "Visited(r7)")}
    first, second = _warnings(text, room_model)
    assert "Visited(r3), Visited(r2) and Visited(r1) never become" in first
    assert first.endswith("use At(r3), At(r2), At(r1)")
    assert "F((Visited(r5) | Visited(r6)) & X F Visited(r7))" in second


def test_monotone_is_judged_from_the_model_not_the_name(room_model: LearnedModel) -> None:
    """With no rule at all nothing is ever deleted: At orders nothing either, and there is
    no non-monotone atom to suggest."""
    frozen = LearnedModel(room_model.signature, ())
    (message,) = _warnings("F(At(r3) & F At(r2))", frozen)
    assert "(no rule deletes At)" in message and "to order them" not in message


def test_long_chain_gives_one_warning(room_model: LearnedModel) -> None:
    """Every link of a chain that revisits rooms is a pair; one message for the chain."""
    atoms = room_subgoals([f"r{1 + i % 16}" for i in range(40)], "Visited")
    pairs = unordered_pairs(sequence(atoms), room_model)
    assert len(pairs) == 16  # each room follows one other room, in a cycle
    assert len(monotone_order_warnings(sequence(atoms), room_model)) == 1


def test_sampled_room_tasks_order_something_by_default(room_model: LearnedModel) -> None:
    rooms = [f"r{i}" for i in range(1, 17)]
    assert ROOM_SUBGOAL == "At"
    assert room_subgoals(rooms)[0] == Atom("At", ("r1",))
    universe = RoomWorld().universe
    for atoms, warned in ((room_subgoals(rooms), False),
                          (room_subgoals(rooms, "Visited"), True)):
        tasks = sample_tasks("sequential", atoms, 10, seed=0)
        assert {bool(monotone_order_warnings(parse_formula(t.text, universe), room_model))
                for t in tasks} == {warned}


@pytest.fixture(scope="module")
def model_file(room_model: LearnedModel, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("model") / "model.json"
    save_model(room_model, path)
    return path


@pytest.mark.engines
def test_solve_prints_the_warning_once_on_stderr(
    model_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["solve", "--model", str(model_file), "--formula", ORDERED_VISITS,
                 "--planner", "fast-downward"])
    captured = capsys.readouterr()
    assert code == 0, captured
    warnings = [line for line in captured.err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and "use At(r3), At(r2)" in warnings[0]
    assert "warning" not in captured.out
