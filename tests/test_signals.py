"""Signals, the hard timeout and exit codes: what a script or a user pressing Ctrl-C relies on.

A planner call runs in a forked child that leads its own session, so nothing stops it
when ``ltl2pddl`` dies: these tests check that SIGTERM and SIGINT kill every planner
process group and remove the engine folders, exit 143 / 130 with one line, that
``--timeout`` stops an engine within its margin, and that ``solve`` answers in the
README's exit codes.

Processes are found by scanning ``/proc`` (psutil is not a dependency), and only those
of the command under test (its children and their process groups), since other planner
runs may share the machine.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from ltl2pddl.app import cli
from ltl2pddl.app.commands import solve as solve_command
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.engines import forked
from ltl2pddl.engines import solve as planning
from ltl2pddl.engines.worker import engine_timeout
from ltl2pddl.io.model_file import save_model
from tests.processes import Recorded, blocked, engine_folder, in_group, processes

#: Long tasks for the engines under test (a few seconds each, now that a call costs no
#: start-up), as ``ltl2pddl solve`` arguments. Optimal Fast Downward: a 7-block tower
#: built top first, which makes it unstack again and again (about 7 s here). pyperplan:
#: all 16 rooms of the default layout in a zig-zag order and back (over 5 s).
ZIGZAG = (16, 1, 13, 4, 11, 6, 15, 2, 9, 8, 3, 14, 5, 12, 7, 10)
TOWER = ("red", "blue", "green", "yellow", "purple", "orange", "cyan")


def sequence(atoms: list[str]) -> str:
    formula = atoms[-1]
    for atom in reversed(atoms[:-1]):
        formula = f"{atom} & F({formula})"
    return f"F({formula})"


def zigzag_formula() -> str:
    return sequence([f"At(r{room})" for room in ZIGZAG + tuple(reversed(ZIGZAG))[1:]])


def tower_formula() -> str:
    return sequence([f"On({a},{b})" for a, b in zip(TOWER, TOWER[1:], strict=False)])


@pytest.fixture(scope="module")
def model_file(room_model: LearnedModel, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return save_model(room_model, tmp_path_factory.mktemp("signals") / "model.json")


@pytest.fixture(scope="module")
def blocks_model_file(blocks_model: LearnedModel,
                      tmp_path_factory: pytest.TempPathFactory) -> Path:
    return save_model(blocks_model, tmp_path_factory.mktemp("signals") / "blocks.json")


def long_task(planner: str, room: Path, blocks: Path) -> list[str]:
    # one automaton: the witnesses (auto's choice for ordered visits from 5 atoms) solve
    # these in about a second
    if planner == "pyperplan":
        return ["--model", str(room), "--formula", zigzag_formula(), "--encoding", "single"]
    return ["--model", str(blocks), "--domain", "blocks", "--layout", str(len(TOWER)),
            "--formula", tower_formula(), "--encoding", "single"]


def wait_for_worker(parent: int, seconds: float = 120.0) -> int:
    """The pid of the planner call's child that ``parent`` forked, once it runs in its
    own session and folder."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        for pid, (ppid, pgrp, _) in processes().items():
            if ppid == parent and pgrp == pid and engine_folder(pid) is not None:
                return pid
        time.sleep(0.2)
    raise AssertionError(f"no planner process started within {seconds} s")


