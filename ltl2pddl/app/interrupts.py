"""Ctrl-C and SIGTERM as exceptions, and a record of them for when the exception is lost.

While a command runs, SIGINT and SIGTERM both raise KeyboardInterrupt, so that every
``finally`` (the planner workers' cleanup above all) runs. Python runs a signal's handler
wherever the main thread happens to be, and where that is a callback whose exceptions
Python only reports ("Exception ignored in ..."; logging's at-fork hook is one, run
whenever anything forks), the KeyboardInterrupt vanishes and the command would run on to
the end. So the handler also records the signal: long loops call
``raise_if_interrupted`` between units of work, and the command line checks the record
when a command returns.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

_RECEIVED: list[signal.Signals] = []
"""The signals received while the innermost ``signals_as_exceptions`` is active, first
first. Each context has a list of its own, so a signal recorded in one (a command run
from Python and interrupted) does not stop the work that follows it."""


@contextlib.contextmanager
def signals_as_exceptions() -> Iterator[list[signal.Signals]]:
    """SIGINT and SIGTERM raise KeyboardInterrupt and are recorded in the list yielded.
    SIGINT's handler is set too because a shell starts background jobs with SIGINT
    ignored, and the exit status should not depend on how the command was started. Only
    the main thread can set handlers; elsewhere (main called from a thread) nothing is
    changed."""
    if threading.current_thread() is not threading.main_thread():
        yield []
        return

    global _RECEIVED
    received: list[signal.Signals] = []

    def interrupt(signum: int, frame: Any) -> None:
        received.append(signal.Signals(signum))
        raise KeyboardInterrupt

    outer, _RECEIVED = _RECEIVED, received
    previous = {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield received
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        _RECEIVED = outer


def raise_if_interrupted() -> None:
    """Raise the KeyboardInterrupt of a signal whose own exception was swallowed."""
    if _RECEIVED:
        raise KeyboardInterrupt


def interrupted(signum: signal.Signals) -> int:
    """Stop what a signal left running (planner process groups and their folders: a
    worker has its own session, so it would outlive us), say so in one line, and return
    the shell's code for death by that signal (130 for SIGINT, 143 for SIGTERM)."""
    from ltl2pddl.engines.solve import stop_workers

    for s in (signal.SIGINT, signal.SIGTERM):  # a second Ctrl-C must not cut the cleanup
        signal.signal(s, signal.SIG_IGN)
    stop_workers()
    print(f"ltl2pddl: interrupted by {signum.name}", file=sys.stderr)
    return 128 + signum
