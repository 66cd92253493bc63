"""PDDL3 constraint blocks in the form UP 1.3's reader accepts, the meaning unchanged.

UP 1.3 reads ``(:constraints ...)`` but fails on ``at end`` (it has no node for it), on
``forall`` over an ``and`` of constraints, ``forall`` inside ``forall`` and ``forall``
inside ``and``; and it refuses timed constraints and preferences with a bare
``SyntaxError``. ``read_pddl_text`` hands every problem text through
:func:`readable_by_up` first, so a user's PDDL3 problem reads as written, and what no
rewriting can make readable is refused naming the constraint
(``ltl2pddl.compile.constraints`` says what each constraint means).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ltl2pddl.errors import InputError, expect_type

__all__ = ["UnsupportedConstraint", "readable_by_up"]


class UnsupportedConstraint(InputError):
    """A trajectory constraint that has no exact LTLf translation here (or that UP cannot
    read); ``constraint`` is its PDDL text, ``reason`` what is wrong with it."""

    def __init__(self, constraint: str, reason: str) -> None:
        self.constraint = constraint
        self.reason = reason
        super().__init__(f"unsupported trajectory constraint {constraint}: {reason}")


_TIMED = ("within", "always-within", "hold-during", "hold-after")
_MODAL = ("always", "sometime", "at-most-once", "sometime-before", "sometime-after")
_TOKEN = re.compile(r";[^\n]*|\(|\)|[^\s();]+")


@dataclass(frozen=True)
class _List:
    """A parenthesised list of the problem text, with its span (``end`` exclusive)."""

    items: tuple[_List | str, ...]
    start: int
    end: int


def _read_lists(text: str) -> list[_List] | None:
    """The text's top-level lists, or None when its parentheses do not balance (then UP's
    reader says what is wrong)."""
    stack: list[tuple[int, list[_List | str]]] = []
    top: list[_List] = []
    for match in _TOKEN.finditer(text):
        token = match.group()
        if token.startswith(";"):
            continue
        if token == "(":
            stack.append((match.start(), []))
        elif token == ")":
            if not stack:
                return None
            start, items = stack.pop()
            node = _List(tuple(items), start, match.end())
            (stack[-1][1] if stack else top).append(node)
        elif stack:
            stack[-1][1].append(token)
    return None if stack else top


def _head(node: _List | str) -> str:
    if isinstance(node, _List) and node.items and isinstance(node.items[0], str):
        return node.items[0].lower()
    return ""


def _is_at_end(node: _List | str) -> bool:
    return (isinstance(node, _List) and _head(node) == "at" and len(node.items) == 3
            and isinstance(node.items[1], str) and node.items[1].lower() == "end")


class _Rewriter:
    def __init__(self, text: str) -> None:
        self.text = text

    def span(self, node: _List | str) -> str:
        return node if isinstance(node, str) else self.text[node.start:node.end]

    def check_inside(self, node: _List | str, whole: str) -> None:
        """Refuse what UP cannot read anywhere inside a constraint's conditions."""
        if not isinstance(node, _List):
            return
        if _is_at_end(node):
            raise UnsupportedConstraint(whole, f"{self.span(node)} inside another constraint; "
                                        "PDDL3 does not nest modal operators")
        self.check_word(node, whole)
        for item in node.items:
            self.check_inside(item, whole)

    def check_word(self, node: _List, whole: str) -> None:
        head = _head(node)
        if head in _TIMED:
            raise UnsupportedConstraint(whole, f"`{head}` bounds time, which sequential plans "
                                        "here do not have (and UP 1.3's reader does not read "
                                        "it); only always, sometime, at end, at-most-once, "
                                        "sometime-before and sometime-after are supported")
        if head == "preference":
            raise UnsupportedConstraint(whole, "preferences (soft constraints) are not "
                                        "supported, only hard constraints (and UP 1.3's "
                                        "reader does not read them)")

    def flatten(self, node: _List | str, variables: tuple[str, ...]
                ) -> list[tuple[tuple[str, ...], str]]:
        """``node`` as (quantified variables, constraint text) pairs, one per constraint."""
        whole = self.span(node)
        if not isinstance(node, _List) or not node.items:
            raise UnsupportedConstraint(whole, "not a PDDL3 trajectory constraint")
        head = _head(node)
        if head == "and":
            return [pair for item in node.items[1:] for pair in self.flatten(item, variables)]
        if head == "forall" and len(node.items) == 3 and isinstance(node.items[1], _List):
            inner = tuple(self.span(t) for t in node.items[1].items)
            return self.flatten(node.items[2], _merge(variables, inner, whole))
        if _is_at_end(node):
            self.check_inside(node.items[2], whole)
            return [(variables, f"(sometime-after (and) {self.span(node.items[2])})")]
        self.check_word(node, whole)
        if head in _MODAL:
            for item in node.items[1:]:
                self.check_inside(item, whole)
            return [(variables, whole)]
        raise UnsupportedConstraint(whole, "not a PDDL3 trajectory constraint (always, "
                                    "sometime, at end, at-most-once, sometime-before, "
                                    "sometime-after, and, forall)")


def _merge(outer: tuple[str, ...], inner: tuple[str, ...], whole: str) -> tuple[str, ...]:
    """Two quantifiers' typed variable lists as one; an untyped last group of ``outer`` gets
    ``- object`` so that ``inner``'s first type does not extend to it."""
    names = [t.lower() for t in outer + inner if t.startswith("?")]
    if len(names) != len(set(names)):
        raise UnsupportedConstraint(whole, "a quantifier reuses the variable name of one "
                                    "around it; rename it")
    if outer and outer[-1].startswith("?") and inner:
        outer = (*outer, "-", "object")
    return outer + inner


def readable_by_up(problem_text: str) -> str:
    """``problem_text`` with its ``(:constraints ...)`` block in the form UP 1.3's reader
    accepts, the meaning unchanged (see the module docstring): ``at end`` rewritten, ``and``
    and ``forall`` nests flattened. Timed constraints, preferences and anything else that is
    no PDDL3 constraint raise :class:`UnsupportedConstraint` naming it. The text is returned
    as it was when nothing needs rewriting, or when it is not well-formed (UP says why)."""
    expect_type(problem_text, str, "readable_by_up: problem_text")
    lists = _read_lists(problem_text)
    if lists is None:
        return problem_text
    block = next((item for top in lists for item in top.items
                  if _head(item) == ":constraints"), None)
    if not isinstance(block, _List):
        return problem_text
    rewriter = _Rewriter(problem_text)
    originals = [rewriter.span(item) for item in block.items[1:]]
    flat = [pair for item in block.items[1:] for pair in rewriter.flatten(item, ())]
    texts = [f"(forall ({' '.join(v)}) {c})" if v else c for v, c in flat]
    if texts == originals:
        return problem_text
    # An empty block is no PDDL (UP's grammar wants one constraint at least): drop it.
    new = "(:constraints\n    " + "\n    ".join(texts) + ")" if texts else ""
    return problem_text[:block.start] + new + problem_text[block.end:]
