"""The domains the command line knows, each a world factory plus a sensible default task."""

from __future__ import annotations

import functools
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ltl2pddl.core.symbols import Atom, GroundAction, State
from ltl2pddl.core.world import SymbolicWorld
from ltl2pddl.errors import InputError, UnknownName

if TYPE_CHECKING:
    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.data.dataset import Dataset


EdgeCosts = Callable[[SymbolicWorld, str | None], Callable[[], Callable[[GroundAction], float]]]
"""Edge costs of a domain: from the world (and the reaching policy's path, for a world
whose own controller has no critic) to a factory of cost functions."""


@dataclass(frozen=True)
class DomainSpec:
    name: str
    description: str
    make_world: Callable[..., SymbolicWorld]
    """``make_world(layout)``; a domain with ``controllers`` also takes ``controller`` and
    ``policy`` keywords (the skills that execute its operators), a ``simulated`` one a
    ``disturbance``."""
    default_goal: Callable[[State], list[Atom]]
    default_trajectories: int
    simulated: bool = False
    """A physics simulation: slow enough to collect in parallel processes, and someone
    else may move things (``--disturb``)."""
    controllers: tuple[str, ...] = ()
    """The skills that can execute the operators, by ``--controller`` name, the default
    first; empty where operators act on the symbols directly."""
    executes_in: str | None = None
    """The domain whose world ``ltl2pddl run`` executes plans in (same vocabulary)."""
    costs: EdgeCosts | None = None
    """``costs(world, policy)``: how the domain's skills price operators (``ltl2pddl run
    --costs critic``), a factory the run asks for fresh costs at every (re)plan; None
    where the skills have no such measure."""
    planner: str = "fast-downward"
    """The engine ``ltl2pddl run`` plans with unless ``--planner`` names another."""


def room_world(layout: str | None, controller: str = "learned", policy: str | None = None
               ) -> SymbolicWorld:
    """Module level (picklable). The shortest-path controller takes no policy file; one
    given with it is only for ``--costs critic`` (``room_critic_costs``)."""
    from skills.room import RoomLayout, RoomWorld

    return RoomWorld(RoomLayout.named(layout or "default"), controller=controller,
                     policy=policy if controller == "learned" else None)


def room_critic_costs(world: SymbolicWorld, policy: str | None
                      ) -> Callable[[], Callable[[GroundAction], float]]:
    """The learned controller's Q-values price each ``FromTo`` from the current state (see
    ``skills.room.costs``). The shortest-path controller may execute; the policy at
    ``policy`` (or the shipped one) still prices."""
    from skills.room import LearnedRoomController, RoomWorld
    from skills.room.costs import learned_costs
    from skills.room.learned import shared_controller

    if not isinstance(world, RoomWorld):
        raise InputError(f"critic costs need the Room world, not {type(world).__name__}")
    controller = world.controller
    if not isinstance(controller, LearnedRoomController):
        controller = shared_controller(policy)
    return functools.partial(learned_costs, world, controller)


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
        raise InputError("every room is reachable without a key; give a goal with --goal")
    return [Atom("Visited", (behind[0],))]


def _blocks_world(layout: str | None) -> SymbolicWorld:
    from skills.blocks import BlocksWorld

    return BlocksWorld(_block_count(layout))


def _block_count(layout: str | None) -> int:
    if layout is not None and not layout.isdigit():
        raise InputError(f"blocks layouts are block counts (e.g. --layout 5), got {layout!r}")
    return int(layout) if layout else 4


def bullet_blocks_world(layout: str | None, controller: str = "learned",
                        policy: str | None = None, disturbance: float = 0.0) -> SymbolicWorld:
    """Module level (picklable), so parallel collection can build one per process."""
    from skills.blocks.pybullet_world import BulletBlocksWorld

    n = _block_count(layout)
    if not 3 <= n <= 6:
        raise InputError(f"the PyBullet blocks world has 3..6 blocks, got {n}")
    return BulletBlocksWorld(n, controller=controller, policy_path=policy,
                             disturbance=disturbance)


def bullet_critic_costs(world: SymbolicWorld, policy: str | None
                        ) -> Callable[[], Callable[[GroundAction], float]]:
    """The reaching policy's critic prices each operator from the current poses (see
    ``skills.blocks.costs``). IK may execute; the critic still prices, from ``policy``."""
    from skills.blocks.controllers import PolicyController
    from skills.blocks.costs import critic_costs
    from skills.blocks.pybullet_world import BulletBlocksWorld

    if not isinstance(world, BulletBlocksWorld):
        raise InputError(f"critic costs need the PyBullet blocks world, not {type(world).__name__}")
    controller = world.controller
    if not isinstance(controller, PolicyController):
        controller = PolicyController.load(policy)
    return functools.partial(critic_costs, world, controller)


def reacher_layout(layout: str | None) -> tuple[int, str]:
    """``--layout`` of the Reacher: ``default`` (balls of seed 0, the paper's precedences:
    green needs red, yellow needs blue), a ball-layout seed ``N`` (the paper's
    precedences), or ``dag-N`` (balls and a random precedence DAG, both of seed N)."""
    text = layout or "default"
    if text == "default":
        return 0, "paper"
    kind, _, number = text.rpartition("-") if text.startswith("dag-") else ("", "", text)
    if number.isdigit() and kind in ("", "dag") and int(number) < 2**32:
        return int(number), "random" if kind == "dag" else "paper"
    raise InputError(f"reacher layouts are default, a ball-layout seed N (e.g. --layout 3) or "
                     f"dag-N for random precedences of seed N (e.g. --layout dag-3); got "
                     f"{text!r}")


