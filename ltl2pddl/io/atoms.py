"""Reading ground atoms written by users, with errors that say what would be right."""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable

from ltl2pddl.core.symbols import Atom, Universe
from ltl2pddl.errors import InputError, UnknownName

_ATOM = re.compile(r"\s*([A-Za-z_][\w-]*)\s*(?:\(\s*([^()]*?)\s*\))?\s*$")


class AtomError(InputError):
    """A user-written atom names an unknown predicate or object, or has the wrong arity."""


def nearest(word: str, options: Iterable[str], n: int = 3) -> str:
    """' (did you mean A, B?)' for the closest known names, or '' when none is close."""
    pool = list(options)
    close = difflib.get_close_matches(word, pool, n=n, cutoff=0.5)
    if not close:
        lowered = {o.lower(): o for o in pool}
        close = [lowered[word.lower()]] if word.lower() in lowered else []
    return f" (did you mean {', '.join(close)}?)" if close else ""


class UnknownAtomName(AtomError, UnknownName):
    """An atom names a predicate or an object that the vocabulary does not have."""


def check_atom(atom: Atom, universe: Universe) -> None:
    """The one check of a ground atom against a vocabulary, for atoms users write and atoms
    in data handed to the learner alike: predicate declared, arity, objects known and of
    the declared types. Callers add where the atom stood."""
    sig = universe.signature
    name, args = atom.predicate, atom.args
    if not sig.has_predicate(name):
        known = [p.name for p in sig.predicates]
        raise UnknownAtomName(
            f"unknown predicate {name!r}{nearest(name, known)}; known: {', '.join(known)}"
        )
    pred = sig.predicate(name)
    if len(args) != pred.arity:
        raise AtomError(
            f"{name} takes {pred.arity} argument(s) ({', '.join(pred.types) or 'none'}), "
            f"got {len(args)}"
        )
    for arg, type_name in zip(args, pred.types, strict=True):
        if not universe.has(arg):
            names = [o.name for o in universe.objects]
            raise UnknownAtomName(f"unknown object {arg!r}{nearest(arg, names)}")
        obj = universe.get(arg)
        if not sig.is_subtype(obj.type, type_name):
            raise AtomError(
                f"{arg!r} is a {obj.type}, but {name} expects a {type_name} there "
                f"(objects of that type: {', '.join(universe.of_type(type_name))})"
            )


def parse_atom(text: str, universe: Universe) -> Atom:
    """``"Visited(r4)"`` -> Atom, checked against the universe's signature and objects."""
    match = _ATOM.match(text)
    if not match:
        raise AtomError(f"cannot read {text!r} as an atom; write it as Pred(obj1,obj2)")
    name, inner = match.group(1), match.group(2)
    args = tuple(a.strip() for a in inner.split(",")) if inner else ()
    atom = Atom(name, args)
    try:
        check_atom(atom, universe)
    except AtomError as exc:
        raise type(exc)(f"{exc} in {text.strip()!r}") from None
    return atom


def parse_atoms(text: str, universe: Universe) -> list[Atom]:
    """A conjunction written ``A(x) & B(y)`` or ``A(x), B(y)``."""
    parts = [p for p in re.split(r"\s*(?:&|,(?![^()]*\)))\s*", text.strip()) if p]
    if not parts:
        raise AtomError("expected at least one atom, such as Visited(r4)")
    return [parse_atom(p, universe) for p in parts]
