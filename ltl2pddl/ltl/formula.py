"""LTL instructions over relational atoms: the syntax tree, its parser and the co-safety check.

Users write Spot's syntax with relational atoms in place of propositions, e.g.
``F(Visited(r3) & F Visited(r2))`` or ``!Visited(r5) U HasKey(red)``. We parse it ourselves
rather than handing the text to Spot because Spot cannot read ``Pred(a,b)`` as a proposition
and because its errors cannot point at the atom the user mistyped, nor check it against a
domain. Spot only ever sees :meth:`Formula.to_spot_string`, in which every atom is renamed to a
safe proposition ``p0``, ``p1``, ... (see :meth:`Formula.propositions` for the way back).

Grammar and precedence are Spot's, loosest first: ``->``/``<->`` (right-associative), ``|``,
``&``, the binary temporal operators ``U R W M`` (right-associative), and then the prefix
operators ``! F G X`` which bind tightest, so ``!a U b`` is ``(!a) U b`` and ``F a U b`` is
``(F a) U b``.

One deliberate difference from Spot: ``X`` is the *strong* next (``X[!]`` in Spot), as in the
LTLf literature and in ltlf2dfa, because "``F(a & X b)``" should not be satisfied by a trace
that stops right after ``a``. The weak next is written ``WX``. Over infinite words (the default,
co-safe reading) the two coincide.

Semantics. ``"cosafe"`` (the default) reads the formula over infinite traces and asks the planner
for a finite prefix after which every continuation satisfies it; that only makes sense for
co-safe ("guarantee") formulas, so others are refused with :class:`NotCoSafeError`. ``"ltlf"``
reads it over finite traces (the plan's own trace must satisfy it).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from ltl2pddl.core.recursion import recursion_room
from ltl2pddl.core.symbols import Atom, Universe
from ltl2pddl.errors import ArgumentTypeError, InputError, UnknownName, expect_type
from ltl2pddl.io.atoms import AtomError, nearest, parse_atom

Semantics = Literal["cosafe", "ltlf"]
SEMANTICS: tuple[Semantics, ...] = ("cosafe", "ltlf")


def check_semantics(semantics: str, where: str = "semantics") -> Semantics:
    """The semantics name, validated, so a typo fails here and not deep inside a translation
    (and a value that is no str at all, here and not in the typo suggestions' difflib)."""
    expect_type(semantics, str, where, f"a str, one of: {', '.join(SEMANTICS)}")
    if semantics == "cosafe":
        return "cosafe"
    if semantics == "ltlf":
        return "ltlf"
    raise UnknownName(
        f"unknown semantics {semantics!r}{nearest(semantics, SEMANTICS)}; "
        f"use one of: {', '.join(SEMANTICS)}"
    )


# --------------------------------------------------------------------------------------------
# Errors


class FormulaError(InputError):
    """Anything wrong with a user's formula; catch this one to report all of them alike."""


def _caret(text: str, position: int) -> str:
    """The line of ``text`` holding ``position`` with a caret under it, for terminal output."""
    start = text.rfind("\n", 0, position) + 1
    end = text.find("\n", position)
    line = text[start : end if end >= 0 else len(text)]
    return f"  {line}\n  {' ' * (position - start)}^"


class FormulaSyntaxError(FormulaError):
    """The text is not a formula; ``position`` is the 0-based offset where reading failed."""

    def __init__(self, text: str, position: int, message: str, expected: str = "") -> None:
        self.text = text
        self.position = position
        self.expected = expected
        self.reason = message
        end = ", the end of the formula" if position >= len(text) else ""
        super().__init__(f"{message} (position {position}{end}):\n{_caret(text, position)}")


class FormulaAtomError(FormulaError, AtomError):
    """An atom of the formula does not fit the domain; it is still an :class:`AtomError`."""

    def __init__(self, text: str, position: int, message: str) -> None:
        self.text = text
        self.position = position
        self.reason = message
        super().__init__(f"{message} (atom at position {position}):\n{_caret(text, position)}")


class NotCoSafeError(FormulaError):
    """The default semantics needs a formula that a finite prefix can satisfy once and for all.

    ``subformulas`` are the smallest parts to blame, found by descending from the whole formula
    into the operands that are themselves not co-safe (in the polarity they occur in), so the
    message can point at ``G !Visited(r6)`` rather than at the whole instruction.
    """

    def __init__(self, formula: Formula, subformulas: tuple[Formula, ...]) -> None:
        self.formula = formula
        self.subformulas = subformulas
        parts = " and ".join(f"`{s}`" for s in subformulas)
        whole = f" in `{formula}`" if subformulas != (formula,) else ""
        verb, it = ("is", "it holds") if len(subformulas) == 1 else ("are", "they hold")
        super().__init__(
            f"{parts}{whole} {verb} not co-safe: no finite trace can show that {it}, as it "
            "constrains the infinite future (G means 'forever'). Under the default co-safe "
            "semantics the plan must reach a point after which the instruction is satisfied "
            "whatever happens next. Either bound it (e.g. `!p U q`, avoid p until q, rather than "
            "`G !p`), or read it over the finite trace of the plan with the LTLf option "
            "(--semantics ltlf, or semantics=\"ltlf\")."
        )


# --------------------------------------------------------------------------------------------
# Syntax tree

# Binding strength used by the printer; the parser's levels are the same.
_IFF, _OR, _AND, _BIN, _UNARY, _LEAF = 1, 2, 3, 4, 5, 6


class Formula:
    """Base of the syntax tree; every node is a frozen dataclass, hashable and comparable.

    ``str()`` gives the user's syntax (minimal parentheses, parseable back to an equal tree);
    ``repr()`` gives the dataclass structure.
    """

    __slots__ = ()
    precedence: ClassVar[int] = _LEAF

    @property
    def children(self) -> tuple[Formula, ...]:
        return ()

    def subformulas(self) -> Iterator[Formula]:
        """This node and all below it, parents before children."""
        yield self
        for child in self.children:
            yield from child.subformulas()

    def atoms(self) -> frozenset[Atom]:
        return frozenset(f.atom for f in self.subformulas() if isinstance(f, Prop))

    def propositions(self) -> dict[str, Atom]:
        """Spot proposition name -> atom, ``p0, p1, ...`` over the atoms in sorted order.

        Sorted rather than first-occurrence order so that reordering a formula's operands does
        not rename its propositions.
        """
        return {f"p{i}": atom for i, atom in enumerate(sorted(self.atoms()))}

    def to_spot_string(self, names: Mapping[Atom, str] | None = None) -> str:
        """Spot's syntax with atoms renamed (default: :meth:`propositions`), fully parenthesised.

        Strong next is written ``X[!]`` and weak next ``X``, which is what Spot's ``from_ltlf``
        expects; for infinite words Spot treats both as ``X``.
        """
        if names is None:
            names = {atom: name for name, atom in self.propositions().items()}
        return _spot_text(self, names)

    def __str__(self) -> str:
        return _render(self)


@dataclass(frozen=True)
class Constant(Formula):
    value: bool

    def __str__(self) -> str:
        return "true" if self.value else "false"


TRUE = Constant(True)
FALSE = Constant(False)


@dataclass(frozen=True)
class Prop(Formula):
    """A relational atom used as a proposition: true in a state whose label contains it."""

    atom: Atom


@dataclass(frozen=True)
class _Unary(Formula):
    operand: Formula
    symbol: ClassVar[str] = "?"
    precedence: ClassVar[int] = _UNARY

    @property
    def children(self) -> tuple[Formula, ...]:
        return (self.operand,)


@dataclass(frozen=True)
class Not(_Unary):
    symbol: ClassVar[str] = "!"


@dataclass(frozen=True)
class Next(_Unary):
    """Strong next: there is a next position and the operand holds there."""

    symbol: ClassVar[str] = "X"


@dataclass(frozen=True)
class WeakNext(_Unary):
    """Weak next: the trace ends here, or the operand holds at the next position."""

    symbol: ClassVar[str] = "WX"


@dataclass(frozen=True)
class Eventually(_Unary):
    symbol: ClassVar[str] = "F"


@dataclass(frozen=True)
class Always(_Unary):
    symbol: ClassVar[str] = "G"


@dataclass(frozen=True)
class _NAry(Formula):
    """``&``/``|`` with two or more operands, kept flat as written (``a & b & c``)."""

    operands: tuple[Formula, ...]
    symbol: ClassVar[str] = "?"

    def __post_init__(self) -> None:
        if len(self.operands) < 2:
            raise InputError(f"{type(self).__name__} needs at least two operands; use conj/disj")

    @property
    def children(self) -> tuple[Formula, ...]:
        return self.operands


@dataclass(frozen=True)
class And(_NAry):
    symbol: ClassVar[str] = "&"
    precedence: ClassVar[int] = _AND


@dataclass(frozen=True)
class Or(_NAry):
    symbol: ClassVar[str] = "|"
    precedence: ClassVar[int] = _OR


@dataclass(frozen=True)
class _Binary(Formula):
    left: Formula
    right: Formula
    symbol: ClassVar[str] = "?"
    precedence: ClassVar[int] = _BIN

    @property
    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)


