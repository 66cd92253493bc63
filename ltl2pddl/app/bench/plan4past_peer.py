"""plan4past as a peer of our compiler in ``ltl2pddl bench pddl-goals``, run in a venv of its own.

plan4past (Bonassi et al., PyPI ``plan4past``) compiles a PDDL domain and problem with a
pure-past LTL goal (PPLTL) into a classical domain and problem, the past counterpart of what
our product construction does for LTL. It pins ``pddl<0.4`` while we need ``pddl>=0.4``, so
it cannot share our environment: :func:`ensure_venv` builds a venv with a verified, pinned set
(:data:`PINS`) once under the bench's output folder, and :func:`compile_with_plan4past` runs
plan4past's own API there in a subprocess (``python -I``, so nothing of ours leaks in),
handing texts over through files in a temporary folder.

The goal. :func:`past_goal` translates the fragment both tools express alike: sequences
``F(a & F(b & F c))`` ("a, later b, later c"), their conjunctions and disjunctions, with
propositional steps (``a | b`` or ``a & b`` as one step). On the plan's finite trace, the
sequence holds iff, looking back from the last state, c held at some point, b at or before
it and a at or before that: ``O(c & O(b & O(a)))`` (``O``, "once", includes the present, as
``F`` does). plan4past names an atom by its predicate and arguments joined with ``_``
(``parked(t1,p2)`` is ``parked_t1_p2``: its default mapping splits the name at ``_``), so
names containing ``_`` cannot be handed over, nor names that pylogics' lexer reads as a
keyword (``true``, ``false``, ``tt``, ``ff``, ``start`` at the start of a name).

The fixes. plan4past reads and writes PDDL with ``pddl`` 0.3.1, which misreads and
misprints parts of ordinary PDDL, and it writes the goal's subformulas as derived predicates,
which unified-planning cannot read. Each fix below was found by running plan4past on the test
domains (``tests/pddl/``); :data:`FIXES` words each, and a result lists the ones applied.

Input (the texts handed to plan4past):

* ``lower-case``: pddl 0.3.1's grammar knows keywords in lower case only (``(:ACTION``
  fails). PDDL is case-insensitive, and unified-planning reads every name in lower case.
* ``distinct-predicate-variables``: pddl 0.3.1 keeps one variable per name in a predicate's
  declaration, so ``(above ?floor ?floor)`` would come out as ``(above ?floor)``, a
  predicate with one argument fewer. Repeated names get a suffix (``?floor-2``).
* ``objects-as-constants``: plan4past grounds each goal atom in a derived predicate of the
  *domain* (``(:derived (val-parked_t1_p2) (parked t1 p2))``), and a domain may name only its
  own constants (Fast Downward: "Undefined object"). The problem's objects become domain
  constants, with their types, and the problem declares none.

Output (plan4past's texts, to make them readable by unified-planning and correct):

* ``type-hierarchy-restored``: pddl 0.3.1 keeps only the names of the types (``truck``, not
  ``truck - vehicle``), so a truck would no longer be a vehicle; the input's ``:types`` are
  put back.
* ``constant-types-restored``: pddl 0.3.1 prints domain constants without their types (so an
  action over trucks would not apply to ``t1``); the types are put back.
* ``derived-predicates-inlined``: unified-planning 1.3 has no derived predicates (axioms).
  plan4past's are 0-ary and acyclic, so each is replaced by its definition wherever it occurs
  (preconditions, effect conditions, the goal): the states, transitions and plans are the
  same, the conditions longer. The result then needs ``:disjunctive-preconditions`` and keeps
  plan4past's conditional effects. plan4past's own text is kept in the result
  (``raw_domain_pddl``/``raw_problem_pddl``).

The problem's own goal is replaced by the PPLTL goal (plan4past keeps only the latter).
plan4past names a subformula by its text without brackets, so ``O(a) & O(b)`` and
``O(a & O(b))`` in one goal get one name and a wrong meaning: that is refused (EngineError).

Planning on the result. plan4past updates its "yesterday" fluents with conditional effects,
which unified-planning's ``fast-downward-opt`` (A* with LM-cut) refuses as an unsupported
problem. Optimal plans come from UP's ``fast-downward`` engine told an admissible search,
``params={"fast_downward_search_config": "astar(hmax())"}`` (Fast Downward reads conditional
effects itself; UP then says SOLVED_SATISFICING, not knowing the search is optimal). Compiling
the conditional effects away for ``fast-downward-opt`` (UP's ``CONDITIONAL_EFFECTS_REMOVING``)
gives the same plan lengths but is slow: on a test problem with two sequences, UP makes 96
actions of 3 and Fast Downward grounds 37,467 operators (17-30 s against 0.7 s). With
``inline_derived=False``, Fast Downward's own driver reads plan4past's axioms, with
``astar(blind())`` or ``astar(hmax())`` (LM-cut stops with exit code
34: it supports neither axioms nor conditional effects).
"""

