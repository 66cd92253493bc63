""""No plan exists" only on the engine's own proof.

Every engine is starved, killed and started without its binary on a solvable task, and
must answer out of memory, an error or a timeout, never unsolvable; on an unsolvable task
each must still say unsolvable. UP's wrappers read a crash as "no plan found" (Fast
Downward's driver failing under a memory limit, ENHSP exiting 0 after its own
OutOfMemoryError), which is the wrong answer a user cannot tell from a right one.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
from pathlib import Path
from typing import Any

import pytest

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.engines import forked, registry
from ltl2pddl.engines.registry import PlannerNotAvailable
from ltl2pddl.engines.solve import PlanResult, quiet_up, solve
from ltl2pddl.engines.status import PlanStatus
from ltl2pddl.engines.worker import driver_verdict, verdict
from tests.test_planner_calls import binary_counter, ordered, product_for

pytestmark = pytest.mark.engines

DRIVEN = ("fast-downward", "fast-downward-opt", "symk-opt")
"""Engines that Fast Downward's Python driver runs."""
BINARIES = (*DRIVEN, "enhsp")
"""Engines that run as programs of their own; pyperplan and value iteration run in the
call's process."""


def switches(count: int) -> Any:
    """``count`` independent switches to turn on: one plan of ``count`` steps, found by any
    search at once, but pyperplan's grounding and value iteration's states grow with it."""
    from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Problem

    problem = Problem(f"switches{count}")
    for i in range(count):
        on = Fluent(f"on{i}", BoolType())
        problem.add_fluent(on, default_initial_value=False)
        turn = InstantaneousAction(f"turn{i}")
        turn.add_effect(on, True)
        problem.add_action(turn)
        problem.add_goal(on)
    return problem


def never_unsolvable(result: PlanResult, context: Any) -> None:
    assert result.status is not PlanStatus.UNSOLVABLE, (context, result.message,
                                                        result.log[-600:])


def test_a_driver_is_unsolvable_only_by_its_own_verdict() -> None:
    """Fast Downward's and SymK's exit codes, as their driver logs them, decide: UP reads
    a driver's traceback (exit 1) as "no plan found", which would be told as unsolvable."""
    no_plan = PlanStatus.UNSOLVABLE
    crash = ("Traceback (most recent call last):\n  ...\nImportError: libc.so.6: failed to "
             "map segment from shared object")
    assert driver_verdict(no_plan, crash) is PlanStatus.ERROR
    assert driver_verdict(no_plan, "translate exit code: 0\nsearch exit code: 11") is no_plan
    assert driver_verdict(no_plan, "translate exit code: 10") is no_plan
    assert driver_verdict(PlanStatus.ERROR, "preprocess exit code: 0\nsearch exit code: 22"
                          ) is PlanStatus.MEMOUT
    assert driver_verdict(no_plan, "translate exit code: 21") is PlanStatus.TIMEOUT
    for code in (0, 1, 3, -9, 35):  # no plan, resources after a plan was due, a signal
        assert driver_verdict(no_plan, f"translate exit code: 0\nsearch exit code: {code}"
                              ) is PlanStatus.ERROR, code
    assert driver_verdict(PlanStatus.SOLVED, "") is PlanStatus.SOLVED


def test_enhsp_is_unsolvable_only_in_its_own_words() -> None:
    """UP's ENHSP wrapper calls any run that exits 0 without a plan file unsolvable."""
    no_plan = PlanStatus.UNSOLVABLE
    assert verdict("enhsp", no_plan, "Expanded Nodes:10\nProblem unsolvable\n") is no_plan
    assert verdict("enhsp", no_plan, "Grounding..\nGrounding Time: 370\n") is PlanStatus.ERROR
    oom = 'Exception in thread "main" java.lang.OutOfMemoryError: Java heap space'
    assert verdict("enhsp", no_plan, oom) is PlanStatus.MEMOUT
    assert verdict("pyperplan", no_plan, "MemoryError") is PlanStatus.MEMOUT


@pytest.mark.parametrize("engine", registry.names())
def test_every_engine_still_proves_an_unsolvable_task(room_model: LearnedModel,
                                                      engine: str) -> None:
    """The checks above take nothing from a real proof: one cannot be in two rooms."""
    quiet_up()
    product, *_ = product_for(room_model, "F(At(r3) & At(r5))")
    result = solve(product.problem, engine, timeout=120)
    assert result.status is PlanStatus.UNSOLVABLE, (result.message, result.log[-600:])
    assert result.message == "no plan exists"


STARVED = {
    "fast-downward": (lambda model: product_for(model, ordered((3, 5)))[0].problem,
                      (16, 20, 30, 45, 70, 2048)),
    "fast-downward-opt": (lambda model: product_for(model, ordered((3, 5)))[0].problem,
                          (16, 20, 30, 45, 70, 2048)),
    "symk-opt": (lambda model: product_for(model, ordered((3, 5)))[0].problem,
                 (16, 20, 30, 45, 70, 2048)),
    # 65,536 states in a chain: more than a 16 MB heap holds (72 MB less the VM's own).
    "enhsp": (lambda model: binary_counter(16), (20, 40, forked.JAVA_MIN_MB, 2048)),
    "pyperplan": (lambda model: switches(150), (20, 2048)),
    "ltl2pddl-vi": (lambda model: switches(14), (20, 2048)),
}
"""For each engine, a solvable task and limits from one it cannot run in to one it solves
in."""


