"""The three domains of the paper's experiments, as the sweeps see them.

Each has the world its curves run on and the subgoal atoms its tasks are sampled over.
Ordered tasks need non-monotone atoms (``At(X)`` in Room, not ``Visited(X)``, which never
becomes false; the Reacher's At atoms; ``On`` in blocks), see ``ltl2pddl.ltl.monotone``.

* **room**: the real Room environment with the learned DQN controllers (an operator is a
  few grid steps, fast enough for every curve);
* **reacher** and **blocks**: an operator in PyBullet is a physics rollout, too slow for
  the tens of thousands RL needs, so their curves run on the symbolic *twin* (true
  semantics, each skill failing at its measured rate; ``skills.common.twin``), and a
  subset runs in PyBullet (``physical_world``) to be drawn over the twin's curve.

Factories are module-level functions of the domain's name, so worker processes can
build their own world from a job's parameters.
"""

from __future__ import annotations

from ltl2pddl.core.symbols import Atom
from ltl2pddl.core.world import SymbolicWorld
from ltl2pddl.errors import UnknownName

DOMAINS = ("room", "reacher", "blocks")

BLOCKS = 4
"""Cubes in the blocks experiments (the PyBullet benchmarks' four)."""

BLOCKS_MEASURED_FAILURE_RATE = 0.0
"""The Panda's learned skills never failed where the true semantics says they succeed:
0 of 3,000 operators in 60 random walks of 50 (``ltl2pddl bench twin-rates``: Pick 0 of
1,500, Place 0 of 944, PutOnTable 0 of 556; the 95% upper bound on the rate is 0.12%),
and 0 of 300 in ``ltl2pddl bench skills`` (100 trials each from random configurations).
The twin uses that measured rate, zero; ``tests/test_physical_experiments.py`` checks
that a walk has the same outcomes in PyBullet as on the twin."""


def _check(domain: str) -> str:
    if domain not in DOMAINS:
        raise UnknownName(f"unknown experiment domain {domain!r}; use one of: "
                          f"{', '.join(DOMAINS)}")
    return domain


def twin_world(domain: str) -> SymbolicWorld:
    """The world a domain's curves run on (Room's real one, the others' twins)."""
    from skills.common.twin import FailingSkills

    if _check(domain) == "room":
        from skills.room import RoomWorld

        return RoomWorld()
    if domain == "reacher":
        from skills.reacher.twin import MEASURED_FAILURE_RATE, ReacherTwin

        return FailingSkills(ReacherTwin(), MEASURED_FAILURE_RATE)
    from skills.blocks import BlocksWorld

    return FailingSkills(BlocksWorld(BLOCKS), BLOCKS_MEASURED_FAILURE_RATE)


def physical_world(domain: str) -> SymbolicWorld:
    """The domain's simulated world with its learned skills (Room: the same as its curve's)."""
    from ltl2pddl.app.domains import bullet_blocks_world, reacher_world

    if _check(domain) == "room":
        return twin_world(domain)
    if domain == "reacher":
        return reacher_world("default")
    return bullet_blocks_world(str(BLOCKS))


def world_of(domain: str, physics: bool) -> SymbolicWorld:
    """``physical_world`` or ``twin_world``."""
    return physical_world(domain) if physics else twin_world(domain)


def subgoals(domain: str, world: SymbolicWorld) -> list[Atom]:
    """The non-monotone atoms the domain's tasks are sampled over."""
    from ltl2pddl.ltl.samplers import room_subgoals

    if _check(domain) == "room":
        rooms = [o.name for o in world.universe.objects if o.type == "room"]
        return room_subgoals(rooms)
    if domain == "reacher":
        return _reacher_atoms()
    names = [o.name for o in world.universe.objects]
    return [Atom("On", (x, y)) for x in names for y in names if x != y]


def _reacher_atoms() -> list[Atom]:
    from skills.reacher.layout import COLOURS
    from skills.reacher.symbols import at_atom

    return [at_atom(c) for c in COLOURS]