@dataclass(frozen=True)
class Implies(_Binary):
    symbol: ClassVar[str] = "->"
    precedence: ClassVar[int] = _IFF


@dataclass(frozen=True)
class Equiv(_Binary):
    symbol: ClassVar[str] = "<->"
    precedence: ClassVar[int] = _IFF


@dataclass(frozen=True)
class Until(_Binary):
    symbol: ClassVar[str] = "U"


@dataclass(frozen=True)
class Release(_Binary):
    symbol: ClassVar[str] = "R"


@dataclass(frozen=True)
class WeakUntil(_Binary):
    """``a W b``: ``a U b``, or ``a`` forever."""

    symbol: ClassVar[str] = "W"


@dataclass(frozen=True)
class StrongRelease(_Binary):
    """``a M b``: ``b U (a & b)``."""

    symbol: ClassVar[str] = "M"


def prop(predicate: str, *args: str) -> Prop:
    """Shorthand for tests and samplers: ``prop("Visited", "r4")``. The names are checked
    here: an atom of other values would only fail when the formula is printed."""
    expect_type(predicate, str, "prop: predicate")
    for i, arg in enumerate(args):
        expect_type(arg, str, f"prop: args[{i}]")
    return Prop(Atom(predicate, tuple(args)))


def conj(*formulas: Formula) -> Formula:
    """Conjunction that degrades gracefully: no operand is ``true``, one is itself."""
    if not formulas:
        return TRUE
    return formulas[0] if len(formulas) == 1 else And(tuple(formulas))


