"""Engines are guarded: missing ones named with their pip package, runaway ones killed,
and what each can do is what unified-planning's engine classes say."""

from __future__ import annotations

import pytest

from ltl2pddl.engines import registry
from ltl2pddl.engines.registry import EngineSpec, PlannerNotAvailable
from ltl2pddl.engines.status import PlanStatus


def test_missing_engine_names_its_pip_package(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(registry.ENGINES, "tamer",
                        EngineSpec("tamer", "tamer-not-installed", "up-tamer", "TAMER"))
    with pytest.raises(PlannerNotAvailable, match="pip install up-tamer"):
        registry.require("tamer")
    assert "tamer" not in registry.optimal_engines()  # listed, but not installed


def test_unknown_engine_lists_the_known_ones() -> None:
    with pytest.raises(PlannerNotAvailable, match="choose one of fast-downward"):
        registry.require("lama")


def test_misspelt_engine_gets_the_nearest_name() -> None:
    with pytest.raises(PlannerNotAvailable,
                       match=r"'fast-downwrd-opt' \(did you mean fast-downward-opt\?\)"):
        registry.require("fast-downwrd-opt")


def test_capabilities_come_from_the_engine_classes() -> None:
    """UP 1.3's answers: pyperplan takes no action costs; ENHSP takes them but is
    satisficing; value iteration is optimal and reads the product's cost functions."""
    assert registry.optimal_engines() == ("fast-downward-opt", "symk-opt", "ltl2pddl-vi")
    assert registry.cost_engines() == ("fast-downward", "fast-downward-opt", "symk-opt",
                                       "enhsp", "ltl2pddl-vi")
    assert not registry.takes_action_costs("pyperplan")
    assert registry.engine("enhsp").java and not registry.engine("symk-opt").java


def test_statuses_are_plain_words() -> None:
    assert f"{PlanStatus.TOO_LARGE:<10}|" == "too-large |"
    assert PlanStatus.parse("memout") is PlanStatus.MEMOUT
    assert PlanStatus.SOLVED == "solved" and str(PlanStatus.INVALID) == "invalid"
    with pytest.raises(KeyError, match="unknown plan status 'done'"):
        PlanStatus.parse("done")
