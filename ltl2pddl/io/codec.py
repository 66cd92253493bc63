"""JSON encodings of signatures, rules and objects, shared by model and dataset files.

Readers check every field against the schema and the signature (declared names, arities,
parameters) and raise :class:`FileFormatError` with the field's path, so a hand-edited or
foreign file is refused where it is wrong instead of giving a model that fails later.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

from ltl2pddl.core.rules import Effect, LiftedAtom, Literal, Outcome, Rule
from ltl2pddl.core.symbols import OBJECT_TYPE, Object, OperatorSignature, Predicate, Signature
from ltl2pddl.io.atoms import nearest
from ltl2pddl.io.files import FileFormatError
from ltl2pddl.io.validate import (
    as_bool,
    as_int,
    as_list,
    as_number,
    as_object,
    as_str,
    as_str_list,
    required,
    sub,
)


def signature_to_json(sig: Signature) -> dict[str, Any]:
    return {
        "name": sig.name,
        "types": [[t, p] for t, p in sig.type_parents],
        "predicates": [[p.name, list(p.types)] for p in sig.predicates],
        "operators": [[o.name, [list(vt) for vt in o.parameters]] for o in sig.operators],
    }


def signature_from_json(data: Any, path: str = "signature") -> Signature:
    """Read a signature, refusing duplicate names and undeclared types with the field's path."""
    body = as_object(data, path)
    types: list[tuple[str, str | None]] = []
    entries = as_list(required(body, "types", path), sub(path, "types"))
    for i, entry in enumerate(entries):
        at = sub(sub(path, "types"), i)
        name, parent = as_list(entry, at, 2)
        parent_name = None if parent is None else as_str(parent, sub(at, 1))
        types.append((as_str(name, sub(at, 0)), parent_name))
    _unique([t for t, _ in types], sub(path, "types"), "type")
    declared = {t for t, _ in types} | {OBJECT_TYPE}
    for i, (_, parent_name) in enumerate(types):
        if parent_name is not None:
            _declared_type(parent_name, declared, sub(sub(sub(path, "types"), i), 1))
    predicates = []
    entries = as_list(required(body, "predicates", path), sub(path, "predicates"))
    for i, entry in enumerate(entries):
        at = sub(sub(path, "predicates"), i)
        name, arg_types = as_list(entry, at, 2)
        arg_list = as_str_list(arg_types, sub(at, 1))
        for j, type_name in enumerate(arg_list):
            _declared_type(type_name, declared, sub(sub(at, 1), j))
        predicates.append(Predicate(as_str(name, sub(at, 0)), tuple(arg_list)))
    _unique([p.name for p in predicates], sub(path, "predicates"), "predicate")
    operators = []
    entries = as_list(required(body, "operators", path), sub(path, "operators"))
    for i, entry in enumerate(entries):
        at = sub(sub(path, "operators"), i)
        name, params = as_list(entry, at, 2)
        operators.append(OperatorSignature(as_str(name, sub(at, 0)),
                                           _typed_variables(params, sub(at, 1), declared)))
    _unique([o.name for o in operators], sub(path, "operators"), "operator")
    return Signature(
        name=as_str(required(body, "name", path), sub(path, "name")),
        type_parents=tuple(types),
        predicates=tuple(predicates),
        operators=tuple(operators),
    )


def _unique(names: list[str], path: str, what: str) -> None:
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in seen:
            raise FileFormatError(
                f"{sub(path, i)}: duplicate {what} name {name!r} (also at {sub(path, seen[name])})"
            )
        seen[name] = i


def _declared_type(name: str, declared: set[str], path: str) -> None:
    if name not in declared:
        raise FileFormatError(
            f"{path}: unknown type {name!r}{nearest(name, sorted(declared))}; "
            f"declared: {sorted(declared)}"
        )


def _typed_variables(data: Any, path: str, declared: set[str]) -> tuple[tuple[str, str], ...]:
    """``[[var, type], ...]`` with declared types and no variable twice."""
    out = []
    for i, entry in enumerate(as_list(data, path)):
        at = sub(path, i)
        var, type_name = as_list(entry, at, 2)
        out.append((as_str(var, sub(at, 0)), as_str(type_name, sub(at, 1))))
        _declared_type(out[-1][1], declared, sub(at, 1))
    _unique([v for v, _ in out], path, "variable")
    return tuple(out)


def objects_to_json(objects: tuple[Object, ...]) -> list[list[str]]:
    return [[o.name, o.type] for o in objects]


def objects_from_json(data: Any, signature: Signature, path: str = "objects"
                      ) -> tuple[Object, ...]:
    """Read objects, each of a declared type, no name twice."""
    declared = set(signature.types) | {OBJECT_TYPE}
    objects = []
    for i, entry in enumerate(as_list(data, path)):
        at = sub(path, i)
        name, type_name = as_list(entry, at, 2)
        objects.append(Object(as_str(name, sub(at, 0)), as_str(type_name, sub(at, 1))))
        _declared_type(objects[-1].type, declared, sub(at, 1))
    _unique([o.name for o in objects], path, "object")
    return tuple(objects)


def atom_parts_from_json(data: Any, signature: Signature, path: str) -> tuple[str, list[str]]:
    """``[predicate, [arg, ...]]`` of a declared predicate with as many arguments as it takes."""
    predicate, args = as_list(data, path, 2)
    name = as_str(predicate, sub(path, 0))
    if not signature.has_predicate(name):
        known = sorted(p.name for p in signature.predicates)
        raise FileFormatError(
            f"{sub(path, 0)}: unknown predicate {name!r}{nearest(name, known)}; known: {known}"
        )
    arg_list = as_str_list(args, sub(path, 1))
    arity = signature.predicate(name).arity
    if len(arg_list) != arity:
        raise FileFormatError(
            f"{sub(path, 1)}: {name} takes {arity} argument(s), found {len(arg_list)}"
        )
    return name, arg_list