def disj(*formulas: Formula) -> Formula:
    """Disjunction that degrades gracefully: no operand is ``false``, one is itself."""
    if not formulas:
        return FALSE
    return formulas[0] if len(formulas) == 1 else Or(tuple(formulas))


def _render(f: Formula) -> str:
    """User syntax with only the parentheses that the precedence rules need."""
    if isinstance(f, Constant):
        return str(f)
    if isinstance(f, Prop):
        atom = f.atom
        return f"{atom.predicate}({','.join(atom.args)})" if atom.args else atom.predicate
    if isinstance(f, _Unary):
        inner = _render(f.operand)
        if f.operand.precedence < _UNARY:
            return f"{f.symbol}({inner})"
        # `!a` and `!F a`, but `F Visited(r4)` and `G !a`: a letter operator glued to a word
        # would read as one predicate name.
        return f"{f.symbol}{'' if isinstance(f, Not) else ' '}{inner}"
    if isinstance(f, _NAry):
        # Nested &-inside-& keeps its parentheses so that parsing gives back the same tree.
        parts = [_paren(c, c.precedence <= f.precedence) for c in f.operands]
        return f" {f.symbol} ".join(parts)
    if isinstance(f, _Binary):
        # Both levels are right-associative: the left operand needs parentheses at equal
        # precedence, the right one does not.
        left = _paren(f.left, f.left.precedence <= f.precedence)
        right = _paren(f.right, f.right.precedence < f.precedence)
        return f"{left} {f.symbol} {right}"
    raise TypeError(f"not a formula node: {f!r}")


