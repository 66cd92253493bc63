"""A planner call's process: a forked child of the caller, with the hard limits a user
relies on (the timeout, the memory limit, nothing left behind), reused call after call.

These run real engines on Room products, so they are in the ``engines`` tier.
"""

from __future__ import annotations

import ast
import os
import random
import signal
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest

from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.engines import forked, registry, worker
from ltl2pddl.engines.bfs import shortest_plan
from ltl2pddl.engines.solve import quiet_up, solve
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.execution.replay import replay
from ltl2pddl.io.plans import plan_to_ground_actions
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from skills.room import RoomLayout, RoomWorld
from tests.processes import Recorded, processes

pytestmark = pytest.mark.engines

#: All 16 rooms of the default layout in a zig-zag order.
ZIGZAG = (16, 1, 13, 4, 11, 6, 15, 2, 9, 8, 3, 14, 5, 12, 7, 10)


def ordered(rooms: tuple[int, ...]) -> str:
    formula = f"At(r{rooms[-1]})"
    for room in reversed(rooms[:-1]):
        formula = f"At(r{room}) & F({formula})"
    return f"F({formula})"


def product_for(model: LearnedModel, formula: str, seed: int = 0) -> Any:
    world = RoomWorld(RoomLayout.named("default"))
    init = world.reset(seed=seed)
    automaton = ltl_to_automaton(parse_formula(formula, world.universe))
    return compile_product(model, world.universe, init, automaton), world, init, automaton


def own_children() -> set[int]:
    """The live (not zombie) processes this test process started and has not reaped."""
    me = os.getpid()
    return {pid for pid, (ppid, _, _) in processes().items() if ppid == me}


@pytest.fixture
def children() -> set[int]:
    """This process's children before the test (earlier tests may have left a server or a
    resource tracker running): a test's calls must add none."""
    return own_children()


def open_descriptors() -> int:
    return len(os.listdir("/proc/self/fd"))


def test_fifty_calls_in_a_row_stay_correct_and_leave_nothing_behind(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch, children: set[int]) -> None:
    """Every engine, one call after another on varied products: each plan is validated
    (``solve`` does), replays through the model and the automaton, and an optimal
    engine's is as short as BFS over the explicit product; afterwards no process,
    folder or file descriptor of theirs remains."""
    quiet_up()
    recorded = Recorded(monkeypatch)
    rng = random.Random(14)
    calls = [("fast-downward", None), ("fast-downward-opt", None), ("symk-opt", None),
             ("pyperplan", None), ("ltl2pddl-vi", 2048), ("enhsp", 2048),
             ("fast-downward", 4096)]
    descriptors = open_descriptors()
    for index in range(50):
        planner, memory_mb = calls[index % len(calls)]
        rooms = tuple(rng.sample(range(1, 17), rng.choice((1, 2, 3))))
        product, world, init, automaton = product_for(room_model, ordered(rooms),
                                                      seed=index)
        result = solve(product.problem, planner, timeout=60, memory_mb=memory_mb)
        assert result.solved, f"call {index} ({planner}): {result.message}"
        actions = plan_to_ground_actions(product.exported, result.plan)
        assert replay(room_model, world.universe, init, automaton, actions).accepted
        if registry.optimal(planner):
            bfs = shortest_plan(room_model, world.universe, init, automaton)
            assert bfs.plan is not None and len(actions) == len(bfs.plan), (index, planner)
        assert result.engine_seconds is not None and result.engine_seconds <= result.seconds
    assert len(recorded.groups) == 50  # every call in a child (value iteration: limited)
    assert recorded.left_behind() == []
    assert own_children() <= children
    assert not forked._LIVE_GROUPS and not forked._LIVE_DIRS
    assert open_descriptors() == descriptors


def test_an_engine_that_ignores_the_timeout_is_killed_at_it(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch, children: set[int]) -> None:
    """An engine that never looks at its deadline (one that sleeps, here) is killed at
    the timeout plus the grace, and the process table holds nothing of it."""
    recorded = Recorded(monkeypatch)
    product, *_ = product_for(room_model, ordered((3,)))

    def deaf(problem: Any, request: dict[str, Any]) -> Any:
        time.sleep(60)

    monkeypatch.setattr(worker, "solve_problem", deaf)
    started = time.monotonic()
    result = solve(product.problem, "pyperplan", timeout=0.5)
    took = time.monotonic() - started
    assert result.status is PlanStatus.TIMEOUT and "killed" in result.log
    assert 0.5 <= took < 0.5 + forked.GRACE_SECONDS + 0.5, took
    assert len(recorded.groups) == 1 and recorded.left_behind() == []
    assert own_children() <= children