@pytest.mark.parametrize("engine", registry.names())
def test_a_starved_engine_is_never_unsolvable_on_a_solvable_task(
        room_model: LearnedModel, engine: str) -> None:
    """From a limit the engine cannot start in to one it solves in: out of memory or an
    error, and a plan once there is room, never "no plan exists"."""
    quiet_up()
    task, limits = STARVED[engine]
    problem = task(room_model)
    seen = set()
    for mb in limits:
        result = solve(problem, engine, timeout=120, memory_mb=mb)
        never_unsolvable(result, mb)
        seen.add(result.status)
        if result.status is PlanStatus.MEMOUT:
            assert result.message.startswith(f"out of memory ({mb} MB)"), result.message
    assert PlanStatus.MEMOUT in seen and PlanStatus.SOLVED in seen, seen


def test_a_java_engine_is_not_started_under_less_than_its_vm_needs(
        room_model: LearnedModel) -> None:
    """A limit the Java VM alone breaks is a memory-out at once, saying what would do."""
    product, *_ = product_for(room_model, ordered((3,)))
    result = solve(product.problem, "enhsp", timeout=60, memory_mb=forked.JAVA_MIN_MB - 1)
    assert result.status is PlanStatus.MEMOUT
    assert f"give it at least {forked.JAVA_MIN_MB}" in result.message, result.message
    assert forked.java_heap_option(forked.JAVA_MIN_MB) == "-Xmx16m"


@pytest.fixture
def first_engine_process_killed(monkeypatch: pytest.MonkeyPatch) -> None:
    """The first program the engine starts is killed as soon as it runs (as the kernel's
    out-of-memory killer or a user would). Set in this process, the fork inherits it."""
    original = subprocess.Popen.__init__

    def init(self: subprocess.Popen[Any], *args: Any, **kwargs: Any) -> None:
        original(self, *args, **kwargs)
        os.kill(self.pid, signal.SIGKILL)

    monkeypatch.setattr(subprocess.Popen, "__init__", init)


@pytest.mark.parametrize("engine", BINARIES)
def test_a_killed_engine_process_is_an_error_that_says_so(
        room_model: LearnedModel, engine: str, first_engine_process_killed: None) -> None:
    product, *_ = product_for(room_model, ordered((3, 5)))
    result = solve(product.problem, engine, timeout=60, memory_mb=2048)
    assert result.status is PlanStatus.ERROR, (result.message, result.log[-600:])
    program = "java" if engine == "enhsp" else "fast-downward.py"
    assert result.message.endswith(f"the engine process {program} was killed by SIGKILL"), \
        result.message


@pytest.mark.parametrize(("engine", "search"), [
    ("pyperplan", "up_pyperplan.engine._search"),
    ("ltl2pddl-vi", "ltl2pddl.engines.vi.engine._search"),
])
def test_a_killed_engine_in_the_call_process_is_an_error(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch, engine: str,
        search: str) -> None:
    """Pyperplan and value iteration search in the call's own process: killed in their
    search, the call has no reply, and says that its process died."""
    def killed(*args: Any, **kwargs: Any) -> Any:
        os.kill(os.getpid(), signal.SIGKILL)

    monkeypatch.setattr(search, killed)
    product, *_ = product_for(room_model, ordered((3, 5)))
    result = solve(product.problem, engine, timeout=60, memory_mb=2048)
    assert result.status is PlanStatus.ERROR, (result.message, result.log[-600:])
    assert "engine process died" in result.message, result.message


def _fast_downward_without_builds(tmp_path: Path, engine: str) -> tuple[str, str]:
    """A copy of the engine's driver whose compiled planner is missing (a broken
    install): the driver's path, and the copy's."""
    import up_fast_downward
    import up_symk

    package = up_symk if engine.startswith("symk") else up_fast_downward
    home = Path(package.__file__).parent / ("symk" if package is up_symk else "downward")
    copy = tmp_path / "driver-without-builds"
    copy.mkdir()
    shutil.copy(home / "fast-downward.py", copy)
    shutil.copytree(home / "driver", copy / "driver")
    return str(home / "fast-downward.py"), str(copy / "fast-downward.py")


@pytest.mark.parametrize("engine", DRIVEN)
def test_a_driver_without_its_planner_binary_is_an_error(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
        engine: str) -> None:
    real, broken = _fast_downward_without_builds(tmp_path, engine)
    original = subprocess.Popen.__init__

    def init(self: subprocess.Popen[Any], args: Any, *rest: Any, **kwargs: Any) -> None:
        args = [broken if str(a) == real else a for a in args]
        original(self, args, *rest, **kwargs)

    monkeypatch.setattr(subprocess.Popen, "__init__", init)
    product, *_ = product_for(room_model, ordered((3, 5)))
    result = solve(product.problem, engine, timeout=60, memory_mb=2048)
    assert result.status is PlanStatus.ERROR, (result.message, result.log[-600:])


def test_a_java_engine_without_java_is_refused_at_the_door_or_an_error_at_start(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """No ``java`` on PATH: refused before any work, naming what to install. A ``java``
    that vanishes between the check and the start: an error naming the missing file."""
    product, *_ = product_for(room_model, ordered((3,)))
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(PlannerNotAvailable, match="no `java` is on PATH.*default-jre"):
        solve(product.problem, "enhsp", timeout=60)
    monkeypatch.undo()
    original = subprocess.Popen.__init__
    gone = str(tmp_path / "java")

    def init(self: subprocess.Popen[Any], args: Any, *rest: Any, **kwargs: Any) -> None:
        original(self, [gone if a == "java" else a for a in args], *rest, **kwargs)

    monkeypatch.setattr(subprocess.Popen, "__init__", init)
    result = solve(product.problem, "enhsp", timeout=60)
    assert result.status is PlanStatus.ERROR
    assert result.message == f"the engine could not start: {gone} is missing", result.message