def _paren(f: Formula, needed: bool) -> str:
    text = _render(f)
    return f"({text})" if needed else text


def _spot_text(f: Formula, names: Mapping[Atom, str]) -> str:
    if isinstance(f, Constant):
        return "true" if f.value else "false"
    if isinstance(f, Prop):
        return names[f.atom]
    if isinstance(f, Next):
        return f"X[!]({_spot_text(f.operand, names)})"
    if isinstance(f, WeakNext):
        return f"X({_spot_text(f.operand, names)})"
    if isinstance(f, _Unary):
        return f"{f.symbol}({_spot_text(f.operand, names)})"
    if isinstance(f, _NAry):
        return "(" + f" {f.symbol} ".join(_spot_text(c, names) for c in f.operands) + ")"
    if isinstance(f, _Binary):
        return f"(({_spot_text(f.left, names)}) {f.symbol} ({_spot_text(f.right, names)}))"
    raise TypeError(f"not a formula node: {f!r}")


# --------------------------------------------------------------------------------------------
# Parser

_WORD = re.compile(r"[A-Za-z_]\w*(?:-\w+)*")
_OBJECT = re.compile(r"[\w][\w.]*(?:-[\w.]+)*")
_SYMBOLS = (
    ("<->", "<->"), ("<=>", "<->"), ("->", "->"), ("=>", "->"),
    ("&&", "&"), ("||", "|"), ("&", "&"), ("|", "|"), ("!", "!"), ("~", "!"),
    ("(", "("), (")", ")"),
)
_KEYWORDS = {"F", "G", "X", "WX", "U", "R", "W", "M", "true", "false"}
_UNARY_OPS: dict[str, type[_Unary]] = {
    "!": Not, "F": Eventually, "G": Always, "X": Next, "WX": WeakNext,
}
_BINARY_OPS: dict[str, type[_Binary]] = {
    "U": Until, "R": Release, "W": WeakUntil, "M": StrongRelease,
}
_EXPECT_OPERAND = "a formula: an atom such as Visited(r4), true, false, !, F, G, X or '('"
_EXPECT_OPERATOR = "an operator (&, |, ->, <->, U, R, W, M) or the end of the formula"


@dataclass(frozen=True)
class _Token:
    kind: str  # an operator symbol, "(", ")", "true", "false", "atom" or "end"
    position: int
    end: int
    atom: Atom | None = None


