"""The learners' settings, stated once: the methods and the logic network's hyper-parameters.

``learn_model``, the logic network's training and the ``ltl2pddl learn`` options all take
their defaults from ``LNNConfig``, so a default changed here changes everywhere. The
module imports nothing heavy, so the command line can build its options from it
without loading numpy or torch.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

from ltl2pddl.errors import UnknownName, expect_float, expect_int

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
        """Check every field's type and range, here where ``LNNConfig(...)``, ``updated``
        and ``learn_model``'s keyword overrides all pass, naming the field; store plain
        ints and floats (numpy's would not go into a model file's JSON). A str, a bool, a
        float where a count belongs or a non-finite rate would otherwise reach torch."""
        for name, least in _COUNTS.items():
            count = expect_int(getattr(self, name), f"LNNConfig: {name}", minimum=least)
            object.__setattr__(self, name, count)
        for name, (minimum, above) in _RATES.items():
            rate = expect_float(getattr(self, name), f"LNNConfig: {name}", minimum, above)
            object.__setattr__(self, name, rate)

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


_COUNTS = {"conjunctions": 1, "epochs": 1, "batch_size": 1, "restarts": 1, "min_epochs": 0}
"""LNNConfig's int fields and the least value of each."""
_RATES: dict[str, tuple[float | None, float | None]] = {
    "learning_rate": (None, 0.0), "l2": (0.0, None),
}
"""LNNConfig's float fields and their bounds: (at least, strictly above); all finite."""