from __future__ import annotations

import json
import re
import subprocess
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

from ltl2pddl.app.bench.pddl_sexpr import SExpr
from ltl2pddl.app.bench.pddl_sexpr import parse_define as _parse
from ltl2pddl.app.bench.pddl_sexpr import render as _render
from ltl2pddl.app.bench.pddl_sexpr import render_file as _render_file
from ltl2pddl.app.bench.pddl_sexpr import section as _section
from ltl2pddl.app.bench.pddl_sexpr import typed_pairs as _typed
from ltl2pddl.app.bench.peer_venv import ensure_pinned_venv, peers_folder
from ltl2pddl.app.bench.peer_venv import tail as _tail
from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import EngineError, InputError, expect_float, expect_type
from ltl2pddl.ltl.formula import And, Eventually, Formula, Or, Prop

__all__ = ["FIXES", "PINS", "Plan4PastResult", "Plan4PastTimeout", "atom_symbol",
           "compile_with_plan4past", "ensure_venv", "past_goal", "venv_path"]

PINS: tuple[str, ...] = (
    "plan4past==0.1.0",
    "pddl==0.3.1",
    "pylogics==0.2.1",
    "lark==1.3.1",
    "lark-parser==0.12.0",
    "click==8.1.8",
)
"""plan4past 0.1.0 (the only release) and its whole dependency tree, each version checked
with the compilation of the test domains. ``lark`` (for pylogics) and ``lark-parser`` (for
pddl 0.3.1) both install the module ``lark``; pip installs ``lark`` last, and pddl 0.3.1
works with it, which :func:`ensure_venv` checks (:data:`_EXPECTED_LARK`)."""

_EXPECTED_LARK = "1.3.1"
PIP_TIMEOUT = 900.0
"""Seconds for the one ``pip install`` (six small wheels; minutes only on a slow mirror)."""

FIXES: Mapping[str, str] = {
    "lower-case": "input in lower case: pddl 0.3.1 reads lower-case keywords only",
    "distinct-predicate-variables": "repeated variable names in a predicate declaration "
    "renamed: pddl 0.3.1 would drop the repeated argument",
    "objects-as-constants": "the problem's objects declared as domain constants with their "
    "types: plan4past names them in the domain's derived predicates",
    "type-hierarchy-restored": "the input's :types put back in plan4past's domain: pddl "
    "0.3.1 drops each type's parent",
    "constant-types-restored": "the constants' types put back in plan4past's domain: pddl "
    "0.3.1 prints constants untyped",
    "derived-predicates-inlined": "plan4past's 0-ary derived predicates replaced by their "
    "definitions: unified-planning cannot read axioms",
}
"""Each fix a result can name, with why it is needed (the module docstring says more)."""


class Plan4PastTimeout(EngineError):
    """plan4past did not finish within the time given; a result of the bench, not a bug."""


@dataclass(frozen=True)
class Plan4PastResult:
    """plan4past's compilation, made readable by unified-planning (see the module docstring).

    ``seconds`` is plan4past's own work as measured inside the venv's process: parsing the
    two texts and the goal, compiling, and printing the result; not the start of Python nor
    its imports, nor our fixes. ``fixes`` names the fixes applied (keys of :data:`FIXES`), in
    the order they were made. ``raw_*`` are plan4past's texts as it wrote them.
    """

    domain_pddl: str
    problem_pddl: str
    seconds: float
    fixes: tuple[str, ...]
    raw_domain_pddl: str = field(default="", repr=False)
    raw_problem_pddl: str = field(default="", repr=False)