class _Lexer:
    def __init__(self, text: str, universe: Universe | None,
                 canonical: Callable[[Atom], Atom] | None = None) -> None:
        self.text = text
        self.universe = universe
        self.canonical = canonical

    def tokens(self) -> list[_Token]:
        text, pos, out = self.text, 0, []
        while True:
            while pos < len(text) and text[pos].isspace():
                pos += 1
            if pos >= len(text):
                out.append(_Token("end", pos, pos))
                return out
            for symbol, kind in _SYMBOLS:
                if text.startswith(symbol, pos):
                    out.append(_Token(kind, pos, pos + len(symbol)))
                    pos += len(symbol)
                    break
            else:
                word = _WORD.match(text, pos)
                if word is None:
                    raise FormulaSyntaxError(
                        text, pos, f"unexpected character {text[pos]!r}", _EXPECT_OPERAND
                    )
                token = self._word(word.group(), pos, word.end())
                out.append(token)
                pos = token.end

    def _word(self, word: str, start: int, end: int) -> _Token:
        if word in _KEYWORDS:
            if word == "X" and self.text.startswith("[!]", end):
                end += 3  # Spot's explicit strong next, which is what our X means anyway
            return _Token(word, start, end)
        args, end = self._arguments(word, end)
        atom = Atom(word, args)
        if self.universe is not None:
            atom = self._check(atom, start)
        return _Token("atom", start, end, atom)

    def _arguments(self, word: str, end: int) -> tuple[tuple[str, ...], int]:
        text, pos = self.text, end
        while pos < len(text) and text[pos].isspace():
            pos += 1
        if not text.startswith("(", pos):
            return (), end
        open_at, pos = pos, pos + 1
        args: list[str] = []
        while True:
            while pos < len(text) and text[pos].isspace():
                pos += 1
            if not args and text.startswith(")", pos):
                return (), pos + 1
            name = _OBJECT.match(text, pos)
            if name is None:
                what = "an object name" if args or text.startswith(",", pos) else (
                    "an object name or ')'"
                )
                raise FormulaSyntaxError(
                    text, pos, f"expected {what} in the arguments of {word}", what
                )
            args.append(name.group())
            pos = name.end()
            while pos < len(text) and text[pos].isspace():
                pos += 1
            if text.startswith(",", pos):
                pos += 1
            elif text.startswith(")", pos):
                return tuple(args), pos + 1
            else:
                raise FormulaSyntaxError(
                    text,
                    pos,
                    f"expected ',' or ')' to continue the arguments of {word} opened at "
                    f"position {open_at}",
                    "',' or ')'",
                )

    def _check(self, atom: Atom, start: int) -> Atom:
        assert self.universe is not None
        if self.canonical is not None:
            atom = self.canonical(atom)
        written = f"{atom.predicate}({','.join(atom.args)})" if atom.args else atom.predicate
        try:
            return parse_atom(written, self.universe)
        except AtomError as error:
            message = str(error)
            glued = _glued_operator(atom.predicate, self.universe)
            if glued:
                message += f"; to apply an operator, put a space after it: {glued}"
            raise FormulaAtomError(self.text, start, message) from None


def _glued_operator(predicate: str, universe: Universe) -> str:
    """``FVisited`` -> ``F Visited``: Spot users often write ``Fa`` and expect ``F a``."""
    sig = universe.signature
    for cut in range(1, len(predicate)):
        head, rest = predicate[:cut], predicate[cut:]
        if all(c in "FGX" for c in head) and sig.has_predicate(rest):
            return " ".join(head) + " " + rest
    return ""


# How deeply a formula may nest. Instructions nest a few levels (a sequence of n rooms is 2n,
# so 64 ordered visits, ``bench formulas``' largest, are 129 deep); the limit keeps the parser
# and every later stage that walks the tree recursively (printing, Spot text, co-safety,
# MONA, PDDL3, every encoding) from Python's recursion limit, so that 1000 nested
# parentheses are refused with a position instead of a RecursionError. At the limit, chains
# of F, X, !, U and sequences compile with every encoding under both semantics.
MAX_FORMULA_DEPTH = 200


def check_tree(formula: Formula, where: str = "formula") -> None:
    """Refuse a syntax tree built in code that the parser would not have built: one deeper
    than :data:`MAX_FORMULA_DEPTH` (every stage after the parser walks the tree recursively,
    so it would end in a RecursionError), or one holding something other than formula nodes
    and atoms of names (which would fail only when printed or translated).

    Iterative, and linear in the number of distinct nodes: a shared subtree is walked once.
    The depth counts nodes from the root to the deepest leaf, as the parser counts it.
    """
    depth: dict[int, int] = {}
    stack: list[tuple[Formula, bool]] = [(formula, False)]
    while stack:
        node, expanded = stack.pop()
        if expanded:
            below = max((depth[id(c)] for c in node.children), default=0)
            depth[id(node)] = 1 + below
            if depth[id(node)] > MAX_FORMULA_DEPTH:
                raise FormulaError(
                    f"{where} is more than {MAX_FORMULA_DEPTH} operators deep, past the "
                    f"limit (MAX_FORMULA_DEPTH = {MAX_FORMULA_DEPTH}); build it flatter"
                )
            continue
        if id(node) in depth:
            continue
        _check_node(node, where)
        stack.append((node, True))
        stack.extend((c, False) for c in node.children if id(c) not in depth)


