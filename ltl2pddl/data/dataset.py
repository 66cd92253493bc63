"""Collections of transitions with the world they came from, saved as compact JSON.

States are stored once each as lists of indices into an atom table, with the
successor as a diff, which keeps a 5000-step Room dataset to a few megabytes.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ltl2pddl.core.symbols import Atom, GroundAction, State, Transition, Universe
from ltl2pddl.io.codec import (
    objects_from_json,
    objects_to_json,
    signature_from_json,
    signature_to_json,
)
from ltl2pddl.io.files import FileFormatError, read_json, write_json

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
        try:
            universe = Universe(
                signature_from_json(data["signature"]), objects_from_json(data["objects"])
            )
            atoms = [Atom(p, tuple(args)) for p, args in data["atoms"]]
            states = [frozenset(atoms[i] for i in s) for s in data["states"]]
            trajectories = tuple(
                tuple(
                    Transition(states[s], GroundAction(op, tuple(args)), states[n], cost)
                    for s, op, args, n, cost in traj
                )
                for traj in data["trajectories"]
            )
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise FileFormatError(f"malformed dataset: {exc!r}") from None
        return cls(universe, trajectories, dict(data.get("metadata", {})))

    def save(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        return write_json(path, DATASET_FORMAT, DATASET_SCHEMA_VERSION, self.to_json(),
                          overwrite=overwrite)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Dataset:
        return cls.from_json(read_json(path, DATASET_FORMAT, DATASET_SCHEMA_VERSION))
