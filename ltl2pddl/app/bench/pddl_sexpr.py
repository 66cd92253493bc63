"""PDDL as s-expressions: enough for the bench's peers to fix the texts they hand over.

The peers (``plan4past_peer``, ``learning_peers``) adjust PDDL texts in ways no PDDL
library of ours does on purpose (drop a domain's negative preconditions, put back the
types another tool dropped, remove an empty section another tool printed), so they work on
the plain tree: a list per bracket, a str per word, comments dropped.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import TypeAlias

from ltl2pddl.errors import InputError

__all__ = ["SExpr", "parse_define", "render", "render_file", "section", "typed_pairs"]

SExpr: TypeAlias = "str | list[SExpr]"

_TOKEN = re.compile(r"[()]|[^\s()]+")


def parse_define(text: str, what: str) -> list[SExpr]:
    """``text``'s one top-level ``(define ...)``; an InputError names ``what`` if it is
    not one."""
    text = re.sub(r";[^\n]*", "", text)
    stack: list[list[SExpr]] = [[]]
    for token in _TOKEN.findall(text):
        if token == "(":
            stack.append([])
        elif token == ")":
            if len(stack) == 1:
                raise InputError(f"{what}: a `)` closes nothing")
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(token)
    if len(stack) != 1:
        raise InputError(f"{what}: {len(stack) - 1} `(` not closed")
    top = stack[0]
    if (len(top) != 1 or not isinstance(top[0], list) or not top[0]
            or str(top[0][0]).lower() != "define"):
        raise InputError(f"{what}: expected one (define ...) expression")
    return top[0]


def render(expr: SExpr) -> str:
    """``expr`` on one line."""
    return expr if isinstance(expr, str) else "(" + " ".join(render(e) for e in expr) + ")"


def render_file(tree: list[SExpr]) -> str:
    """A define, one section a line and an action's parts on lines of their own."""
    lines = [f"(define {render(tree[1])}"]
    for part in tree[2:]:
        if isinstance(part, list) and part and part[0] == ":action":
            lines.append(f"  (:action {render(part[1])}")
            rest = part[2:]
            for key, value in zip(rest[::2], rest[1::2], strict=False):
                lines.append(f"    {render(key)} {render(value)}")
            lines[-1] += ")"
        else:
            lines.append(f"  {render(part)}")
    lines[-1] += ")"
    return "\n".join(lines) + "\n"


def section(tree: list[SExpr], key: str) -> list[SExpr] | None:
    """The first section of the define ``tree`` that starts with ``key`` (``:types``)."""
    for part in tree[2:]:
        if isinstance(part, list) and part and part[0] == key:
            return part
    return None


def typed_pairs(items: Sequence[SExpr]) -> list[tuple[str, SExpr | None]]:
    """A typed list (``a b - t c``) as (name, type) pairs; None for no type given."""
    pairs: list[tuple[str, SExpr | None]] = []
    pending: list[str] = []
    index = 0
    while index < len(items):
        item = items[index]
        if item == "-" and index + 1 < len(items):
            pairs += [(name, items[index + 1]) for name in pending]
            pending = []
            index += 2
            continue
        if isinstance(item, str):
            pending.append(item)
        index += 1
    return pairs + [(name, None) for name in pending]
