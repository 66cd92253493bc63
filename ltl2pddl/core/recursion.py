"""Room on Python's recursion limit for the recursive-descent readers we run.

Our formula parser and UP's PDDL reader (pyparsing) descend once per nesting level, a
dozen frames or more each, so inputs nested a hundred levels deep (plan4past's output for
a 64-step sequence nests 133 parentheses) exceed the default limit of 1000 long before
they exceed memory. Since Python 3.11 Python-to-Python calls take no C stack, so a higher
limit for the duration of one read is safe; it is restored afterwards.
"""

from __future__ import annotations

import contextlib
import re
import sys
from collections.abc import Iterator

_NOT_PAREN = re.compile(r"[^()]+")


@contextlib.contextmanager
def recursion_room(frames: int) -> Iterator[None]:
    """Python's recursion limit raised by ``frames`` for the block (never lowered)."""
    before = sys.getrecursionlimit()
    sys.setrecursionlimit(max(before, before + frames))
    try:
        yield
    finally:
        sys.setrecursionlimit(before)


def paren_depth(text: str) -> int:
    """The deepest nesting of parentheses in ``text`` (unbalanced text: the deepest
    reached), counted without a parser so that it is cheap on megabytes."""
    depth = deepest = 0
    for char in _NOT_PAREN.sub("", text):
        if char == "(":
            depth += 1
            if depth > deepest:
                deepest = depth
        elif char == ")":
            depth -= 1
    return deepest