def _atom_to_json(atom: LiftedAtom) -> list[Any]:
    return [atom.predicate, list(atom.args)]


def _atom_from_json(data: Any, signature: Signature, variables: Collection[str],
                    path: str) -> LiftedAtom:
    name, args = atom_parts_from_json(data, signature, path)
    for j, var in enumerate(args):
        if var not in variables:
            raise FileFormatError(
                f"{sub(sub(path, 1), j)}: {var!r} is not a parameter of the rule "
                f"(parameters: {sorted(variables)})"
            )
    return LiftedAtom(name, tuple(args))


def rule_to_json(rule: Rule) -> dict[str, Any]:
    return {
        "name": rule.name,
        "operator": rule.operator,
        "parameters": [list(p) for p in rule.parameters],
        "arity": rule.arity,
        "precondition": [
            {
                "atom": _atom_to_json(lit.atom),
                "positive": lit.positive,
                "exists": [list(e) for e in lit.exists],
            }
            for lit in rule.precondition
        ],
        "outcomes": [
            {
                "add": sorted(_atom_to_json(a) for a in o.effect.add),
                "delete": sorted(_atom_to_json(a) for a in o.effect.delete),
                "probability": o.probability,
            }
            for o in rule.outcomes
        ],
        "support": rule.support,
        # positions in "precondition" of the literals no failure required (see Rule)
        "kept_for_safety": [rule.precondition.index(lit) for lit in rule.kept_for_safety],
    }


def operator_from_json(data: Any, signature: Signature, path: str) -> OperatorSignature:
    """The operator of ``signature`` that ``data`` names, with the nearest names if none."""
    name = as_str(data, path)
    known = [o.name for o in signature.operators]
    if name not in known:
        raise FileFormatError(
            f"{path}: unknown operator {name!r}{nearest(name, known)}; known: {sorted(known)}"
        )
    return signature.operator(name)


def rule_from_json(data: Any, signature: Signature, path: str = "rule") -> Rule:
    """Read one rule of ``signature``, checking every field (see :mod:`ltl2pddl.io.validate`)."""
    body = as_object(data, path)
    declared = set(signature.types) | {OBJECT_TYPE}
    operator = operator_from_json(required(body, "operator", path), signature,
                                  sub(path, "operator"))
    parameters = _typed_variables(required(body, "parameters", path), sub(path, "parameters"),
                                  declared)
    arity = operator.arity
    found_arity = as_int(required(body, "arity", path), sub(path, "arity"),
                         high=len(parameters) + 1)
    if found_arity != arity:
        raise FileFormatError(f"{sub(path, 'arity')}: {operator.name} takes {arity} argument(s), "
                              f"found {found_arity}")
    variables = {v for v, _ in parameters}
    precondition = []
    literals = as_list(required(body, "precondition", path), sub(path, "precondition"))
    for i, entry in enumerate(literals):
        at = sub(sub(path, "precondition"), i)
        lit = as_object(entry, at)
        exists = _typed_variables(lit.get("exists", []), sub(at, "exists"), declared)
        for j, (var, _) in enumerate(exists):
            if var in variables:
                raise FileFormatError(f"{sub(sub(at, 'exists'), j)}: {var!r} is already a "
                                      "parameter of the rule")
        atom = _atom_from_json(required(lit, "atom", at), signature,
                               variables | {v for v, _ in exists}, sub(at, "atom"))
        positive = as_bool(required(lit, "positive", at), sub(at, "positive"))
        precondition.append(Literal(atom, positive, exists))
    outcomes = []
    entries = as_list(required(body, "outcomes", path), sub(path, "outcomes"))
    if not entries:
        raise FileFormatError(f"{sub(path, 'outcomes')}: a rule needs at least one outcome")
    for i, entry in enumerate(entries):
        at = sub(sub(path, "outcomes"), i)
        outcome = as_object(entry, at)
        lists = {}
        for key in ("add", "delete"):
            atoms = as_list(required(outcome, key, at), sub(at, key))
            lists[key] = frozenset(_atom_from_json(a, signature, variables, sub(sub(at, key), j))
                                   for j, a in enumerate(atoms))
        probability = as_number(required(outcome, "probability", at), sub(at, "probability"),
                                low=0.0, high=1.0)
        outcomes.append(Outcome(Effect(lists["add"], lists["delete"]), probability))
    total = sum(o.probability for o in outcomes)
    if total > 1.0 + 1e-6:
        raise FileFormatError(f"{sub(path, 'outcomes')}: probabilities sum to {total:g}, "
                              "more than 1")
    return Rule(
        name=as_str(required(body, "name", path), sub(path, "name")),
        operator=operator.name,
        parameters=parameters,
        arity=arity,
        precondition=tuple(precondition),
        outcomes=tuple(outcomes),
        support=as_int(body.get("support", 0), sub(path, "support")),
        kept_for_safety=_kept_for_safety(body, precondition, path),
    )


def _kept_for_safety(body: dict[str, Any], precondition: list[Literal], path: str
                     ) -> tuple[Literal, ...]:
    """The literals that ``"kept_for_safety"`` points at (positions in the precondition);
    a model written before the field existed kept none."""
    at = sub(path, "kept_for_safety")
    positions = as_list(body.get("kept_for_safety", []), at)
    return tuple(precondition[as_int(k, sub(at, i), high=len(precondition))]
                 for i, k in enumerate(positions))