# --------------------------------------------------------------------------------------------
# The venv


def venv_path(out_dir: Path) -> Path:
    """Where :func:`ensure_venv` puts the venv: under the caller's output folder, so that it
    is never made inside the repository's tracked tree unless the caller asks for it."""
    return peers_folder(out_dir) / "plan4past"


def _our_pddl() -> str:
    try:
        return metadata.version("pddl")
    except metadata.PackageNotFoundError:
        return "not installed"


def ensure_venv(out_dir: Path, progress: Callable[[str], None] = print) -> Path:
    """The python of a venv with plan4past and its pinned dependencies, built on first use.

    The venv lives at ``out_dir/.peers/plan4past`` (:func:`venv_path`) and is reused while
    its stamp file says it was built with the current :data:`PINS` and Python
    (``peer_venv.ensure_pinned_venv``, shared with the other peers that need a venv). The
    stamp is written after a check that the packages import at the pinned versions, so a
    build interrupted half-way (or one whose ``lark`` is not the expected one) is removed
    and done again. Everything goes in one ``pip install`` so that pip resolves the pins
    together and refuses a set that does not fit. A failure (no network, a pip error)
    raises EngineError with pip's last lines.
    """
    pins = {p.split("==")[0]: p.split("==")[1] for p in PINS}
    check = ("import importlib.metadata as m, json, lark, plan4past.compiler; "
             "print(json.dumps({'lark module': lark.__version__, "
             f"**{{n: m.version(n) for n in {list(pins)!r}}}}}))")
    why = (f"plan4past {pins['plan4past']} pins pddl<0.4 (pddl=={pins['pddl']} here), ours "
           f"is pddl {_our_pddl()}: running it in its own venv")
    return ensure_pinned_venv(venv_path(out_dir), PINS, check,
                              {"lark module": _EXPECTED_LARK, **pins}, label="plan4past",
                              why=why, progress=progress, pip_timeout=PIP_TIMEOUT)


# --------------------------------------------------------------------------------------------
# The goal

# pylogics' atom names (its SYMBOL_NAME, less quoting); names starting with these are lexed
# as its keywords (TRUE, FALSE, TT, FF, START), whatever follows.
_SYMBOL = re.compile(r"[a-z_](?:[a-z0-9_-]*[a-z0-9_])?")
_KEYWORD_PREFIXES = ("true", "false", "tt", "ff", "start")

_FRAGMENT = ("plan4past's goals here are sequences F(a & F(b & ...)) of propositional steps, "
             "and conjunctions and disjunctions of them")


def _outside(sub: Formula, whole: Formula, why: str) -> InputError:
    where = f" in `{whole}`" if sub is not whole else ""
    return InputError(f"`{sub}`{where} is outside the fragment: {why}; {_FRAGMENT}")


def atom_symbol(atom: Atom) -> str:
    """``atom`` as plan4past names it: predicate and arguments joined with ``_``, in lower
    case (PDDL is case-insensitive; pylogics reserves names that start in upper case)."""
    parts = [atom.predicate.lower(), *(a.lower() for a in atom.args)]
    if any("_" in p or not p for p in parts):
        raise InputError(f"the atom {atom} has a name with `_` (or an empty one): plan4past "
                         "names an atom by joining its predicate and arguments with `_` and "
                         "splits the name there again, so it would not find this one")
    symbol = "_".join(parts)
    if not _SYMBOL.fullmatch(symbol):
        raise InputError(f"the atom {atom} cannot be named in plan4past's goal syntax "
                         f"(`{symbol}` is no pylogics atom name: [a-z] first, then "
                         "letters, digits, `-` and `_`, no `-` last)")
    if symbol.startswith(_KEYWORD_PREFIXES):
        raise InputError(f"the atom {atom} cannot be named in plan4past's goal syntax: "
                         f"pylogics reads `{symbol}` as one of its keywords "
                         f"({', '.join(_KEYWORD_PREFIXES)}) followed by a name")
    return symbol


def _state(f: Formula) -> str | None:
    """``f`` in PPLTL if it is propositional (atoms under & and |), else None."""
    if isinstance(f, Prop):
        return atom_symbol(f.atom)
    if isinstance(f, And | Or):
        parts = [_state(op) for op in f.operands]
        if any(p is None for p in parts):
            return None
        return "(" + f" {f.symbol} ".join(p for p in parts if p is not None) + ")"
    return None