def interrupt_solve(task: list[str], planner: str, signum: signal.Signals
                    ) -> tuple[subprocess.CompletedProcess[str], int, Path]:
    """Start ``ltl2pddl solve`` on a long task (its worker runs for three seconds or
    more), send ``signum`` one second into the worker's run, and return the finished command, the
    worker's process group and its folder."""
    command = [sys.executable, "-m", "ltl2pddl.app.cli", "solve", *task,
               "--planner", planner, "--timeout", "120"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        worker = wait_for_worker(proc.pid)
        folder = engine_folder(worker)
        assert folder is not None
        time.sleep(1.0)
        assert proc.poll() is None and in_group(worker), "planned before the signal: " \
            "find a longer task"
        assert not blocked(worker) & {signal.SIGINT, signal.SIGTERM}, "held at its start, " \
            "and still blocked for the engines it starts"
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
    finally:  # on a failed check, still let it clean up: SIGKILL would orphan the worker
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()
    return subprocess.CompletedProcess(command, proc.returncode, out, err), worker, folder


@pytest.mark.engines
@pytest.mark.parametrize(("planner", "signum", "code"), [
    ("fast-downward-opt", signal.SIGTERM, 143),
    ("pyperplan", signal.SIGINT, 130),
])
def test_a_signal_stops_every_planner_process_and_exits_with_its_code(
    model_file: Path, blocks_model_file: Path, planner: str, signum: signal.Signals, code: int
) -> None:
    task = long_task(planner, model_file, blocks_model_file)
    done, worker, folder = interrupt_solve(task, planner, signum)
    assert done.returncode == code, done.stderr
    assert done.stderr.splitlines() == [f"ltl2pddl: interrupted by {signum.name}"]
    assert in_group(worker) == [], "planner processes outlived the command"
    assert not folder.exists(), f"the engine folder {folder} was left behind"


@pytest.mark.engines
def test_timeout_is_a_hard_limit_that_leaves_nothing_behind(
    blocks_model_file: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str]
) -> None:
    """Optimal Fast Downward needs seconds on this task; with ``--timeout 1`` the call is
    stopped at the deadline (plus ``forked.GRACE_SECONDS``, not the 15 s it once added),
    ``solve`` exits 3 and no engine process or folder remains."""
    recorded = Recorded(monkeypatch)
    code = cli.main(["solve", *long_task("fast-downward-opt", Path(), blocks_model_file),
                     "--planner", "fast-downward-opt", "--timeout", "1"])
    out = capsys.readouterr().out
    assert code == 3, out
    report = out.strip().splitlines()[-1]
    print(report)  # "fast-downward-opt: timeout after 1.5 s (...)": the time, for a reader
    assert report.startswith("fast-downward-opt: timeout after "), out
    assert len(recorded.groups) == 1 and len(recorded.folders) == 1
    assert recorded.left_behind() == []


@pytest.mark.engines
def test_solve_exits_1_when_the_formula_cannot_be_satisfied(
    model_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = cli.main(["solve", "--model", str(model_file), "--formula", "false",
                     "--planner", "pyperplan", "--timeout", "60"])
    assert code == 1, capsys.readouterr().out


def test_main_turns_sigterm_into_one_line_and_exit_143(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """SIGTERM during a command unwinds it like Ctrl-C (``finally`` blocks run) instead of
    killing the interpreter on the spot, and main restores the handlers it set."""
    unwound = []

    def command(args: Any) -> int:
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(30)  # the handler raises here
        finally:
            unwound.append(True)
        return 0

    monkeypatch.setattr(solve_command, "_solve", command)
    before = signal.getsignal(signal.SIGTERM)
    assert cli.main(["solve", "--model", "m.json", "--formula", "true"]) == 143
    assert unwound == [True]
    assert capsys.readouterr().err.splitlines() == ["ltl2pddl: interrupted by SIGTERM"]
    assert signal.getsignal(signal.SIGTERM) == before


def test_main_turns_ctrl_c_into_one_line_and_exit_130(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def command(args: Any) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(solve_command, "_solve", command)
    assert cli.main(["solve", "--model", "m.json", "--formula", "true"]) == 130
    assert capsys.readouterr().err.splitlines() == ["ltl2pddl: interrupted by SIGINT"]


@pytest.fixture
def sleeper(tmp_path: Path) -> Iterator[subprocess.Popen[bytes]]:
    """A process in its own session, as a planner call's child is, registered like one."""
    proc = subprocess.Popen(["sleep", "60"], start_new_session=True)
    forked._LIVE_GROUPS.add(proc.pid)
    forked._LIVE_DIRS.add(str(tmp_path / "engine"))
    (tmp_path / "engine").mkdir()
    yield proc
    proc.kill()
    proc.wait()
    forked._LIVE_GROUPS.discard(proc.pid)
    forked._LIVE_DIRS.discard(str(tmp_path / "engine"))


def test_stop_workers_kills_the_live_groups_and_removes_their_folders(
    sleeper: subprocess.Popen[bytes], tmp_path: Path
) -> None:
    planning.stop_workers()
    assert sleeper.wait(timeout=5) == -signal.SIGKILL
    assert not (tmp_path / "engine").exists()
    assert not forked._LIVE_GROUPS and not forked._LIVE_DIRS


def test_the_engine_gets_what_is_left_until_the_deadline() -> None:
    """Start-up counts against the user's timeout: the engine is given the time left."""
    now = time.time()
    assert engine_timeout({"timeout": 60.0}) == 60.0  # no deadline: as asked
    assert 9.0 < engine_timeout({"timeout": 60.0, "deadline": now + 10}) <= 10.0  # type: ignore[operator]
    assert engine_timeout({"timeout": 5.0, "deadline": now + 10}) == 5.0
    assert engine_timeout({"timeout": 5.0, "deadline": now - 1}) < 0  # type: ignore[operator]
