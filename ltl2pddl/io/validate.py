"""Typed reads of decoded JSON that name the field at fault.

A model or dataset file is edited by hand, produced by other tools or truncated, so every
field is checked for its JSON type before use: ``bool("false")`` is ``True`` and a
negative index wraps silently in Python, which would turn a mistake into a wrong answer.
Each getter takes the field's path (``rules[0].precondition[2].positive``) and raises
:class:`~ltl2pddl.io.files.FileFormatError` with it, so the message says which field to
fix; the loader adds the file's name in front.
"""

from __future__ import annotations

import math
from typing import Any

from ltl2pddl.io.files import FileFormatError

# Deeper than anything we write (metadata is a few levels), and far below the stack depth
# that would make copying or re-encoding it fail.
MAX_METADATA_DEPTH = 64


def _found(value: object) -> str:
    """What the file holds instead, in JSON's words (``the string 'false'``)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        text = value if len(value) <= 40 else value[:37] + "..."
        return f"the string {text!r}"
    if isinstance(value, int | float):
        return f"the number {value!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def fail(path: str, expected: str, value: object) -> FileFormatError:
    """The error for ``path``: what was expected, and what the file holds."""
    return FileFormatError(f"{path}: expected {expected}, found {_found(value)}")


def required(data: dict[str, Any], key: str, path: str) -> Any:
    """``data[key]``, or an error naming the missing field."""
    if key not in data:
        raise FileFormatError(f"{sub(path, key)}: missing")
    return data[key]


def sub(path: str, key: str | int) -> str:
    """The path of a member: ``sub("rules", 0)`` is ``rules[0]``."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def as_object(value: Any, path: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise fail(path, "an object", value)
    return value


def as_list(value: Any, path: str, length: int | None = None) -> list[Any]:
    if not isinstance(value, list):
        raise fail(path, "a list" if length is None else f"a list of {length}", value)
    if length is not None and len(value) != length:
        raise fail(path, f"a list of {length}", value)
    return value


def as_bool(value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        raise fail(path, "a boolean (true or false)", value)
    return value


def as_str(value: Any, path: str) -> str:
    if not isinstance(value, str) or not value:
        raise fail(path, "a non-empty string", value)
    return value


def as_int(value: Any, path: str, *, low: int = 0, high: int | None = None) -> int:
    """An integer in ``[low, high)``; JSON's ``true`` is not one (Python says it is)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise fail(path, "an integer", value)
    if high is not None and high <= low:
        raise FileFormatError(f"{path}: {value!r} is an index into an empty list")
    if value < low or (high is not None and value >= high):
        span = f"at least {low}" if high is None else f"in {low}..{high - 1}"
        raise fail(path, f"an integer {span}", value)
    return value


def as_number(value: Any, path: str, *, low: float | None = None,
              high: float | None = None) -> float:
    """A finite number in ``[low, high]``: ``NaN`` (which Python's JSON reads) is refused."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise fail(path, "a finite number", value)
    if (low is not None and value < low) or (high is not None and value > high):
        raise fail(path, f"a number in [{low}, {high}]", value)
    return float(value)


def as_str_list(value: Any, path: str) -> list[str]:
    items = as_list(value, path)
    return [as_str(item, sub(path, i)) for i, item in enumerate(items)]


def as_metadata(value: Any, path: str) -> dict[str, Any]:
    """Free-form metadata: an object, nested no deeper than :data:`MAX_METADATA_DEPTH`.

    Walked with an explicit stack, so the check itself cannot exhaust Python's.
    """
    data = as_object(value, path)
    stack: list[tuple[Any, int]] = [(data, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_METADATA_DEPTH:
            raise FileFormatError(
                f"{path}: nested deeper than {MAX_METADATA_DEPTH} levels"
            )
        children = node.values() if isinstance(node, dict) else node
        stack.extend((c, depth + 1) for c in children if isinstance(c, dict | list))
    return dict(data)