def _sequence(f: Eventually, whole: Formula) -> str:
    """``F(s1 & F(s2 & ... F sk))`` as ``O(sk & O(... & O(s1)))``: the steps are read
    outermost first and the past formula is built from the first step outwards."""
    steps: list[str] = []
    node: Eventually | None = f
    while node is not None:
        body = node.operand
        operands = body.operands if isinstance(body, And) else (body,)
        futures = [op for op in operands if isinstance(op, Eventually)]
        states = [op for op in operands if not isinstance(op, Eventually)]
        for op in states:
            if _state(op) is None:
                raise _outside(op, whole, "a step of a sequence must be propositional "
                               "(atoms under & and |) with at most one F beside it")
        if len(futures) > 1:
            raise _outside(body, whole, "a step may be followed by one F only")
        if states:
            texts = [_state(op) or "" for op in states]
            steps.append(texts[0] if len(texts) == 1 else "(" + " & ".join(texts) + ")")
        node = futures[0] if futures else None
    past = ""
    for step in steps:
        bare = step[1:-1] if step.startswith("(") else step  # O(...) brackets it already
        past = f"O({bare})" if not past else f"O({step} & {past})"
    return past


def _goal(f: Formula, whole: Formula) -> str:
    if isinstance(f, Eventually):
        return _sequence(f, whole)
    if isinstance(f, And | Or):
        parts = [_goal(op, whole) for op in f.operands]
        return f" {f.symbol} ".join(
            f"({p})" if isinstance(op, And | Or) else p for op, p in zip(f.operands, parts,
                                                                       strict=True))
    if isinstance(f, Prop):
        raise _outside(f, whole, "an atom outside F speaks of the initial state only")
    operator = getattr(type(f), "symbol", type(f).__name__)
    raise _outside(f, whole, f"plan4past's peer does not translate `{operator}`")


def past_goal(formula: Formula) -> str:
    """``formula``'s meaning on a finite plan trace as a plan4past (PPLTL) goal.

    ``F(a & F(b & F c))`` becomes ``O(c & O(b & O(a)))`` ("once c, and once before that b,
    and once before that a", each "once" including the present), ``&`` and ``|`` between
    sequences stay. Anything else (G, U, X, negation, an atom outside F, ...) is refused with
    an InputError naming the subformula, as is an atom plan4past cannot name
    (:func:`atom_symbol`).
    """
    expect_type(formula, Formula, "past_goal: formula", "a Formula (parse_formula's result)")
    return _goal(formula, formula)


# --------------------------------------------------------------------------------------------
# PDDL as s-expressions (``pddl_sexpr``), and what only plan4past's fixes need of them


def _lower(expr: SExpr) -> SExpr:
    return expr.lower() if isinstance(expr, str) else [_lower(e) for e in expr]


def _untyped(pairs: Sequence[tuple[str, SExpr | None]]) -> list[SExpr]:
    """(name, type) pairs as a typed list, names without a type first (a name left without
    a type before ``- t`` would take ``t``)."""
    out: list[SExpr] = [name for name, kind in pairs if kind is None]
    typed = [(name, kind) for name, kind in pairs if kind is not None]
    for index, (name, kind) in enumerate(typed):
        out.append(name)
        if index + 1 == len(typed) or typed[index + 1][1] != kind:
            out += ["-", kind]
    return out


@dataclass(frozen=True)
class _Declarations:
    """What the output repairs put back: the input's types and the typed constants."""

    types: list[SExpr] | None
    constants: list[tuple[str, SExpr | None]]
    predicates: dict[str, int]


def _insert_section(tree: list[SExpr], section: list[SExpr], after: Sequence[str]) -> None:
    """Put ``section`` after the last of the sections ``after`` present (PDDL's order)."""
    position = 2
    for index, existing in enumerate(tree[2:], start=2):
        if isinstance(existing, list) and existing and existing[0] in after:
            position = index + 1
    tree.insert(position, section)


