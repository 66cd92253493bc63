"""Spot's translation of a formula into a deterministic automaton, under limits.

Determinisation can explode: ``F p1 & ... & F pn`` needs ``2^n`` states, Spot takes 9 s
for n = 12 and hours for n = 20, and it cannot be interrupted from Python (it is C++
code). So the translation runs in a forked child that the caller kills when its time is
up, and an automaton with more states than planning can use is refused. The child also
reads and minimises Spot's automaton (the caller says how) and sends back the result.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import time
from collections.abc import Callable
from typing import Any, TypeVar

from ltl2pddl.errors import EngineError, InputError, TimeUp
from ltl2pddl.io.pipes import read_until
from ltl2pddl.ltl.formula import Semantics, _spot

T = TypeVar("T")

MAX_AUTOMATON_STATES = 2000
"""More states than this and the product's automaton fluents and sync actions (one per
edge) dwarf any domain; our own minimisation would also take minutes."""

TRANSLATE_SECONDS = 60.0
"""How long Spot may take for one formula."""


class AutomatonTooLarge(InputError):
    """The instruction's automaton is too large to build or to plan with: more states than
    ``MAX_AUTOMATON_STATES``, or Spot did not finish within ``TRANSLATE_SECONDS``."""


class TranslationTimeout(TimeUp):
    """The caller's time limit (shorter than ``TRANSLATE_SECONDS``) ran out while Spot
    translated: the formula may be fine, the time was short."""


def translate(text: str, semantics: Semantics, build: Callable[[Any], T] | None = None, *,
              max_states: int = MAX_AUTOMATON_STATES, seconds: float = TRANSLATE_SECONDS
              ) -> Any:
    """``build`` of Spot's deterministic Büchi automaton (state-based acceptance) of
    ``text`` (without ``build``, Spot's automaton itself), both run in a forked child that
    is killed when ``seconds`` are up: our own work on Spot's automaton (reading its
    edges, minimising) is as uninterruptible from Python as Spot's, and a caller's time
    limit must hold for all of it. The child sends ``build``'s result back pickled (it is
    this process's own code and data, never a user's), Spot's automaton as HOA text; an
    ``EngineError`` it raises is raised here."""
    if build is None:
        hoa = translate(text, semantics, lambda aut: aut.to_str("hoa"),
                        max_states=max_states, seconds=seconds)
        return _spot().automaton(hoa)
    if not hasattr(os, "fork"):  # no fork (Windows): translate here, without a time limit
        return build(_checked(_translate(text, semantics), text, max_states))
    reader, writer = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: translate, answer, and leave without Python's clean-up
        status = 1
        try:
            os.close(reader)
            aut = _translate(text, semantics)
            if aut.num_states() > max_states:
                answer: tuple[str, Any] = ("states", aut.num_states())
            else:
                try:
                    answer = ("built", build(aut))
                except EngineError as error:
                    answer = ("error", str(error))
            with os.fdopen(writer, "wb") as out:
                out.write(pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL))
            status = 0
        finally:
            os._exit(status)
    os.close(writer)
    try:
        answered = read_until(reader, time.monotonic() + seconds)
    finally:
        os.close(reader)
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
        with contextlib.suppress(ChildProcessError):
            os.waitpid(pid, 0)
    if answered is None and seconds < TRANSLATE_SECONDS:
        raise TranslationTimeout(f"the time was up while translating the formula: Spot "
                                 f"had {seconds:.3g} s of the time limit")
    if answered is None:
        raise AutomatonTooLarge(
            f"Spot did not finish translating {text!r} within {seconds:g} s: its deterministic "
            f"automaton is too large to plan with (a conjunction of n eventualities needs 2^n "
            f"states); split the instruction into smaller ones")
    if not answered:
        raise EngineError(f"Spot failed to translate {text!r}")
    kind, value = pickle.loads(answered)  # noqa: S301 - our own child's answer
    if kind == "states":
        raise AutomatonTooLarge(
            f"the automaton of {text!r} has {value} states, more than {max_states}; split "
            f"the instruction into smaller ones")
    if kind == "error":
        raise EngineError(value)
    result: T = value
    return result


def _translate(text: str, semantics: Semantics) -> Any:
    spot = _spot()
    if semantics == "cosafe":
        return spot.translate(text, "BA", "deterministic", "complete", "sbacc")
    return spot.to_finite(spot.translate(spot.from_ltlf(text), "BA", "deterministic", "sbacc"))


def _checked(aut: Any, text: str, max_states: int) -> Any:
    if aut.num_states() > max_states:
        raise AutomatonTooLarge(
            f"the automaton of {text!r} has {aut.num_states()} states, more than {max_states}; "
            f"split the instruction into smaller ones")
    return aut
