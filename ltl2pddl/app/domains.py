"""The domains the command line knows, each a world factory plus a sensible default task."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from ltl2pddl.core.symbols import Atom, State
from ltl2pddl.core.world import SymbolicWorld


@dataclass(frozen=True)
class DomainSpec:
    name: str
    description: str
    make_world: Callable[..., SymbolicWorld]
    """``make_world(layout)``; a ``simulated`` domain also takes ``controller`` and
    ``policy`` keywords (the skills that execute its operators)."""
    default_goal: Callable[[State], list[Atom]]
    default_trajectories: int
    simulated: bool = False
    executes_in: str | None = None
    """The domain whose world ``ltl2pddl run`` executes plans in (same vocabulary)."""


def _room_world(layout: str | None) -> SymbolicWorld:
    from skills.room import RoomLayout, RoomWorld

    return RoomWorld(RoomLayout.named(layout or "default"))


def rooms_behind_locks(state: State) -> list[str]:
    """Rooms the agent cannot reach through open doors from where it stands."""
    here = next(a.args[0] for a in state if a.predicate == "At")
    edges: dict[str, set[str]] = {}
    rooms: set[str] = set()
    for atom in state:
        if atom.predicate in ("Connect", "Lock"):
            rooms.update(atom.args[:2])
        if atom.predicate == "Connect":
            edges.setdefault(atom.args[0], set()).add(atom.args[1])
    seen, queue = {here}, deque([here])
    while queue:
        room = queue.popleft()
        for nxt in edges.get(room, ()):
            if nxt not in seen:
                seen.add(nxt)
                queue.append(nxt)
    return sorted(rooms - seen, key=lambda r: int(r[1:]) if r[1:].isdigit() else 0)


def _room_goal(state: State) -> list[Atom]:
    behind = rooms_behind_locks(state)
    if not behind:
        raise ValueError("every room is reachable without a key; give a goal with --goal")
    return [Atom("Visited", (behind[0],))]


def _blocks_world(layout: str | None) -> SymbolicWorld:
    from skills.blocks import BlocksWorld

    return BlocksWorld(_block_count(layout))


def _block_count(layout: str | None) -> int:
    if layout is not None and not layout.isdigit():
        raise ValueError(f"blocks layouts are block counts (e.g. --layout 5), got {layout!r}")
    return int(layout) if layout else 4


def bullet_blocks_world(layout: str | None, controller: str = "learned",
                        policy: str | None = None, disturbance: float = 0.0) -> SymbolicWorld:
    """Module level (picklable), so parallel collection can build one per process."""
    from skills.blocks.pybullet_world import BulletBlocksWorld

    n = _block_count(layout)
    if not 3 <= n <= 6:
        raise ValueError(f"the PyBullet blocks world has 3..6 blocks, got {n}")
    return BulletBlocksWorld(n, controller=controller, policy_path=policy,
                             disturbance=disturbance)


def _blocks_goal(state: State) -> list[Atom]:
    blocks = sorted({a.args[0] for a in state if a.predicate in ("OnTable", "On", "Holding")})
    on = {a.args for a in state if a.predicate == "On"}
    for low in blocks:
        for high in blocks:
            if high != low and (high, low) not in on:
                return [Atom("On", (high, low))]
    raise ValueError("no stacking goal left to choose; give one with --goal")


DOMAINS: dict[str, DomainSpec] = {
    "room": DomainSpec(
        "room",
        "grid of rooms with walls, coloured locks and their keys (Xu & Fekri 2022)",
        _room_world,
        _room_goal,
        50,
    ),
    "blocks": DomainSpec(
        "blocks",
        "symbolic block stacking (Pick, Place, PutOnTable); --layout is the block count",
        _blocks_world,
        _blocks_goal,
        100,
        executes_in="blocks-pybullet",
    ),
    "blocks-pybullet": DomainSpec(
        "blocks-pybullet",
        "block stacking with a Franka Panda in PyBullet, skills executing each operator; "
        "--layout is the block count (3..6)",
        bullet_blocks_world,
        _blocks_goal,
        100,
        simulated=True,
    ),
}


def domain(name: str) -> DomainSpec:
    try:
        return DOMAINS[name]
    except KeyError:
        raise KeyError(f"unknown domain {name!r}; known: {', '.join(DOMAINS)}") from None