def _prepare(domain_text: str, problem_text: str
             ) -> tuple[str, str, list[str], _Declarations]:
    """The input fixes: the texts to hand to plan4past, the fixes made, and what the output
    repairs need from the input."""
    fixes: list[str] = []
    domain, problem = _parse(domain_text, "domain"), _parse(problem_text, "problem")
    lowered_domain, lowered_problem = _lower(domain), _lower(problem)
    if lowered_domain != domain or lowered_problem != problem:
        fixes.append("lower-case")
    assert isinstance(lowered_domain, list) and isinstance(lowered_problem, list)
    domain, problem = lowered_domain, lowered_problem
    if (len(domain) < 2 or not isinstance(domain[1], list) or domain[1][:1] != ["domain"]
            or len(problem) < 2 or not isinstance(problem[1], list)
            or problem[1][:1] != ["problem"]):
        raise InputError("expected a (define (domain ...)) and a (define (problem ...))")

    predicates: dict[str, int] = {}
    renamed = False
    for declaration in (_section(domain, ":predicates") or [])[1:]:
        if not isinstance(declaration, list) or not declaration:
            continue
        seen: set[str] = set()
        for index, item in enumerate(declaration[1:], start=1):
            if isinstance(item, str) and item.startswith("?"):
                name, suffix = item, 2
                while name in seen:
                    name, suffix = f"{item}-{suffix}", suffix + 1
                if name != item:
                    declaration[index] = name
                    renamed = True
                seen.add(name)
        predicates[str(declaration[0])] = len(seen)
    if renamed:
        fixes.append("distinct-predicate-variables")

    constants_section = _section(domain, ":constants")
    constants = _typed(constants_section[1:]) if constants_section else []
    objects_section = _section(problem, ":objects")
    if objects_section is not None:
        problem.remove(objects_section)
        known = {name for name, _ in constants}
        objects = [(name, kind) for name, kind in _typed(objects_section[1:])
                   if name not in known]
        if objects:
            constants += objects
            fixes.append("objects-as-constants")
            declared: list[SExpr] = [":constants", *_untyped(constants)]
            if constants_section is not None:
                constants_section[:] = declared
            else:
                _insert_section(domain, declared, (":requirements", ":types"))
    types = _section(domain, ":types")
    declarations = _Declarations(list(types) if types else None, constants, predicates)
    return _render_file(domain), _render_file(problem), fixes, declarations


# --------------------------------------------------------------------------------------------
# The output repairs


def _type_parents(section: Sequence[SExpr] | None) -> dict[str, str]:
    if not section:
        return {}
    return {name: _render(kind) if kind is not None else "object"
            for name, kind in _typed(section[1:])}


def _flatten(expr: SExpr) -> SExpr:
    """Merge nested ``and``/``or`` and drop one-operand ones, so inlined conditions stay
    readable; the meaning is unchanged."""
    if isinstance(expr, str) or not expr:
        return expr
    parts = [_flatten(e) for e in expr]
    head = parts[0]
    if head in ("and", "or"):
        operands: list[SExpr] = []
        for part in parts[1:]:
            if isinstance(part, list) and part and part[0] == head:
                operands += part[1:]
            else:
                operands.append(part)
        if len(operands) == 1:
            return operands[0]
        return [head, *operands]
    return parts


