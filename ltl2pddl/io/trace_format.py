"""Trace files: symbolic transitions as JSON Lines, the one format for data from anywhere.

Users bring logs from their own simulators and robots; the project's collections are
saved the same way (``Dataset.save``), so there is one format to learn from, not two. A
line is one JSON object, of three kinds::

    {"objects": {"port1": "port", "port2": "port", "car1": "car"},
     "predicates": {"ferry-at": ["port"], "car-at": ["car", "port"], "deck-free": []}}
    {"state": ["ferry-at(port2)", "deck-free()"], "action": "sail(port2,port1)",
     "next": ["ferry-at(port1)", "deck-free()"]}
    {"state": ["ferry-at(port1)", "deck-free()"], "action": "board(car1,port2)", "failed": true}
    {"trajectory": 3}

* A *header* (it has ``"objects"``) starts the transitions of one problem: its objects
  with their types, and the predicates with their argument types. Optional: ``"types"``
  (type -> parent, for a hierarchy), ``"operators"`` (name -> parameter types, or
  ``[variable, type]`` pairs), ``"domain"`` (the vocabulary's name, which the learned
  ``domain.pddl`` takes), ``"problem"``, ``"constants"`` (objects that are the PDDL
  domain's constants), ``"metadata"``, ``"format"`` and ``"schema_version"``.
* A *transition* has ``"state"`` (every atom that holds: the world is closed), ``"action"``
  and ``"next"``, or ``"failed": true`` instead of ``"next"`` (the action changed nothing).
  ``"cost"`` is optional. Atoms and actions are written ``pred(obj,obj)``, 0-ary ones
  ``pred()`` or ``pred``.
* A *trajectory marker* (only ``"trajectory"``, its value a label) starts a trajectory.
  Without markers a transition whose state is not the previous line's next state starts a
  new trajectory, and so does a header. ``Dataset.save`` writes markers, so that a walk
  that comes back to its start stays two walks, and an empty one stays.

A file without a header at its start is untyped: every object is an ``object``, and the
objects, predicates and operators are collected from the atoms and actions. Operators a
header does not declare get, per position, the most specific type over all their uses
(the least common ancestor in a hierarchy), the types a PDDL domain would declare.

Every line is checked before anything is returned, and a mistake is a
:class:`TraceFormatError` whose message starts with ``path:line:`` and says what would be
right. The JSON Schema of a line is ``schemas/traces.schema.json`` beside this module
(:data:`TRACES_SCHEMA`).

This module knows nothing of ``Dataset`` (``ltl2pddl.data`` imports it, not the other
way round): it reads and writes :class:`TraceProblem` values, and
:mod:`ltl2pddl.data.traces` wraps them in Datasets.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ltl2pddl.core.symbols import (
    OBJECT_TYPE,
    Atom,
    GroundAction,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    State,
    Transition,
    Universe,
)
from ltl2pddl.errors import InputError, Ltl2pddlError
from ltl2pddl.io import validate as check
from ltl2pddl.io.atoms import nearest
from ltl2pddl.io.files import FileFormatError

__all__ = [
    "TRACES_FORMAT",
    "TRACES_SCHEMA",
    "TRACES_SCHEMA_VERSION",
    "TraceFormatError",
    "TraceProblem",
    "format_traces",
    "parse_traces",
]

# names the kind of file, not the module that writes it, so it stays when code moves
TRACES_FORMAT = "ltl2pddl.traces"
TRACES_SCHEMA_VERSION = 1
TRACES_SCHEMA = Path(__file__).resolve().parent / "schemas" / "traces.schema.json"
"""The JSON Schema of one line of a trace file (shipped as package data)."""

HEADER_KEYS = ("format", "schema_version", "domain", "problem", "types", "objects",
               "predicates", "operators", "constants", "metadata")
TRANSITION_KEYS = ("state", "action", "next", "failed", "cost")
MARKER_KEYS = ("trajectory",)

_NAME = re.compile(r"[^\s(),]+")
"""A name of a type, object, predicate or operator: what ``pred(obj,obj)`` can hold. PDDL
names (letters, digits, ``-``, ``_``) all are; whitespace, parentheses and commas not."""
_TERM = re.compile(r"\s*([^\s(),]+)\s*(?:\((.*)\))?\s*")
_EXAMPLE = "write pred(obj,obj), or pred() for a 0-ary one"


class TraceFormatError(FileFormatError):
    """A trace file is wrong at one line. ``path`` and ``line`` say where; the message
    starts with ``path:line:``, as a compiler's does, so an editor can jump there."""

    def __init__(self, path: str | os.PathLike[str], line: int, message: str) -> None:
        self.path = str(path)
        self.line = line
        super().__init__(f"{path}:{line}: {message}")


