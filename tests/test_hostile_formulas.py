"""Instructions too large to plan with are refused in time, with what to do instead."""

from __future__ import annotations

import pytest

from ltl2pddl.errors import InputError
from ltl2pddl.ltl import ltl_to_automaton
from ltl2pddl.ltl.spot_translate import AutomatonTooLarge, translate


def _eventualities(n: int) -> str:
    return " & ".join(f"F p{i}" for i in range(n))


def test_an_automaton_over_the_state_limit_is_refused_with_its_size() -> None:
    """F p0 & ... & F p5 needs 2^6 states."""
    with pytest.raises(AutomatonTooLarge, match=r"has 64 states, more than 10; split"):
        translate(_eventualities(6), "cosafe", max_states=10)
    assert translate(_eventualities(6), "cosafe").num_states() == 64


def test_a_translation_that_takes_too_long_is_stopped_and_refused(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Spot needs minutes for 14 eventualities (2^14 states) and cannot be interrupted; the
    translation runs in a child process that is killed at the limit. Spot's own cap
    reached, the automaton is too large; a caller's shorter limit reached, the time was
    short."""
    from ltl2pddl.ltl import spot_translate

    with pytest.raises(spot_translate.TranslationTimeout, match=r"Spot had 0.5 s"):
        translate(_eventualities(14), "cosafe", seconds=0.5)
    monkeypatch.setattr(spot_translate, "TRANSLATE_SECONDS", 0.5)
    with pytest.raises(AutomatonTooLarge, match=r"did not finish translating .* within 0.5 s"):
        translate(_eventualities(14), "cosafe", seconds=0.5)


def test_the_refusal_is_an_input_error_for_both_semantics() -> None:
    with pytest.raises(InputError, match="states, more than"):
        ltl_to_automaton(_eventualities(11))  # 2048 states
    # LTLf goes through the same limit
    with pytest.raises(AutomatonTooLarge, match=r"has \d+ states, more than 4"):
        translate(_eventualities(4), "ltlf", max_states=4)