def _inline_derived(domain: list[SExpr], problem: list[SExpr]) -> bool:
    """Replace the domain's 0-ary derived predicates by their definitions; True if any.

    plan4past names a subformula by its text with the brackets dropped, so two subformulas
    can share a name (``O(a) & O(b)`` and ``O(a & O(b))`` are both ``Oa-and-Ob``); the two
    definitions would then be merged into a wrong one, which is refused here.
    """
    definitions: dict[str, SExpr] = {}
    inlined: list[list[SExpr]] = []
    for section in domain[2:]:
        if (isinstance(section, list) and len(section) == 3 and section[0] == ":derived"
                and isinstance(section[1], list) and len(section[1]) == 1):
            name = str(section[1][0]).lower()
            if name in definitions and definitions[name] != section[2]:
                raise EngineError(f"plan4past gave two subformulas of the goal the same name "
                                  f"{section[1][0]} (it drops their brackets): its compilation "
                                  "of this goal is wrong; reorder or restate the goal")
            definitions[name] = section[2]
            inlined.append(section)
    if not inlined:
        return False
    expanded: dict[str, SExpr] = {}

    def expand(expr: SExpr, path: tuple[str, ...]) -> SExpr:
        if isinstance(expr, str):
            return expr
        if len(expr) == 1 and isinstance(expr[0], str) and expr[0].lower() in definitions:
            name = expr[0].lower()
            if name in path:
                raise EngineError(f"plan4past's derived predicate {name} depends on itself")
            if name not in expanded:
                expanded[name] = expand(definitions[name], (*path, name))
            return expanded[name]
        return [expand(e, path) for e in expr]

    for section in inlined:
        domain.remove(section)
    for section in domain[2:]:
        if isinstance(section, list) and section and section[0] == ":action":
            for index in range(3, len(section), 2):
                if section[index - 1] in (":precondition", ":effect"):
                    section[index] = _flatten(expand(section[index], ()))
        elif isinstance(section, list) and section and section[0] == ":predicates":
            section[:] = [d for d in section if not (
                isinstance(d, list) and len(d) == 1 and str(d[0]).lower() in definitions)]
    goal = _section(problem, ":goal")
    if goal is not None:
        goal[1:] = [_flatten(expand(e, ())) for e in goal[1:]]
    return True


def _mentions(expr: SExpr, word: str) -> bool:
    if isinstance(expr, str):
        return expr == word
    return bool(expr) and (expr[0] == word or any(_mentions(e, word) for e in expr[1:]))


def _repair(raw_domain: str, raw_problem: str, declarations: _Declarations, inline: bool
            ) -> tuple[str, str, list[str]]:
    """The output repairs (module docstring): texts unified-planning reads (with ``inline``;
    else the derived predicates stay), and the fixes made."""
    fixes: list[str] = []
    domain = _parse(raw_domain, "plan4past's domain")
    problem = _parse(raw_problem, "plan4past's problem")
    types = _section(domain, ":types")
    if types is not None and declarations.types is not None:
        if _type_parents(types) != _type_parents(declarations.types):
            fixes.append("type-hierarchy-restored")
        types[:] = declarations.types
    constants = _section(domain, ":constants")
    if constants is not None and declarations.constants:
        if dict(_typed(constants[1:])) != dict(declarations.constants):
            fixes.append("constant-types-restored")
        constants[:] = [":constants", *_untyped(declarations.constants)]
    objects = _section(problem, ":objects")
    if objects is not None and len(objects) == 1:
        problem.remove(objects)
    if inline and _inline_derived(domain, problem):
        fixes.append("derived-predicates-inlined")
        requirements = _section(domain, ":requirements")
        if requirements is not None:
            if not any(isinstance(s, list) and s[:1] == [":derived"] for s in domain):
                requirements[:] = [r for r in requirements if r != ":derived-predicates"]
            if ":disjunctive-preconditions" not in requirements and (
                    _mentions(domain, "or") or _mentions(problem, "or")):
                requirements.append(":disjunctive-preconditions")
    return _render_file(domain), _render_file(problem), fixes


# --------------------------------------------------------------------------------------------
# The run

_SCRIPT = r"""
import json, sys, time
from pathlib import Path
folder = Path(sys.argv[1])
domain_text = (folder / "domain.pddl").read_text()
problem_text = (folder / "problem.pddl").read_text()
goal = (folder / "goal.txt").read_text()
from pddl.formatter import domain_to_string, problem_to_string
from pddl.parser.domain import DomainParser
from pddl.parser.problem import ProblemParser
from pylogics.parsers import parse_pltl
from plan4past.compiler import Compiler
started = time.perf_counter()
try:
    stage = "reading the domain"
    domain = DomainParser()(domain_text)
    stage = "reading the problem"
    problem = ProblemParser()(problem_text)
    stage = "reading the goal"
    formula = parse_pltl(goal)
    stage = "compiling"
    compiler = Compiler(domain, problem, formula)
    compiler.compile()
    new_domain, new_problem = compiler.result
    stage = "writing the result"
    out_domain, out_problem = domain_to_string(new_domain), problem_to_string(new_problem)
except Exception as error:
    sys.tracebacklimit = 1000  # pddl 0.3.1 leaves it at 0 when its parser fails
    print(f"plan4past failed {stage}: {type(error).__name__}: {error}", file=sys.stderr)
    raise SystemExit(1)
seconds = time.perf_counter() - started
(folder / "out-domain.pddl").write_text(out_domain)
(folder / "out-problem.pddl").write_text(out_problem)
(folder / "result.json").write_text(json.dumps({"seconds": seconds}))
"""
"""What the venv's python runs: plan4past's API as its command line uses it, timed from the
parse of the inputs to the printed result."""