@dataclass(frozen=True)
class TraceProblem:
    """The transitions of one problem (one header) and the objects they are over."""

    universe: Universe
    trajectories: tuple[tuple[Transition, ...], ...]
    metadata: dict[str, Any] = field(default_factory=dict)


# --------------------------------------------------------------------------------- writing


def format_traces(problems: Sequence[TraceProblem]) -> str:
    """The text of a trace file holding ``problems``, each with a full header (types,
    objects, predicates and operators, so that nothing is inferred when it is read back).

    Refuses what the format cannot hold exactly: a name with whitespace, a parenthesis or a
    comma, metadata that is not JSON, and a problem without transitions (its header would
    be refused on reading).
    """
    lines: list[str] = []
    for index, problem in enumerate(problems):
        where = f"problem {index}" if len(problems) > 1 else "the dataset"
        if not any(problem.trajectories):
            raise InputError(f"{where} has no transitions; a trace file holds transitions, "
                             "so there is nothing to write")
        lines.append(_dumps(_header(problem, where), where))
        for k, trajectory in enumerate(problem.trajectories):
            lines.append(json.dumps({"trajectory": k}))
            lines += [_dumps(_transition(t), where) for t in trajectory]
    return "\n".join(lines) + "\n"


def _dumps(value: dict[str, Any], where: str) -> str:
    try:
        return json.dumps(value, allow_nan=False)
    except (TypeError, ValueError) as error:
        raise InputError(f"{where}: cannot write it as JSON ({error})") from None


def _header(problem: TraceProblem, where: str) -> dict[str, Any]:
    signature = problem.universe.signature
    for what, names in (("type", signature.types),
                        ("object", [o.name for o in problem.universe.objects]),
                        ("predicate", [p.name for p in signature.predicates]),
                        ("operator", [o.name for o in signature.operators])):
        for name in names:
            if not isinstance(name, str) or not _NAME.fullmatch(name):
                raise InputError(f"{where}: {what} name {name!r} cannot be written in a trace "
                                 "file: names hold no whitespace, parentheses or commas")
    metadata = dict(problem.metadata)
    header: dict[str, Any] = {"format": TRACES_FORMAT, "schema_version": TRACES_SCHEMA_VERSION,
                              "domain": signature.name}
    if isinstance(metadata.get("problem"), str):
        header["problem"] = metadata.pop("problem")
    header["types"] = dict(signature.type_parents)
    header["objects"] = {o.name: o.type for o in problem.universe.objects}
    header["predicates"] = {p.name: list(p.types) for p in signature.predicates}
    header["operators"] = {o.name: [list(vt) for vt in o.parameters]
                           for o in signature.operators}
    constants = metadata.get("constants")
    if isinstance(constants, list) and all(isinstance(c, str) for c in constants):
        header["constants"] = metadata.pop("constants")
    if metadata:
        header["metadata"] = metadata
    return header


def _transition(t: Transition) -> dict[str, Any]:
    line: dict[str, Any] = {"state": sorted(str(a) for a in t.state), "action": str(t.action)}
    if t.changed:
        line["next"] = sorted(str(a) for a in t.next_state)
    else:
        line["failed"] = True
    if t.cost is not None:
        line["cost"] = t.cost
    return line


# --------------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class _Where:
    path: str
    line: int

    def __str__(self) -> str:
        return f"{self.path}:{self.line}"

    def error(self, message: str) -> TraceFormatError:
        return TraceFormatError(self.path, self.line, message)


@dataclass
class _Header:
    """A header line as written, checked field by field but not yet against the others."""

    where: _Where
    domain: str | None
    problem: str | None
    types: dict[str, str | None] | None
    objects: dict[str, str]
    predicates: dict[str, tuple[str, ...]]
    operators: dict[str, tuple[tuple[str | None, str], ...]] | None
    constants: list[str]
    metadata: dict[str, Any]


