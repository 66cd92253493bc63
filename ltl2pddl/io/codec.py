"""JSON encodings of signatures, rules and objects, shared by model and dataset files."""

from __future__ import annotations

from typing import Any

from ltl2pddl.core.rules import Effect, LiftedAtom, Literal, Outcome, Rule
from ltl2pddl.core.symbols import Object, OperatorSignature, Predicate, Signature
from ltl2pddl.io.files import FileFormatError


def signature_to_json(sig: Signature) -> dict[str, Any]:
    return {
        "name": sig.name,
        "types": [[t, p] for t, p in sig.type_parents],
        "predicates": [[p.name, list(p.types)] for p in sig.predicates],
        "operators": [[o.name, [list(vt) for vt in o.parameters]] for o in sig.operators],
    }


def signature_from_json(data: dict[str, Any]) -> Signature:
    try:
        return Signature(
            name=data["name"],
            type_parents=tuple((t, p) for t, p in data["types"]),
            predicates=tuple(Predicate(n, tuple(ts)) for n, ts in data["predicates"]),
            operators=tuple(
                OperatorSignature(n, tuple((v, t) for v, t in ps)) for n, ps in data["operators"]
            ),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise FileFormatError(f"malformed signature: {exc!r}") from None


def objects_to_json(objects: tuple[Object, ...]) -> list[list[str]]:
    return [[o.name, o.type] for o in objects]


def objects_from_json(data: list[list[str]]) -> tuple[Object, ...]:
    return tuple(Object(n, t) for n, t in data)


def _atom_to_json(atom: LiftedAtom) -> list[Any]:
    return [atom.predicate, list(atom.args)]


def _atom_from_json(data: list[Any]) -> LiftedAtom:
    return LiftedAtom(data[0], tuple(data[1]))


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
    }


def rule_from_json(data: dict[str, Any]) -> Rule:
    try:
        return Rule(
            name=data["name"],
            operator=data["operator"],
            parameters=tuple((v, t) for v, t in data["parameters"]),
            arity=int(data["arity"]),
            precondition=tuple(
                Literal(
                    _atom_from_json(lit["atom"]),
                    bool(lit["positive"]),
                    tuple((v, t) for v, t in lit["exists"]),
                )
                for lit in data["precondition"]
            ),
            outcomes=tuple(
                Outcome(
                    Effect(
                        frozenset(_atom_from_json(a) for a in o["add"]),
                        frozenset(_atom_from_json(a) for a in o["delete"]),
                    ),
                    float(o["probability"]),
                )
                for o in data["outcomes"]
            ),
            support=int(data.get("support", 0)),
        )
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise FileFormatError(f"malformed rule entry: {exc!r}") from None