def _check_node(node: Formula, where: str) -> None:
    """One node of a tree built in code: a known node class over formulas, or an atom."""
    expect_type(node, (Constant, Prop, _Unary, _NAry, _Binary), f"{where}: every node",
                "a formula node (Prop, Not, And, Until, ...)")
    if isinstance(node, Prop):
        atom = node.atom
        expect_type(atom, Atom, f"{where}: Prop.atom")
        if not isinstance(atom.predicate, str) or not isinstance(atom.args, tuple) or not all(
            isinstance(a, str) for a in atom.args
        ):
            raise ArgumentTypeError(f"{where}: atom {atom!r} must have a str predicate and a "
                                    "tuple of str arguments")
    elif isinstance(node, _NAry):
        expect_type(node.operands, tuple, f"{where}: {type(node).__name__}.operands",
                    "a tuple of formulas")
    for child in node.children:
        expect_type(child, Formula, f"{where}: an operand of {type(node).__name__}",
                    "a Formula")


class _Parser:
    """Precedence climbing over Spot's levels; every rule says what it expected on failure.

    Two depths are bounded by :data:`MAX_FORMULA_DEPTH`: the parser's own nesting (each
    parenthesis, prefix operator and right-nested ``U R W M -> <->`` opens a level, even
    ``((a))``, which builds no node) and the depth of the tree it builds, counted bottom-up.
    """

    def __init__(self, text: str, universe: Universe | None,
                 canonical: Callable[[Atom], Atom] | None = None) -> None:
        self.text = text
        self.tokens = _Lexer(text, universe, canonical).tokens()
        self.index = 0
        self.nesting = 0
        self.depths: dict[int, int] = {}  # id(node) -> depth of its subtree

    def enter(self, token: _Token) -> None:
        """Open one nesting level at ``token``, refusing the level past the limit."""
        self.nesting += 1
        if self.nesting > MAX_FORMULA_DEPTH:
            raise FormulaSyntaxError(
                self.text, token.position,
                f"the formula nests {self.nesting} levels deep here, past the limit of "
                f"{MAX_FORMULA_DEPTH} (each parenthesis and operator opens a level); "
                "write it flatter",
                "a formula nested less deeply",
            )

    def leave(self) -> None:
        self.nesting -= 1

    def node(self, formula: Formula, token: _Token) -> Formula:
        """``formula``, after checking that its tree is at most the limit deep."""
        depth = 1 + max((self.depths.get(id(c), 1) for c in formula.children), default=0)
        if depth > MAX_FORMULA_DEPTH:
            raise FormulaSyntaxError(
                self.text, token.position,
                f"the formula is {depth} operators deep here, past the limit of "
                f"{MAX_FORMULA_DEPTH}; write it flatter",
                "a formula nested less deeply",
            )
        self.depths[id(formula)] = depth
        return formula

    @property
    def token(self) -> _Token:
        return self.tokens[self.index]

    def advance(self) -> _Token:
        token = self.tokens[self.index]
        self.index += 1
        return token

    def fail(self, message: str, expected: str) -> FormulaSyntaxError:
        return FormulaSyntaxError(self.text, self.token.position, message, expected)

    def parse(self) -> Formula:
        if self.token.kind == "end":
            raise self.fail("the formula is empty; expected " + _EXPECT_OPERAND, _EXPECT_OPERAND)
        formula = self.implication()
        if self.token.kind != "end":
            found = self.text[self.token.position : self.token.end]
            raise self.fail(f"unexpected {found!r}; expected {_EXPECT_OPERATOR}", _EXPECT_OPERATOR)
        return formula

    def implication(self) -> Formula:
        left = self.disjunction()
        kind = self.token.kind
        if kind in ("->", "<->"):
            operator = self.advance()
            self.enter(operator)
            right = self.implication()
            self.leave()
            return self.node(Implies(left, right) if kind == "->" else Equiv(left, right),
                             operator)
        return left

    def disjunction(self) -> Formula:
        operands = [self.conjunction()]
        operator = self.token
        while self.token.kind == "|":
            operator = self.advance()
            operands.append(self.conjunction())
        return self.node(disj(*operands), operator)

    def conjunction(self) -> Formula:
        operands = [self.temporal()]
        operator = self.token
        while self.token.kind == "&":
            operator = self.advance()
            operands.append(self.temporal())
        return self.node(conj(*operands), operator)

    def temporal(self) -> Formula:
        left = self.unary()
        op = _BINARY_OPS.get(self.token.kind)
        if op is None:
            return left
        operator = self.advance()
        self.enter(operator)
        right = self.temporal()
        self.leave()
        return self.node(op(left, right), operator)

    def unary(self) -> Formula:
        token = self.token
        op = _UNARY_OPS.get(token.kind)
        if op is not None:
            self.advance()
            self.enter(token)
            operand = self.unary()
            self.leave()
            return self.node(op(operand), token)
        if token.kind == "(":
            self.advance()
            self.enter(token)
            inner = self.implication()
            self.leave()
            if self.token.kind != ")":
                found = "the end" if self.token.kind == "end" else repr(
                    self.text[self.token.position : self.token.end]
                )
                raise self.fail(
                    f"expected ')' to close the '(' at position {token.position}, found {found}",
                    "')'",
                )
            self.advance()
            return inner
        if token.kind in ("true", "false"):
            self.advance()
            return TRUE if token.kind == "true" else FALSE
        if token.kind == "atom":
            self.advance()
            assert token.atom is not None
            return Prop(token.atom)
        if token.kind == "end":
            previous = self.tokens[self.index - 1] if self.index else None
            after = (
                f" after {self.text[previous.position : previous.end]!r}" if previous else ""
            )
            raise self.fail(f"expected {_EXPECT_OPERAND}{after}", _EXPECT_OPERAND)
        found = self.text[token.position : token.end]
        raise self.fail(f"unexpected {found!r}; expected {_EXPECT_OPERAND}", _EXPECT_OPERAND)


