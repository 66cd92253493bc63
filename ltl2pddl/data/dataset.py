"""Collections of transitions with the world they came from, saved as trace files.

``Dataset.save`` writes JSON Lines (``ltl2pddl.io.trace_format``): a header with the
vocabulary and the objects, then one line per transition with its states in full. It is
the format users write their own logs in, so data collected here and data from elsewhere
are one format, readable and appendable line by line. ``Dataset.load`` also reads the
older single JSON document (``"format": "ltl2pddl.dataset"``, states stored once each as
lists of indices into an atom table), which ``to_json``/``from_json`` still convert.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ltl2pddl.core.symbols import Atom, GroundAction, State, Transition, Universe
from ltl2pddl.io import validate as check
from ltl2pddl.io.atoms import nearest
from ltl2pddl.io.codec import (
    atom_parts_from_json,
    objects_from_json,
    objects_to_json,
    operator_from_json,
    signature_from_json,
    signature_to_json,
)
from ltl2pddl.io.files import FileFormatError, atomic_write_text, read_json, read_text
from ltl2pddl.io.trace_format import TRACES_FORMAT, TraceProblem, format_traces, parse_traces

# names the kind of file, not the module that writes it, so it stays when code moves
DATASET_FORMAT = "ltl2pddl.dataset"
DATASET_SCHEMA_VERSION = 1


@dataclass(frozen=True)
class Dataset:
    """Transitions from one world (its universe), grouped in trajectories."""

    universe: Universe
    trajectories: tuple[tuple[Transition, ...], ...]
    metadata: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    @property
    def transitions(self) -> list[Transition]:
        return [t for traj in self.trajectories for t in traj]

    def __len__(self) -> int:
        return sum(len(t) for t in self.trajectories)

    def __iter__(self) -> Iterator[Transition]:
        return iter(self.transitions)

    def to_json(self) -> dict[str, Any]:
        atom_ids: dict[Atom, int] = {}
        state_ids: dict[State, int] = {}
        states: list[list[int]] = []

        def atom_id(a: Atom) -> int:
            return atom_ids.setdefault(a, len(atom_ids))

        def state_id(s: State) -> int:
            if s not in state_ids:
                state_ids[s] = len(states)
                # atoms numbered in sorted order, not set order: the same data, the same file
                states.append(sorted(atom_id(a) for a in sorted(s)))
            return state_ids[s]

        trajs = []
        for traj in self.trajectories:
            trajs.append(
                [
                    [
                        state_id(t.state),
                        t.action.operator,
                        list(t.action.args),
                        state_id(t.next_state),
                        t.cost,
                    ]
                    for t in traj
                ]
            )
        return {
            "signature": signature_to_json(self.universe.signature),
            "objects": objects_to_json(self.universe.objects),
            "atoms": [[a.predicate, list(a.args)] for a in atom_ids],
            "states": states,
            "trajectories": trajs,
            "metadata": self.metadata,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Dataset:
        """A dataset from its JSON body. Every index is checked against the table it points
        into (Python would wrap a negative one silently), and every atom and action against
        the signature and the objects, with the field's path in the error."""
        body = check.as_object(data, "dataset")

        def top(key: str) -> Any:
            return check.required(body, key, "")

        signature = signature_from_json(top("signature"), "signature")
        universe = Universe(signature, objects_from_json(top("objects"), signature))
        atoms = []
        for i, entry in enumerate(check.as_list(top("atoms"), "atoms")):
            at = f"atoms[{i}]"
            name, args = atom_parts_from_json(entry, signature, at)
            for j, arg in enumerate(args):
                _known_object(universe, arg, f"{at}[1][{j}]")
            atoms.append(Atom(name, tuple(args)))
        states = []
        for i, entry in enumerate(check.as_list(top("states"), "states")):
            indexes = check.as_list(entry, f"states[{i}]")
            states.append(frozenset(
                atoms[check.as_int(k, f"states[{i}][{j}]", high=len(atoms))]
                for j, k in enumerate(indexes)
            ))
        trajectories = []
        for i, traj in enumerate(check.as_list(top("trajectories"), "trajectories")):
            steps = check.as_list(traj, f"trajectories[{i}]")
            trajectories.append(tuple(
                _transition(step, f"trajectories[{i}][{j}]", universe, states)
                for j, step in enumerate(steps)
            ))
        metadata = check.as_metadata(body.get("metadata", {}), "metadata")
        return cls(universe, tuple(trajectories), metadata)

    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        """Write a trace file (JSON Lines with a full header: ``ltl2pddl.io.trace_format``),
        atomically, whatever ``path`` ends in (``dataset.jsonl`` by convention). Costs,
        trajectory boundaries and metadata are kept, so ``load`` gives this dataset back."""
        problem = TraceProblem(self.universe, self.trajectories, self.metadata)
        return atomic_write_text(path, format_traces([problem]), overwrite=overwrite)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Dataset:
        """A dataset from a trace file of one problem, or from the older JSON document,
        told apart by content (both were written under the name ``dataset.json``)."""
        text = read_text(path)
        if _is_dataset_document(text, path):
            document = read_json(path, DATASET_FORMAT, DATASET_SCHEMA_VERSION)
            try:
                return cls.from_json(document)
            except FileFormatError as error:
                raise FileFormatError(f"{path}: {error}") from None
        problems = parse_traces([(path, text)])
        if len(problems) != 1:
            raise FileFormatError(f"{path} holds {len(problems)} problems (one per header); a "
                                  "Dataset is one, read them with "
                                  "ltl2pddl.data.traces.read_traces")
        (problem,) = problems
        return cls(problem.universe, problem.trajectories, problem.metadata)


def _is_dataset_document(text: str, path: str | os.PathLike[str]) -> bool:
    """Whether ``text`` is one JSON document that is not a trace line: the old format (or
    another file, which ``read_json`` then names by its format tag). A trace file of more
    than one line is not one JSON document, and one of a single line is a trace line."""
    try:
        document = json.loads(text)
    except json.JSONDecodeError:
        return False
    except RecursionError:
        raise FileFormatError(
            f"{path} is nested deeper than the JSON reader allows (about "
            f"{sys.getrecursionlimit()} levels); it is not a file ltl2pddl wrote"
        ) from None
    if not isinstance(document, dict):
        return True
    return "format" in document and document["format"] != TRACES_FORMAT


def _known_object(universe: Universe, name: str, path: str) -> None:
    if not universe.has(name):
        known = [o.name for o in universe.objects]
        raise FileFormatError(f"{path}: unknown object {name!r}{nearest(name, known)}")


def _transition(data: Any, path: str, universe: Universe, states: list[State]) -> Transition:
    """``[state index, operator, [args], next state index, cost or null]``, checked."""
    state, operator, args, following, cost = check.as_list(data, path, 5)
    name = operator_from_json(operator, universe.signature, check.sub(path, 1)).name
    arg_list = check.as_str_list(args, check.sub(path, 2))
    arity = universe.signature.operator(name).arity
    if len(arg_list) != arity:
        raise FileFormatError(
            f"{check.sub(path, 2)}: {name} takes {arity} argument(s), found {len(arg_list)}"
        )
    for k, arg in enumerate(arg_list):
        _known_object(universe, arg, check.sub(check.sub(path, 2), k))
    return Transition(
        states[check.as_int(state, check.sub(path, 0), high=len(states))],
        GroundAction(name, tuple(arg_list)),
        states[check.as_int(following, check.sub(path, 3), high=len(states))],
        None if cost is None else check.as_number(cost, check.sub(path, 4), low=0.0),
    )
