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

The argument checks of the public entry points live here too (``expect_type``,
``expect_int``, ``expect_float``), so that every entry point words a wrong argument the
same way ("parse_formula: formula must be a str, got int") and refuses it before it
reaches code that would fail on it with an AttributeError or a TypeError of its own.

This module imports only the standard library's ``math`` and ``numbers``: every other
module imports it.
"""

from __future__ import annotations

import math
import numbers

__all__ = ["ArgumentTypeError", "EngineError", "InputError", "Ltl2pddlError", "UnknownName",
           "expect_float", "expect_int", "expect_type", "kind_of"]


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


class TimeUp(EngineError):
    """The caller's time limit ran out before the work was done; the message says in
    which step (Spot's translation, the product's compilation). The command line reads it
    as a timeout (exit 3), not as a fault of the input."""


class ArgumentTypeError(InputError, TypeError):
    """An argument of the wrong Python type (a str where a Formula belongs, a str for a
    number). Both an ``InputError`` and a ``TypeError``, so ``except TypeError`` catches it
    as it caught the builtin error before, and ``except Ltl2pddlError`` as a user's mistake."""


# --------------------------------------------------------------------------------------------
# Argument checks at the public entry points. ``where`` names the argument as a caller wrote
# it, e.g. "solve: timeout"; the message adds what it must be and what it was.


def kind_of(value: object) -> str:
    """``value``'s type as a message names it: ``None`` for None, else the class name."""
    return "None" if value is None else type(value).__name__


def expect_type(value: object, kind: type | tuple[type, ...], where: str,
                expected: str | None = None) -> None:
    """Refuse ``value`` unless it is a ``kind``, with :class:`ArgumentTypeError` naming
    ``where`` and ``expected`` (by default the class names). A bool is no int here: ``True``
    passed for a count is a mistake, not a 1."""
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if isinstance(value, kinds) and (bool in kinds or not isinstance(value, bool)):
        return
    if expected is None:
        expected = " or ".join(f"a {k.__name__}" if k is not type(None) else "None"
                               for k in kinds)
    raise ArgumentTypeError(f"{where} must be {expected}, got {kind_of(value)}")


def _bounds(minimum: float | None, maximum: float | None, above: float | None) -> str:
    """The range as a message says it: `` > 0``, `` >= 1``, `` from 0 to 4294967295``."""

    def number(x: float) -> str:
        return str(x) if isinstance(x, int) else f"{x:g}"

    if above is not None:
        return f" > {number(above)}"
    if minimum is not None and maximum is not None:
        return f" from {number(minimum)} to {number(maximum)}"
    return f" >= {number(minimum)}" if minimum is not None else ""


def expect_int(value: object, where: str, minimum: int | None = None,
               maximum: int | None = None) -> int:
    """``value`` as a plain int, refused unless it is an integer (numpy's too, not a bool
    nor a float such as 1.5 or 2.0) within ``[minimum, maximum]``. Returning a plain int
    keeps numpy integers out of what is later written as JSON."""
    what = f"an int{_bounds(minimum, maximum, None)}"
    if not isinstance(value, numbers.Integral) or isinstance(value, bool):
        raise ArgumentTypeError(f"{where} must be {what}, got {kind_of(value)}")
    number = int(value)
    if (minimum is not None and number < minimum) or (maximum is not None and number > maximum):
        raise InputError(f"{where} must be {what}, got {number}")
    return number


def expect_float(value: object, where: str, minimum: float | None = None,
                 above: float | None = None) -> float:
    """``value`` as a plain float, refused unless it is a real number (an int will do, a
    bool or a str will not) that is finite, ``>= minimum`` and ``> above``. NaN fails every
    comparison, so it would slip through a range check written the usual way."""
    what = f"a finite number{_bounds(minimum, None, above)}"
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise ArgumentTypeError(f"{where} must be {what}, got {kind_of(value)}")
    number = float(value)
    if not math.isfinite(number) or (minimum is not None and number < minimum) or (
        above is not None and number <= above
    ):
        raise InputError(f"{where} must be {what}, got {value!r}")
    return number