_GOAL_WORD = re.compile(r"[A-Za-z0-9_-]+")
_OPERATORS = frozenset({"O", "Y", "S", "H", "true", "false", "tt", "ff", "start"})


def _check_goal(goal: str, declarations: _Declarations) -> None:
    """Refuse goal atoms the domain does not know, which plan4past would take as they are
    and a reader would refuse later with an error that names none of the goal."""
    objects = {name for name, _ in declarations.constants}
    for word in _GOAL_WORD.findall(goal):
        if word in _OPERATORS:
            continue
        predicate, *args = word.split("_")
        arity = declarations.predicates.get(predicate)
        if arity is None:
            raise InputError(f"the goal's atom {word} names predicate {predicate!r}, which "
                             "the domain does not declare")
        if arity != len(args):
            raise InputError(f"the goal's atom {word} gives {predicate} {len(args)} "
                             f"argument(s); the domain declares {arity}")
        unknown = [a for a in args if a not in objects]
        if unknown:
            raise InputError(f"the goal's atom {word} names {', '.join(unknown)}, which "
                             "neither the domain nor the problem declares")


def compile_with_plan4past(python: Path, domain_text: str, problem_text: str, goal: str,
                           timeout: float, inline_derived: bool = True) -> Plan4PastResult:
    """plan4past's compilation of the problem for the PPLTL ``goal``, fixed (module
    docstring) so that unified-planning reads it.

    ``inline_derived=False`` keeps plan4past's derived predicates (the other fixes are
    made): the form plan4past means its output to have, for a planner that reads axioms
    itself (Fast Downward's own driver), which unified-planning cannot read.

    ``python`` is :func:`ensure_venv`'s. plan4past runs in a process of that python with
    the texts in files of a temporary folder, and is killed after ``timeout`` seconds
    (Plan4PastTimeout); a failure raises EngineError with what plan4past wrote on stderr.
    Goal atoms are checked against the domain's predicates and the declared objects first.
    """
    expect_type(domain_text, str, "compile_with_plan4past: domain_text")
    expect_type(problem_text, str, "compile_with_plan4past: problem_text")
    expect_type(goal, str, "compile_with_plan4past: goal", "a str, past_goal's result")
    expect_type(inline_derived, bool, "compile_with_plan4past: inline_derived")
    timeout = expect_float(timeout, "compile_with_plan4past: timeout", above=0)
    domain_in, problem_in, fixes, declarations = _prepare(domain_text, problem_text)
    _check_goal(goal, declarations)
    with tempfile.TemporaryDirectory(prefix="ltl2pddl-plan4past-") as name:
        folder = Path(name)
        (folder / "domain.pddl").write_text(domain_in)
        (folder / "problem.pddl").write_text(problem_in)
        (folder / "goal.txt").write_text(goal)
        try:
            done = subprocess.run([str(python), "-I", "-c", _SCRIPT, str(folder)],
                                  capture_output=True, text=True, timeout=timeout,
                                  check=False)
        except subprocess.TimeoutExpired:
            raise Plan4PastTimeout(f"plan4past did not finish within {timeout:g} s") from None
        except OSError as error:
            raise EngineError(f"plan4past's python {python} could not start: {error}; "
                              "ensure_venv builds it") from None
        if done.returncode != 0:
            raise EngineError(f"plan4past failed (exit code {done.returncode}):\n"
                              f"{_tail(done.stderr, 20)}")
        raw_domain = (folder / "out-domain.pddl").read_text()
        raw_problem = (folder / "out-problem.pddl").read_text()
        seconds = float(json.loads((folder / "result.json").read_text())["seconds"])
    domain_out, problem_out, repairs = _repair(raw_domain, raw_problem, declarations,
                                               inline_derived)
    return Plan4PastResult(domain_out, problem_out, seconds, tuple(fixes + repairs),
                           raw_domain, raw_problem)
