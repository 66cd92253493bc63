"""The project's exceptions: one root to catch, and a few categories under it.

Every exception that ltl2pddl, ``learners`` and ``skills`` raise on purpose derives from
:class:`Ltl2pddlError`, so a caller (the command line above all) can tell "the user asked
for something that cannot be done" from "the program is broken" with a single ``except``:
the first deserves one line that says what is wrong, the second a traceback.

Each category also derives from the builtin it replaces (as unified-planning's own
exceptions do), so code written against ``except ValueError`` or ``except KeyError``
keeps working. Specific exceptions live next to the code that raises them
(``FormulaError`` in ``ltl2pddl.ltl.formula``, ``InvalidPlan`` in
``ltl2pddl.engines.solve``, ...) and derive from one of these.

This module imports nothing: every other module imports it.
"""

from __future__ import annotations

__all__ = ["EngineError", "InputError", "Ltl2pddlError", "UnknownName"]


class Ltl2pddlError(Exception):
    """Root of every exception the project raises on purpose.

    Anything else that escapes is a bug; catching this one is how a caller reports a
    user's mistake without hiding the project's own.
    """


class InputError(Ltl2pddlError, ValueError):
    """Bad input from the caller: an argument out of range, a vocabulary that does not fit,
    a model or layout whose content contradicts itself. The message says what to change."""


class UnknownName(InputError, KeyError):
    """A name (domain, layout, predicate, operator, object, room, ...) that is not known.

    A ``KeyError`` as well, for the callers that look names up with ``try``/``except
    KeyError``; unlike a bare ``KeyError`` its text is the message, not the message's repr.
    """

    def __str__(self) -> str:
        return Exception.__str__(self)


class EngineError(Ltl2pddlError, RuntimeError):
    """Something the project runs failed or is missing: a planner, Spot, MONA, a skill's
    controller, or a search that gave up within its budget (too many states, too many
    tries). Not the caller's input as such, though other input may help."""
