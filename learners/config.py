"""The learners' settings, stated once: the methods and the logic network's hyper-parameters.

``learn_model``, the logic network's training and the ``ltl2pddl learn`` options all take
their defaults from ``LNNConfig``, so a default changed here changes everywhere. The
module imports nothing heavy, so the command line can build its options from it
without loading numpy or torch.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

from ltl2pddl.errors import InputError, UnknownName

METHODS = ("lnn", "intersect")
"""Precondition learners by name: the paper's logic network and the intersect baseline."""


@dataclass(frozen=True)
class LNNConfig:
    """Hyper-parameters of the logic network; the defaults learn Room and the IPC domains.

    ``conjunctions`` bounds how many rules one effect cluster can get. ``epochs`` is an
    upper bound: training stops early, checked every 5 epochs from ``min_epochs`` on,
    once the crisp readout classifies every example. ``l2`` pulls memberships to 0,
    which keeps rules short. ``restarts`` fresh initialisations are tried while a
    network is not exact, and the best is kept.
    """

    conjunctions: int = 4
    epochs: int = 150
    batch_size: int = 32
    learning_rate: float = 0.05
    l2: float = 1e-3
    restarts: int = 3
    min_epochs: int = 20

    def __post_init__(self) -> None:
        for name in ("conjunctions", "epochs", "batch_size", "restarts"):
            if getattr(self, name) < 1:
                raise InputError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.min_epochs < 0:
            raise InputError(f"min_epochs must be >= 0, got {self.min_epochs}")
        if not self.learning_rate > 0:
            raise InputError(f"learning_rate must be > 0, got {self.learning_rate}")
        if not self.l2 >= 0:
            raise InputError(f"l2 must be >= 0, got {self.l2}")

    def updated(self, **changes: Any) -> LNNConfig:
        """A copy with the named fields changed; a name that is no field is refused."""
        known = [f.name for f in fields(self)]
        unknown = sorted(set(changes) - set(known))
        if unknown:
            raise UnknownName(
                f"unknown logic-network hyper-parameter(s) {', '.join(unknown)}; "
                f"known: {', '.join(known)}"
            )
        return replace(self, **changes)