def parse_formula(
    text: str, universe: Universe | None = None, semantics: Semantics | None = "cosafe",
    *, canonical: Callable[[Atom], Atom] | None = None,
) -> Formula:
    """Read a user's instruction; with a ``universe`` its atoms are checked against the domain.

    ``semantics="cosafe"`` (the default) also refuses formulas that are not co-safe, so the
    mistake surfaces where the user typed it; ``"ltlf"`` accepts any formula; ``None`` only
    checks syntax (and atoms), without importing Spot. ``canonical`` respells each atom as
    the domain spells it before the check (PDDL's names are case-insensitive:
    ``ProblemAtoms.canonical`` turns ``At(R1)`` into ``at(r1)``).
    """
    expect_type(text, str, "parse_formula: formula")
    expect_type(universe, (Universe, type(None)), "parse_formula: universe",
                "a Universe or None")
    if semantics is not None:
        semantics = check_semantics(semantics, "parse_formula: semantics")
    if canonical is not None and not callable(canonical):
        raise ArgumentTypeError(f"parse_formula: canonical must be a function from an Atom "
                                f"to an Atom, or None; got {type(canonical).__name__}")
    return _parse_formula(text, universe, semantics, canonical)


def _parse_formula(text: str, universe: Universe | None, semantics: Semantics | None,
                   canonical: Callable[[Atom], Atom] | None = None) -> Formula:
    """:func:`parse_formula` after its argument checks, for the callers that made them
    already (``ltl_to_automaton``, ``compile_instruction``): checking the same values again
    at every layer would only repeat the work. The parser still checks what only it can,
    the syntax, the depth and the atoms, and the result is co-safe under ``"cosafe"``."""
    with recursion_room(PARSER_FRAMES_PER_LEVEL * MAX_FORMULA_DEPTH):
        formula = _Parser(text, universe, canonical).parse()
    if semantics == "cosafe":
        check_cosafe(formula)
    return formula