def reacher_world(layout: str | None, controller: str = "learned", policy: str | None = None,
                  disturbance: float = 0.0) -> SymbolicWorld:
    """Module level (picklable), so parallel collection can build one per process. The IK
    controller takes no policy file; one given with it is only for ``--costs critic``
    (``reacher_critic_costs``)."""
    from skills.reacher import Precedences
    from skills.reacher.controllers import make_controller
    from skills.reacher.world import ReacherWorld

    if disturbance:
        raise InputError("--disturb: nothing moves the Reacher's balls behind the plan's back "
                         "(it applies to blocks-pybullet)")
    seed, kind = reacher_layout(layout)
    precedences = Precedences.random(seed) if kind == "random" else Precedences.default()
    return ReacherWorld(seed=seed, precedences=precedences,
                        controller=make_controller(controller,
                                                   policy if controller == "learned" else None))


def reacher_critic_costs(world: SymbolicWorld, policy: str | None
                         ) -> Callable[[], Callable[[GroundAction], float]]:
    """The reaching policy's critic prices each ``GoTo`` from the arm's current state (see
    ``skills.reacher.costs``). IK may execute; the critic still prices, from ``policy``."""
    from skills.reacher.controllers import ReacherPolicyController, shared_policy_controller
    from skills.reacher.costs import critic_costs
    from skills.reacher.world import ReacherWorld

    if not isinstance(world, ReacherWorld):
        raise InputError(f"critic costs need the Reacher world, not {type(world).__name__}")
    controller = world.controller
    if not isinstance(controller, ReacherPolicyController):
        controller = shared_policy_controller(policy)
    return functools.partial(critic_costs, world, controller)


def _reacher_goal(state: State) -> list[Atom]:
    """Green and yellow visited: the paper's precedences make the plan visit red and blue
    first, though the goal never names them."""
    return [Atom("GreenVisited", ()), Atom("YellowVisited", ())]


def _blocks_goal(state: State) -> list[Atom]:
    blocks = sorted({a.args[0] for a in state if a.predicate in ("OnTable", "On", "Holding")})
    on = {a.args for a in state if a.predicate == "On"}
    for low in blocks:
        for high in blocks:
            if high != low and (high, low) not in on:
                return [Atom("On", (high, low))]
    raise InputError("no stacking goal left to choose; give one with --goal")


DOMAINS: dict[str, DomainSpec] = {
    "room": DomainSpec(
        "room",
        "grid of rooms with walls, coloured locks and their keys (Xu & Fekri 2022)",
        room_world,
        _room_goal,
        50,
        controllers=("learned", "bfs"),
        costs=room_critic_costs,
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
        controllers=("learned", "ik"),
        costs=bullet_critic_costs,
    ),
    "reacher": DomainSpec(
        "reacher",
        "the paper's planar 2-link arm in PyBullet visiting five coloured balls, some only "
        "after others; --layout: default, a ball-layout seed N, or dag-N (random "
        "precedences)",
        reacher_world,
        _reacher_goal,
        100,
        simulated=True,
        controllers=("learned", "ik"),
        costs=reacher_critic_costs,
        planner="fast-downward-opt",
    ),
}


def domain(name: str) -> DomainSpec:
    try:
        return DOMAINS[name]
    except KeyError:
        raise UnknownName(f"unknown domain {name!r}; known: {', '.join(DOMAINS)}") from None


ROOM_TRAJECTORIES = 50
"""The paper's Room data: K = 50 random trajectories of at most 100 operators."""


def room_dataset(seed: int = 0, trajectories: int = ROOM_TRAJECTORIES,
                 max_steps: int = 100) -> Dataset:
    """Random exploration of the default Room layout (the data every Room benchmark learns
    from), seeded so that two benchmarks with the same seed learn from the same data."""
    from ltl2pddl.data.collect import collect_dataset
    from skills.room import RoomWorld

    return collect_dataset(RoomWorld(), trajectories, max_steps, seed=seed)


def room_model(seed: int = 0, trajectories: int = ROOM_TRAJECTORIES,
               method: str = "lnn") -> LearnedModel:
    """The Room rules learned from ``room_dataset(seed, trajectories)``; lifted, so they
    hold on every Room layout and grid size."""
    from learners import learn_model

    return learn_model(room_dataset(seed, trajectories), method=method, seed=seed,
                       progress=False)


def symbolic_blocks_model(seed: int = 0, trajectories: int = 100, blocks: int = 4
                          ) -> LearnedModel:
    """The blocks rules learned without physics (K trajectories of 100 operators in the
    symbolic world of ``blocks`` cubes); lifted, so they hold for any number of blocks."""
    from learners import learn_model
    from ltl2pddl.data.collect import collect_dataset
    from skills.blocks import BlocksWorld

    return learn_model(collect_dataset(BlocksWorld(blocks), trajectories, 100, seed=seed),
                       seed=seed, progress=False)