def binary_counter(bits: int) -> Any:
    """A STRIPS problem whose one plan is ``2**bits - 1`` steps long: ``inc_i`` sets bit i
    and clears the bits below it, and needs them all set, so the states from all-off to
    all-on form a single chain. No search reaches the goal quickly, on any machine, and
    the problem needs no compiler before pyperplan can take it."""
    from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Problem

    on = [Fluent(f"on{i}", BoolType()) for i in range(bits)]
    off = [Fluent(f"off{i}", BoolType()) for i in range(bits)]
    problem = Problem(f"counter{bits}")
    for i in range(bits):
        problem.add_fluent(on[i], default_initial_value=False)
        problem.add_fluent(off[i], default_initial_value=True)
    for i in range(bits):
        inc = InstantaneousAction(f"inc{i}")
        inc.add_precondition(off[i])
        inc.add_effect(on[i], True)
        inc.add_effect(off[i], False)
        for j in range(i):
            inc.add_precondition(on[j])
            inc.add_effect(on[j], False)
            inc.add_effect(off[j], True)
        problem.add_action(inc)
    for i in range(bits):
        problem.add_goal(on[i])
    return problem


def test_pyperplan_which_ignores_the_timeout_is_stopped_at_it(
        monkeypatch: pytest.MonkeyPatch, children: set[int]) -> None:
    """The real engine: pyperplan ignores UP's timeout. Its search here must walk a chain
    of 2**22 states, minutes on any machine, so whatever this machine's speed it is the
    search that the timeout kills (a Room product either finished within the grace on a
    fast machine or spent the timeout in UP's compilers on a loaded one)."""
    quiet_up()
    recorded = Recorded(monkeypatch)
    started = time.monotonic()
    result = solve(binary_counter(22), "pyperplan", timeout=1.0)
    took = time.monotonic() - started
    assert result.status is PlanStatus.TIMEOUT and result.plan is None
    assert result.message == "no plan within 1 s" and "killed" in result.log, result.log
    assert took < 1.0 + forked.GRACE_SECONDS + 0.5, took
    assert len(recorded.groups) == 1 and recorded.left_behind() == []
    assert own_children() <= children


def test_the_memory_limit_stops_an_engine_process(
        room_model: LearnedModel, children: set[int]) -> None:
    """The limit holds for the call (in 16 MB neither the child's own work nor Fast
    Downward's Python driver fits), and UP's verdict on a crashed driver ("unsolvable",
    from the exit code) is not what the user reads."""
    quiet_up()
    product, *_ = product_for(room_model, ordered((3, 5)))
    result = solve(product.problem, "fast-downward", timeout=60, memory_mb=16)
    assert result.status is PlanStatus.MEMOUT, (result.message, result.log)
    assert result.message.startswith("out of memory (16 MB)"), result.message
    assert solve(product.problem, "fast-downward", timeout=60, memory_mb=4096).solved
    assert own_children() <= children


@pytest.mark.parametrize("engine", ["fast-downward", "enhsp", "pyperplan"])
def test_the_peak_memory_is_the_calls_not_the_callers(
        room_model: LearnedModel, engine: str) -> None:
    """The kernel's figure for a child process counts the pages of the process it was
    forked from: every engine once "used" the whole caller (314 MB in a benchmark). A
    caller holding 400 MB more must not change what a small call reports."""
    quiet_up()
    product, *_ = product_for(room_model, ordered((3, 5)))
    small = solve(product.problem, engine, timeout=60, memory_mb=4096)
    ballast = bytearray(400 << 20)
    ballast[::4096] = b"\1" * len(ballast[::4096])  # resident, not only reserved
    large = solve(product.problem, engine, timeout=60, memory_mb=4096)
    del ballast
    assert small.solved and large.solved
    assert small.peak_mb is not None and large.peak_mb is not None
    assert 0 < large.peak_mb < 250 and 0 < small.peak_mb < 250, (small.peak_mb,
                                                                 large.peak_mb)