PARSER_FRAMES_PER_LEVEL = 12
"""Python frames one nesting level of the parser can take (a parenthesis goes through
every precedence level): at ``MAX_FORMULA_DEPTH`` levels, more than Python's default
recursion limit of 1000 allows. Since 3.11 Python-to-Python calls use no C stack."""


# --------------------------------------------------------------------------------------------
# Co-safety


def _spot() -> Any:
    """Import Spot only when a check or a translation needs it; ``import ltl2pddl`` stays fast."""
    try:
        import spot
    except ImportError as error:  # pragma: no cover - spottl is a dependency
        raise ImportError("Spot is needed here; install it with `pip install spottl`") from error
    return spot


def _syntactic_guarantee(f: Formula, positive: bool) -> bool:
    """Is ``f`` (or ``!f`` when not ``positive``) in the syntactic co-safe fragment?

    That fragment is negation normal form built from literals, ``& | X F U M``. It is a pure
    Python fast path: instructions are nearly always in it, and then Spot is not needed.
    """
    if isinstance(f, Constant | Prop):
        return True
    if isinstance(f, Not):
        return _syntactic_guarantee(f.operand, not positive)
    if isinstance(f, _NAry | Next | WeakNext):
        return all(_syntactic_guarantee(c, positive) for c in f.children)
    if isinstance(f, Implies):
        return _syntactic_guarantee(f.left, not positive) and _syntactic_guarantee(
            f.right, positive
        )
    if isinstance(f, Equiv):
        return all(_syntactic_guarantee(c, p) for c in f.children for p in (True, False))
    # F, U, M are guarantees; their duals G, R, W become guarantees under a negation.
    if isinstance(f, Eventually | Until | StrongRelease):
        return positive and all(_syntactic_guarantee(c, True) for c in f.children)
    if isinstance(f, Always | Release | WeakUntil):
        return not positive and all(_syntactic_guarantee(c, False) for c in f.children)
    raise TypeError(f"not a formula node: {f!r}")


def is_syntactically_cosafe(formula: Formula) -> bool:
    return _syntactic_guarantee(formula, True)


def is_cosafe(formula: Formula) -> bool:
    """Co-safe (Manna-Pnueli "guarantee" class), syntactically or, failing that, semantically.

    The semantic check is Spot's ``mp_class``: ``B`` (safety and guarantee) or ``G``. It
    catches formulas such as ``F(a & G b) | F b`` that only look unsafe.
    """
    if is_syntactically_cosafe(formula):
        return True
    spot = _spot()
    return str(spot.mp_class(spot.formula(formula.to_spot_string()))) in ("B", "G")


def _blame(f: Formula, positive: bool) -> list[Formula]:
    """The innermost not-co-safe parts below ``f`` (which is itself not co-safe here)."""
    if isinstance(f, Not):
        contexts = [(f.operand, not positive)]
    elif isinstance(f, Implies):
        contexts = [(f.left, not positive), (f.right, positive)]
    elif isinstance(f, Equiv):
        contexts = [(c, p) for c in f.children for p in (True, False)]
    else:
        contexts = [(c, positive) for c in f.children]
    found: list[Formula] = []
    for child, polarity in contexts:
        if not is_cosafe(child if polarity else Not(child)):
            found.extend(_blame(child, polarity))
    if found:
        return found
    return [f if positive else Not(f)]


def check_cosafe(formula: Formula) -> None:
    """Raise :class:`NotCoSafeError` naming the offending parts, if the formula is not co-safe."""
    if is_cosafe(formula):
        return
    parts = tuple(dict.fromkeys(_blame(formula, True)))
    raise NotCoSafeError(formula, parts)
