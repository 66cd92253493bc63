"""``ltl2pddl solve --timeout`` bounds the whole task, not only the planner: Spot's
translation and the product's compilation count against it, and each stops with a
message saying where the time went."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from ltl2pddl.app import cli
from ltl2pddl.compile.product import ProductTimeout, compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.io.model_file import save_model
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from ltl2pddl.ltl.spot_translate import AutomatonTooLarge, TranslationTimeout
from skills.room import RoomWorld


def conjunction(n: int) -> str:
    """``F At(r1) & ... & F At(rn)``: a deterministic automaton of 2^n states."""
    return " & ".join(f"F At(r{i})" for i in range(1, n + 1))


def test_a_product_compilation_past_its_deadline_stops_and_says_how_far_it_got(
        room_model: LearnedModel) -> None:
    world = RoomWorld()
    init = world.reset(seed=0)
    automaton = ltl_to_automaton(parse_formula(conjunction(3), world.universe))
    with pytest.raises(ProductTimeout, match=r"after 0 of the automaton's \d+ edges "
                       r"\(8 live states\)"):
        compile_product(room_model, world.universe, init, automaton,
                        deadline=time.monotonic() - 1)
    product = compile_product(room_model, world.universe, init, automaton,
                              deadline=time.monotonic() + 600)
    assert product.sync_actions == 27  # a deadline not reached changes nothing


def test_spot_gets_the_seconds_it_is_given_and_a_short_limit_is_a_timeout() -> None:
    """Run out of a caller's short limit, the time was short (the formula may be fine);
    run out of Spot's own 60 s, the automaton is too large to plan with."""
    world = RoomWorld()
    formula = parse_formula(conjunction(12), world.universe)
    with pytest.raises(TranslationTimeout, match=r"while translating the formula: Spot had "
                       r"0\.05 s"):
        ltl_to_automaton(formula, seconds=0.05)
    assert not issubclass(TranslationTimeout, AutomatonTooLarge)


@pytest.mark.parametrize(("formula", "timeout", "because"), [
    (conjunction(12), "0.05", "the time was up while translating the formula"),
    ("F Visited(r3)", "0.001", ""),  # whichever step the time ran out in
])
def test_a_tiny_timeout_is_a_timeout_not_the_formulas_fault(
        room_model: LearnedModel, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        formula: str, timeout: str, because: str) -> None:
    model = save_model(room_model, tmp_path / "model.json")
    code = cli.main(["solve", "--model", str(model), "--formula", formula, "--encoding",
                     "single", "--timeout", timeout])
    captured = capsys.readouterr()
    assert code == 3, captured
    last = captured.out.strip().splitlines()[-1]
    assert last.startswith("fast-downward: timeout after ") and because in last, last
    assert "split" not in last and "too large" not in last and captured.err == ""


def test_solve_timeout_covers_the_compilation_of_an_exploding_product(
        room_model: LearnedModel, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Nine conjuncts as one automaton: 512 states and 19,683 edges. The automaton takes
    about 3 s to build, the product far longer than the 8 s given; the command stops at
    the limit with exit code 3, saying where the time went. On a loaded machine the time
    may run out in the translation itself: Spot's, and our reading and minimising of its
    automaton, run in a child that is killed at the limit, so that the limit holds
    however slow the machine is (8.5 s beside eight CPU burners on 2 cores)."""
    model = save_model(room_model, tmp_path / "model.json")
    started = time.monotonic()
    code = cli.main(["solve", "--model", str(model), "--formula", conjunction(9),
                     "--encoding", "single", "--timeout", "8"])
    took = time.monotonic() - started
    out = capsys.readouterr().out.strip().splitlines()
    assert code == 3, out
    assert out[-1].startswith("fast-downward: timeout after "), out[-1]
    assert any(f"the time was up while {step}" in out[-1] for step in (
        "translating the formula", "building the automaton", "compiling the product")), out[-1]
    assert took < 8 + 2, took