def test_the_memory_limit_stops_an_engine_that_runs_in_the_child(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch) -> None:
    """An engine running in the child itself (pyperplan, value iteration, UP's compilers)
    may grow it by the limit and no more, whatever the caller's own size."""
    product, *_ = product_for(room_model, ordered((3,)))

    def greedy(problem: Any, request: dict[str, Any]) -> tuple[dict[str, Any], None]:
        hoard = bytearray(int(request["want_mb"]) << 20)
        return {"status": PlanStatus.UNSOLVABLE.value, "log": f"held {len(hoard)}"}, None

    monkeypatch.setattr(worker, "solve_problem", greedy)
    request = {"engine": "pyperplan", "want_mb": 256}
    assert forked.run(product.problem, request, 30, 64)["status"] == PlanStatus.MEMOUT
    assert forked.run(product.problem, request, 30, 512)["status"] == PlanStatus.UNSOLVABLE


def test_the_child_runs_in_its_own_session_folder_and_streams(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch,
        capfd: pytest.CaptureFixture[str]) -> None:
    """What the engine sees: a session of its own (killed as a group), the call's folder as
    its working and temporary folder (so a kill leaves no file of UP's, and Fast
    Downward's fixed file names cannot collide), SIGINT and SIGTERM neither blocked nor
    raising into the caller's handlers, and its output kept out of the caller's."""
    product, *_ = product_for(room_model, ordered((3,)))

    def report(problem: Any, request: dict[str, Any]) -> tuple[dict[str, Any], None]:
        print("this line must not reach the caller's output")
        seen = {
            "session": os.getsid(0) == os.getpid(),
            "cwd": os.getcwd(),
            "tmp": [tempfile.gettempdir(), os.environ["TMPDIR"]],
            "blocked": sorted(int(s) for s in signal.pthread_sigmask(signal.SIG_BLOCK, [])
                              if s in (signal.SIGINT, signal.SIGTERM)),
            "handlers": [signal.getsignal(signal.SIGINT) == signal.SIG_DFL,
                         signal.getsignal(signal.SIGTERM) == signal.SIG_DFL],
            "actions": len(problem.actions),
        }
        return {"status": PlanStatus.UNSOLVABLE.value, "log": repr(seen)}, None

    monkeypatch.setattr(worker, "solve_problem", report)
    previous = signal.signal(signal.SIGTERM, lambda *_: None)
    try:
        reply = forked.run(product.problem, {"engine": "fast-downward"}, 30, None)
    finally:
        signal.signal(signal.SIGTERM, previous)
    seen = ast.literal_eval(reply["log"])
    folder = seen["cwd"]
    assert Path(folder).name.startswith("ltl2pddl-engine-") and not Path(folder).exists()
    assert seen["session"] and seen["tmp"] == [folder, folder]
    assert seen["blocked"] == [] and seen["handlers"] == [True, True]
    assert seen["actions"] == len(product.problem.actions)
    assert "must not reach" not in capfd.readouterr().out


def test_a_child_that_dies_is_reported_and_reaped(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch,
        capfd: pytest.CaptureFixture[str], children: set[int]) -> None:
    """A planner process that dies without answering (a crash in an engine's C code, say)
    gives an error naming its last words, and leaves nothing."""
    product, *_ = product_for(room_model, ordered((3,)))

    def crash(problem: Any, request: dict[str, Any]) -> Any:
        print("segmentation fault in the engine", flush=True)
        os._exit(139)

    monkeypatch.setattr(worker, "solve_problem", crash)
    result = solve(product.problem, "fast-downward", timeout=30)
    assert result.status is PlanStatus.ERROR
    assert "engine process died: segmentation fault in the engine" in result.message
    assert "segmentation fault" not in capfd.readouterr().out
    assert own_children() <= children and not forked._LIVE_DIRS


def test_priced_products_are_solved_in_memory_by_every_engine_that_takes_costs(
        room_model: LearnedModel) -> None:
    """The child reads the problem itself, not PDDL text, so whatever kind the product
    has in memory is what the engine's UP class judges (its cost functions once made
    Fast Downward refuse it, and UP's compilers then dropped the costs). The optimal
    engines agree on the cheapest plan's cost."""
    quiet_up()
    world = RoomWorld(RoomLayout.named("default"))
    init = world.reset(seed=0)
    automaton = ltl_to_automaton(parse_formula(ordered((3, 5)), world.universe))

    def price(action: Any) -> float:
        return 1 + sum(ord(c) for c in "".join(action.args)) % 4

    product = compile_product(room_model, world.universe, init, automaton, costs=price)
    optimal_costs = set()
    for planner in registry.cost_engines():
        result = solve(product.problem, planner, timeout=60)
        assert result.solved, (planner, result.message)
        actions = plan_to_ground_actions(product.exported, result.plan)
        if registry.optimal(planner):
            optimal_costs.add(sum(price(a) for a in actions))
    assert len(optimal_costs) == 1, optimal_costs