@dataclass(frozen=True)
class _Step:
    where: _Where
    state: State
    action: GroundAction
    next_state: State | None  # None: failed, the state stays
    cost: float | None

    @property
    def after(self) -> State:
        return self.state if self.next_state is None else self.next_state


@dataclass
class _Section:
    """The lines under one header (or a whole header-less file)."""

    where: _Where
    header: _Header | None
    trajectories: list[list[_Step]] = field(default_factory=list)
    open: bool = False  # a marker started a trajectory that no transition has yet

    def add(self, step: _Step) -> None:
        current = self.trajectories[-1] if self.trajectories else None
        if current is None or (not self.open and current[-1].after != step.state):
            self.trajectories.append([step])
        else:
            current.append(step)
        self.open = False

    def mark(self) -> None:
        self.trajectories.append([])
        self.open = True

    @property
    def steps(self) -> Iterable[_Step]:
        return (s for trajectory in self.trajectories for s in trajectory)

    @property
    def size(self) -> int:
        return sum(len(t) for t in self.trajectories)


class _Duplicate(Ltl2pddlError):
    """A JSON object names a key twice; caught and turned into a line-numbered error."""

    def __init__(self, key: str) -> None:
        self.key = key


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """JSON keeps the last of two equal keys silently; a second object ``car1`` is a
    mistake in a header, so it is refused."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _Duplicate(key)
        out[key] = value
    return out


def parse_traces(sources: Sequence[tuple[str | os.PathLike[str], str]]) -> list[TraceProblem]:
    """The problems of trace files given as ``(path, text)``, in order, over one vocabulary.

    Every file is read and checked completely before anything is returned: the JSON of
    each line, its keys, every atom and action against the header (or, without headers,
    against every other use), and the vocabulary of all files together.
    """
    if not sources:
        raise InputError("no trace files given")
    sections: list[_Section] = []
    headed: tuple[str, bool] | None = None  # (first path, whether it starts with a header)
    for path, text in sources:
        found = _parse_file(str(path), text)
        has_header = found[0].header is not None
        if headed is None:
            headed = (str(path), has_header)
        elif headed[1] != has_header:
            where = found[0].where
            raise where.error(
                ("a header, but" if has_header else "no header, but") + f" {headed[0]} "
                + ("has none" if has_header else "starts with one")
                + "; trace files read together all declare their vocabulary in headers, or "
                "none does")
        sections += found
    vocabulary = _Vocabulary(sections)
    return [vocabulary.problem(s) for s in sections]


def _parse_file(path: str, text: str) -> list[_Section]:
    sections: list[_Section] = []
    atoms: dict[str, Atom] = {}  # the same atom text recurs on most lines: parse it once
    # "\n" only: splitlines() would also split at U+2028 and others, which JSON strings may
    # hold unescaped, and count lines differently from an editor
    for number, raw in enumerate(text.split("\n"), start=1):
        if not raw.strip():
            continue
        where = _Where(path, number)
        line = _json_line(raw, where)
        if "objects" in line:
            if sections and sections[0].header is None:
                raise where.error(f"a header, but the file started without one (line "
                                  f"{sections[0].where.line}); a file with headers starts "
                                  "with one, and each starts a problem")
            _close(sections, where)
            sections.append(_Section(where, _read_header(line, where)))
            continue
        if not sections:
            sections.append(_Section(where, None))
        if "state" in line:
            sections[-1].add(_read_step(line, where, atoms))
        elif "trajectory" in line:
            _known_keys(line, MARKER_KEYS, "a trajectory marker", where)
            value = line["trajectory"]
            if isinstance(value, bool) or not isinstance(value, str | int):
                raise where.error(f"trajectory: expected a label (a string or an integer), "
                                  f"found {json.dumps(value)}")
            sections[-1].mark()
        else:
            keys = ", ".join(repr(k) for k in line) or "none"
            known = (*HEADER_KEYS, *TRANSITION_KEYS, *MARKER_KEYS)
            hints = "".join(nearest(k, ("state", "objects")) for k in line if k not in known)
            raise where.error(f"neither 'state' (a transition) nor 'objects' (a header); the "
                              f"line's keys: {keys}{hints}")
    if not sections:
        raise TraceFormatError(path, 1, "the file is empty; a trace file holds transitions, "
                               "one JSON object per line, after an optional header")
    _close(sections, None)
    return sections


def _close(sections: list[_Section], following: _Where | None) -> None:
    """The last section must hold a transition before the next header (or the end)."""
    if not sections or sections[-1].size:
        return
    last = sections[-1]
    after = f" (the next header is on line {following.line})" if following else ""
    what = "this header" if last.header is not None else "the file"
    raise last.where.error(f"{what} has no transitions after it{after}; give each problem's "
                           "transitions after its header, or drop the header")


def _json_line(raw: str, where: _Where) -> dict[str, Any]:
    try:
        value = json.loads(raw, object_pairs_hook=_no_duplicates)
    except json.JSONDecodeError as exc:
        raise where.error(f"not valid JSON (column {exc.colno}: {exc.msg}); each line is one "
                          "JSON object, such as {\"state\": [...], \"action\": \"op(a,b)\", "
                          "\"next\": [...]}") from None
    except RecursionError:
        raise where.error("nested deeper than the JSON reader allows") from None
    except _Duplicate as duplicate:
        raise where.error(f"the key {duplicate.key!r} appears twice in one object") from None
    if not isinstance(value, dict):
        raise where.error(str(check.fail("a line", "a JSON object ({...})", value)))
    return value


def _known_keys(line: dict[str, Any], known: tuple[str, ...], what: str, where: _Where) -> None:
    unknown = [k for k in line if k not in known]
    if unknown:
        names = ", ".join(repr(k) for k in unknown)
        hints = "".join(nearest(k, known) for k in unknown)
        raise where.error(f"unknown key{'s' if len(unknown) > 1 else ''} {names}{hints} in "
                          f"{what}; it takes {', '.join(known)}")


def _field(where: _Where, read: Any, value: Any, name: str, *args: Any, **kw: Any) -> Any:
    """``read(value, name, ...)`` of :mod:`ltl2pddl.io.validate`, its error at the line."""
    try:
        return read(value, name, *args, **kw)
    except FileFormatError as error:
        raise where.error(str(error)) from None


def _name(value: Any, what: str, where: _Where) -> str:
    if not isinstance(value, str) or not _NAME.fullmatch(value):
        raise where.error(f"{what}: expected a name without whitespace, parentheses or "
                          f"commas, found {json.dumps(value)}")
    return value


def _name_map(value: Any, key: str, where: _Where) -> dict[str, Any]:
    mapping = _field(where, check.as_object, value, key)
    for name in mapping:
        _name(name, f"{key}: the name {name!r}", where)
    return mapping


def _read_header(line: dict[str, Any], where: _Where) -> _Header:
    _known_keys(line, HEADER_KEYS, "a header", where)
    if "format" in line and line["format"] != TRACES_FORMAT:
        raise where.error(f"format is {json.dumps(line['format'])}; a trace file's header says "
                          f"{json.dumps(TRACES_FORMAT)} or nothing")
    if "schema_version" in line:
        version = line["schema_version"]
        if version != TRACES_SCHEMA_VERSION or isinstance(version, bool):
            raise where.error(f"schema_version is {json.dumps(version)}, but this ltl2pddl "
                              f"reads version {TRACES_SCHEMA_VERSION}")
    if "predicates" not in line:
        raise where.error("a header declares the predicates, e.g. \"predicates\": "
                          "{\"car-at\": [\"car\", \"port\"], \"deck-free\": []}")
    types = None
    if "types" in line:
        types = {}
        for name, parent in _name_map(line["types"], "types", where).items():
            types[name] = None if parent is None else _name(parent, f"types.{name}", where)
    objects = {name: _name(t, f"objects.{name}", where)
               for name, t in _name_map(line["objects"], "objects", where).items()}
    predicates = {}
    for name, arg_types in _name_map(line["predicates"], "predicates", where).items():
        listed = _field(where, check.as_list, arg_types, f"predicates.{name}")
        predicates[name] = tuple(_name(t, f"predicates.{name}[{i}]", where)
                                 for i, t in enumerate(listed))
    operators = None
    if "operators" in line:
        operators = {name: _parameters(params, f"operators.{name}", where)
                     for name, params in _name_map(line["operators"], "operators",
                                                   where).items()}
    constants = []
    if "constants" in line:
        for i, name in enumerate(_field(where, check.as_list, line["constants"], "constants")):
            constant = _name(name, f"constants[{i}]", where)
            if constant not in objects:
                raise where.error(f"constants[{i}]: {constant!r} is not among the objects"
                                  f"{nearest(constant, objects)}; a constant is an object too")
            constants.append(constant)
    metadata = _field(where, check.as_metadata, line.get("metadata", {}), "metadata")
    text: dict[str, str | None] = {}
    for key in ("domain", "problem"):
        text[key] = None if key not in line else _field(where, check.as_str, line[key], key)
    _check_header_types(types, objects, predicates, operators, where)
    return _Header(where, text["domain"], text["problem"], types, objects, predicates,
                   operators, constants, metadata)


def _parameters(value: Any, path: str, where: _Where) -> tuple[tuple[str | None, str], ...]:
    """``["car", "port"]`` or ``[["c", "car"], ["p", "port"]]`` (variables named)."""
    out: list[tuple[str | None, str]] = []
    for i, entry in enumerate(_field(where, check.as_list, value, path)):
        if isinstance(entry, list):
            var, type_name = _field(where, check.as_list, entry, f"{path}[{i}]", 2)
            out.append((_name(var, f"{path}[{i}][0]", where),
                        _name(type_name, f"{path}[{i}][1]", where)))
        else:
            out.append((None, _name(entry, f"{path}[{i}]", where)))
    variables = [v for v, _ in out if v is not None]
    if len(set(variables)) != len(variables):
        raise where.error(f"{path}: a variable is named twice ({variables})")
    return tuple(out)


def _check_header_types(types: dict[str, str | None] | None, objects: dict[str, str],
                        predicates: dict[str, tuple[str, ...]],
                        operators: dict[str, tuple[tuple[str | None, str], ...]] | None,
                        where: _Where) -> None:
    """With ``"types"``, every type the header names must be declared there: a typo would
    otherwise become a type of its own."""
    if types is None:
        return
    declared = set(types) | {OBJECT_TYPE}
    uses = [(f"the parent of type {t}", p) for t, p in types.items() if p is not None]
    uses += [(f"the type of object {o}", t) for o, t in objects.items()]
    uses += [(f"argument {i + 1} of predicate {p}", t) for p, ts in predicates.items()
             for i, t in enumerate(ts)]
    uses += [(f"parameter {i + 1} of operator {o}", t) for o, ps in (operators or {}).items()
             for i, (_, t) in enumerate(ps)]
    for what, type_name in uses:
        if type_name not in declared:
            raise where.error(f"{what} is {type_name!r}, which \"types\" does not declare"
                              f"{nearest(type_name, declared)}; declared: {sorted(declared)}")


def _read_step(line: dict[str, Any], where: _Where, atoms: dict[str, Atom]) -> _Step:
    _known_keys(line, TRANSITION_KEYS, "a transition line", where)
    if "action" not in line:
        raise where.error("a transition needs \"action\", e.g. \"action\": \"sail(port1,port2)\"")
    failed = _field(where, check.as_bool, line.get("failed", False), "failed")
    if failed and "next" in line:
        raise where.error("\"next\" on a failed line: a failed action changes nothing (the "
                          "next state is the state); drop \"next\", or \"failed\"")
    if not failed and "next" not in line:
        raise where.error("a transition needs \"next\" (the atoms after the action), or "
                          "\"failed\": true if the action changed nothing")
    state = _state(line["state"], "state", where, atoms)
    following = None if failed else _state(line["next"], "next", where, atoms)
    action = _term(_field(where, check.as_str, line["action"], "action"), "action", where)
    cost = None
    if "cost" in line:
        cost = line["cost"]
        if isinstance(cost, bool) or not isinstance(cost, int | float) \
                or not math.isfinite(cost) or cost < 0:
            raise where.error(str(check.fail("cost", "a finite number >= 0", cost)))
    return _Step(where, state, GroundAction(action.predicate, action.args), following, cost)


def _state(value: Any, key: str, where: _Where, atoms: dict[str, Atom]) -> State:
    texts = _field(where, check.as_list, value, key)
    out = []
    for i, text in enumerate(texts):
        if not isinstance(text, str):
            raise where.error(str(check.fail(f"{key}[{i}]", "an atom such as "
                                             "\"car-at(car1,port1)\"", text)))
        atom = atoms.get(text)
        if atom is None:
            atom = atoms[text] = _term(text, f"{key}[{i}]", where)
        out.append(atom)
    return frozenset(out)


def _term(text: str, what: str, where: _Where) -> Atom:
    """``pred(a,b)``, ``pred()`` or ``pred``; spaces around names are allowed."""
    match = _TERM.fullmatch(text)
    if match is None:
        raise where.error(f"{what}: malformed {text!r}; {_EXAMPLE}")
    inner = match.group(2)
    args: tuple[str, ...] = ()
    if inner is not None and inner.strip():
        args = tuple(a.strip() for a in inner.split(","))
        if not all(_NAME.fullmatch(a) for a in args):
            raise where.error(f"{what}: malformed {text!r} (an argument is empty or holds "
                              f"whitespace or parentheses); {_EXAMPLE}")
    return Atom(match.group(1), args)


# ------------------------------------------------------------------------------ vocabulary


class _Vocabulary:
    """The one signature of every section: types, predicates and operators merged over all
    headers (a name declared twice must be declared alike), or collected from the uses when
    no file has a header; then every step checked against it."""

    def __init__(self, sections: list[_Section]) -> None:
        self.sections = sections
        self.headed = sections[0].header is not None
        self.first_use: dict[tuple[str, str], tuple[_Where, str, int]] = {}
        if self.headed:
            self.type_parents = self._types()
        else:
            self.type_parents = ((OBJECT_TYPE, None),)
        self.parents = dict(self.type_parents)
        self.predicates = self._predicates()
        self.operators = self._operators()
        self.objects = [self._objects(s) for s in sections]
        first = sections[0]
        self.default_name = (first.header.domain if first.header and first.header.domain
                             else Path(first.where.path).stem or "traces")
        try:
            signatures = [self._signature(s) for s in sections]
        except InputError as error:  # a cycle in the types
            raise first.where.error(str(error)) from None
        self.universes = [Universe(sig, tuple(Object(n, t) for n, t in objects.items()))
                          for sig, objects in zip(signatures, self.objects, strict=True)]
        for index, section in enumerate(sections):
            self._check_steps(section, self.objects[index])

    # -- types -----------------------------------------------------------------------
    def _types(self) -> tuple[tuple[str, str | None], ...]:
        explicit: dict[str, str | None] = {}
        declared_at: dict[str, _Where] = {}
        for header in self._headers():
            for name, parent in (header.types or {}).items():
                if name in explicit and explicit[name] != parent:
                    raise header.where.error(
                        f"type {name!r} has the parent {parent!r} here, but {explicit[name]!r} "
                        f"at {declared_at[name]}; every header must agree")
                explicit.setdefault(name, parent)
                declared_at.setdefault(name, header.where)
        implicit: dict[str, str | None] = {}
        for header in self._headers():
            if header.types is None:
                for type_name in _used_types(header):
                    if type_name not in explicit and type_name != OBJECT_TYPE:
                        implicit.setdefault(type_name, OBJECT_TYPE)
        known = set(explicit) | set(implicit) | {OBJECT_TYPE}
        for name, parent in explicit.items():
            if parent is not None and parent not in known:
                raise declared_at[name].error(
                    f"types.{name}: the parent {parent!r} is not a type{nearest(parent, known)}")
        head = [] if OBJECT_TYPE in explicit else [(OBJECT_TYPE, None)]
        return tuple(head + list(explicit.items()) + list(implicit.items()))

    def _headers(self) -> list[_Header]:
        return [s.header for s in self.sections if s.header is not None]

    def ancestors(self, type_name: str) -> list[str]:
        chain = [type_name]
        while (parent := self.parents.get(chain[-1])) is not None and parent not in chain:
            chain.append(parent)
        if OBJECT_TYPE not in chain:
            chain.append(OBJECT_TYPE)
        return chain

    def is_subtype(self, sub: str, sup: str) -> bool:
        return sup in self.ancestors(sub)

    def common_type(self, types: Iterable[str]) -> str:
        """The most specific type all of ``types`` belong to (their least common ancestor)."""
        listed = list(dict.fromkeys(types))
        for candidate in self.ancestors(listed[0]):
            if all(self.is_subtype(t, candidate) for t in listed[1:]):
                return candidate
        return OBJECT_TYPE

    # -- predicates and operators ------------------------------------------------------
    def _predicates(self) -> dict[str, tuple[str, ...]]:
        merged: dict[str, tuple[str, ...]] = {}
        declared_at: dict[str, _Where] = {}
        if self.headed:
            for header in self._headers():
                for name, types in header.predicates.items():
                    if name in merged and merged[name] != types:
                        raise header.where.error(
                            f"predicate {name!r} takes {list(types)} here, but "
                            f"{list(merged[name])} at {declared_at[name]}; every header must "
                            "agree")
                    merged.setdefault(name, types)
                    declared_at.setdefault(name, header.where)
            return merged
        for section in self.sections:
            for step, atom in _distinct_atoms(section.steps):
                self._arity("predicate", atom.predicate, len(atom.args), step.where, str(atom))
                merged.setdefault(atom.predicate, (OBJECT_TYPE,) * len(atom.args))
        return merged

    def _arity(self, kind: str, name: str, arity: int, where: _Where, text: str) -> None:
        """The first use fixes the arity of an undeclared name; a later use must keep it."""
        first = self.first_use.setdefault((kind, name), (where, text, arity))
        if first[2] != arity:
            raise where.error(f"{text}: the {kind} {name} takes {first[2]} argument(s), as at "
                              f"{first[0]} ({first[1]}), but here {arity}")

    def _operators(self) -> dict[str, tuple[tuple[str, str], ...]]:
        declared: dict[str, tuple[tuple[str | None, str], ...]] = {}
        declared_at: dict[str, _Where] = {}
        for header in self._headers():
            for name, params in (header.operators or {}).items():
                types = tuple(t for _, t in params)
                if name in declared and tuple(t for _, t in declared[name]) != types:
                    raise header.where.error(
                        f"operator {name!r} takes {list(types)} here, but "
                        f"{[t for _, t in declared[name]]} at {declared_at[name]}; every "
                        "header must agree")
                declared.setdefault(name, params)
                declared_at.setdefault(name, header.where)
        uses: dict[str, list[set[str]]] = {}
        for section in self.sections:
            own = section.header
            for step in section.steps:
                action = step.action
                if own is not None and own.operators is not None \
                        and action.operator not in own.operators:
                    known = list(own.operators)
                    raise step.where.error(
                        f"unknown operator {action.operator!r} in {action}"
                        f"{nearest(action.operator, known)}; the header at {own.where} "
                        f"declares {known}")
                if action.operator in declared:
                    arity = len(declared[action.operator])
                    if len(action.args) != arity:
                        raise step.where.error(
                            f"{action}: {action.operator} takes {arity} argument(s), as "
                            f"declared at {declared_at[action.operator]}, but here "
                            f"{len(action.args)}")
                    continue
                self._arity("operator", action.operator, len(action.args), step.where,
                            str(action))
                positions = uses.setdefault(action.operator, [set() for _ in action.args])
                objects = own.objects if own is not None else {}
                for position, obj in zip(positions, action.args, strict=True):
                    position.add(objects.get(obj, OBJECT_TYPE))
        operators: dict[str, tuple[tuple[str, str], ...]] = {}
        for name, params in declared.items():
            operators[name] = _named(params)
        for name, positions in uses.items():
            operators[name] = _named(tuple((None, self.common_type(sorted(p)) if p else
                                            OBJECT_TYPE) for p in positions))
        return operators

    # -- objects, signatures, universes -------------------------------------------------
    def _objects(self, section: _Section) -> dict[str, str]:
        if section.header is not None:
            return section.header.objects
        found: dict[str, str] = {}  # in the order of first mention
        states: set[State] = set()
        for step in section.steps:
            terms: list[Atom | GroundAction] = [*_new_atoms(step.state, states), step.action,
                                                *_new_atoms(step.next_state, states)]
            for term in terms:
                for arg in term.args:
                    found.setdefault(arg, OBJECT_TYPE)
        return found

    def _signature(self, section: _Section) -> Signature:
        name = (section.header.domain if section.header and section.header.domain
                else self.default_name)
        return Signature(
            name,
            tuple(Predicate(p, types) for p, types in self.predicates.items()),
            tuple(OperatorSignature(o, params) for o, params in self.operators.items()),
            self.type_parents,
        )

    def _check_steps(self, section: _Section, objects: dict[str, str]) -> None:
        """Every atom and action of ``section`` names declared things, with the right
        number of arguments, each of a type its position accepts."""
        header = section.header
        own = header.predicates if header is not None else self.predicates
        # States and atoms recur on most lines; each is checked once (in sorted order, so
        # that the error names the same atom on every run).
        seen_states: set[State] = set()
        seen_atoms: set[Atom] = set()
        seen_actions: set[GroundAction] = set()
        for step in section.steps:
            for key, state in (("state", step.state), ("next", step.next_state)):
                if state is None or state in seen_states:
                    continue
                for atom in sorted(state - seen_atoms):
                    if atom.predicate not in own:
                        raise step.where.error(
                            f"{key}: unknown predicate {atom.predicate!r} in {atom}"
                            f"{nearest(atom.predicate, own)}; declared: {list(own)}")
                    self._arguments(atom, own[atom.predicate], "predicate", key, objects,
                                    step.where, header)
                seen_atoms |= state
                seen_states.add(state)
            if step.action not in seen_actions:
                params = self.operators[step.action.operator]
                self._arguments(step.action, tuple(t for _, t in params), "operator",
                                "action", objects, step.where, header)
                seen_actions.add(step.action)

    def _arguments(self, term: Atom | GroundAction, types: tuple[str, ...], kind: str, key: str,
                   objects: dict[str, str], where: _Where, header: _Header | None) -> None:
        name = term.predicate if isinstance(term, Atom) else term.operator
        if len(term.args) != len(types):
            raise where.error(f"{key}: {term}: the {kind} {name} takes {len(types)} argument(s)"
                              f" ({', '.join(types) or 'none'}), found {len(term.args)}")
        for i, (arg, type_name) in enumerate(zip(term.args, types, strict=True), start=1):
            if arg not in objects:
                origin = f"the header at {header.where}" if header else "the file"
                raise where.error(f"{key}: unknown object {arg!r} in {term}"
                                  f"{nearest(arg, objects)}; {origin} declares "
                                  f"{_some(list(objects))}")
            if not self.is_subtype(objects[arg], type_name):
                raise where.error(f"{key}: {term}: argument {i} of {name} is a {type_name}, "
                                  f"but {arg} is a {objects[arg]}")

    def problem(self, section: _Section) -> TraceProblem:
        index = self.sections.index(section)
        universe = self.universes[index]
        trajectories = tuple(
            tuple(Transition(s.state, s.action, s.after, s.cost) for s in trajectory)
            for trajectory in section.trajectories)
        metadata: dict[str, Any] = {}
        header = section.header
        if header is not None:
            metadata.update(header.metadata)
            if header.problem is not None:
                metadata["problem"] = header.problem
            if header.constants:
                metadata["constants"] = list(header.constants)
        return TraceProblem(universe, trajectories, metadata)


def _used_types(header: _Header) -> list[str]:
    used = list(header.objects.values())
    used += [t for types in header.predicates.values() for t in types]
    used += [t for params in (header.operators or {}).values() for _, t in params]
    return used


def _new_atoms(state: State | None, seen: set[State]) -> list[Atom]:
    """The atoms of ``state`` in order, or none if ``seen`` has it already (added to it)."""
    if state is None or state in seen:
        return []
    seen.add(state)
    return sorted(state)


def _distinct_atoms(steps: Iterable[_Step]) -> Iterator[tuple[_Step, Atom]]:
    """Each atom of ``steps``' states once, with the first step it occurs in (sorted within
    a step, so that the first use of a name is the same on every run)."""
    seen: set[Atom] = set()
    states: set[State] = set()
    for step in steps:
        for state in (step.state, step.next_state):
            if state is None or state in states:
                continue
            states.add(state)
            for atom in sorted(state - seen):
                yield step, atom
            seen |= state


def _named(params: tuple[tuple[str | None, str], ...]) -> tuple[tuple[str, str], ...]:
    """Parameters with variables: the given names, else the type's initial in capitals
    (``C`` for a car, ``P``, ``P1`` for two ports), the learner's own style."""
    taken = {v for v, _ in params if v is not None}
    out = []
    for var, type_name in params:
        if var is None:
            letter = next((c for c in type_name if c.isalpha()), "x").upper()
            base = "X" if type_name == OBJECT_TYPE else letter
            var = base
            count = 0
            while var in taken:
                count += 1
                var = f"{base}{count}"
            taken.add(var)
        out.append((var, type_name))
    return tuple(out)


def _some(names: list[str], n: int = 8) -> str:
    shown = ", ".join(names[:n])
    return f"[{shown}{', ...' if len(names) > n else ''}] ({len(names)} objects)"
