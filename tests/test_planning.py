"""Engines are guarded: missing ones named with their pip package, runaway ones killed."""

from __future__ import annotations

import pytest

from ltl2pddl.engines import solve as planning
from ltl2pddl.engines.solve import PlannerNotAvailable, up_engine_name


def test_missing_engine_names_its_pip_package(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(planning.ENGINES, "tamer", ("tamer-not-installed", "up-tamer"))
    with pytest.raises(PlannerNotAvailable, match="pip install up-tamer"):
        up_engine_name("tamer")


def test_unknown_engine_lists_the_known_ones() -> None:
    with pytest.raises(PlannerNotAvailable, match="choose one of fast-downward"):
        up_engine_name("lama")


def test_worker_is_killed_at_the_process_level_limit() -> None:
    """An engine that ignores UP's timeout is stopped by killing its process group;
    here the limit is shorter than the worker's start-up, so it must be killed."""
    request = {"domain": "(define (domain d))", "problem": "(define (problem p) (:domain d))",
               "engine": "pyperplan", "timeout": 100}
    reply = planning._run_worker(request, hard_limit=0.05, memory_mb=None)
    assert reply["status"] == "timeout"
    assert "killed" in reply["log"]
