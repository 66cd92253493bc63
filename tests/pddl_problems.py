"""The tests' own PDDL: six small domains in ``tests/pddl/`` and seeded problem generators.

The tests need real PDDL that was not written through our exporter, covering what
users' domains contain (untyped STRIPS, unary "type" predicates, a 0-ary predicate,
a repeated variable name in a predicate declaration, a type hierarchy, negative
preconditions, a constant). The domains live beside the tests, and problems are
generated here from a seed, so that a fresh clone tests the same thing on any machine.

``DOMAINS`` are the five that our STRIPS reader (``ltl2pddl.io.pddl_reader``) accepts;
tests that learn or export rules iterate over them. ``FEATURE_DOMAINS`` use the ADL that
classical planners accept beyond that (quantified and disjunctive preconditions,
conditional effects, action costs), for the tests of instructions on any PDDL problem;
they are kept out of ``DOMAINS`` so that those tests do not meet features they refuse.

Every generated problem is solvable (each generator builds its goal from a reachable
configuration) and its goal is not already true in the initial state.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from unified_planning.model import Problem

from ltl2pddl.io.pddl_reader import read_pddl_problem

PDDL_DIR = Path(__file__).resolve().parent / "pddl"
DOMAINS = ("blocks", "porter", "lift", "transport", "doors")
FEATURE_DOMAINS = ("briefcase",)
ALL_DOMAINS = DOMAINS + FEATURE_DOMAINS


@dataclass(frozen=True)
class GeneratedProblem:
    """One problem file's text, with the file name it is written under."""

    domain: str
    name: str
    text: str


def domain_file(domain: str) -> Path:
    """The domain file of ``domain`` (one of ``ALL_DOMAINS``)."""
    if domain not in ALL_DOMAINS:
        raise ValueError(f"unknown test domain {domain!r}; choose one of "
                         f"{', '.join(ALL_DOMAINS)}")
    return PDDL_DIR / f"{domain}.pddl"


def _problem(name: str, domain: str, objects: list[str], init: list[str],
             goal: list[str], metric: str | None = None) -> str:
    lines = [f"(define (problem {name})", f"  (:domain {domain})"]
    if objects:
        lines.append(f"  (:objects {' '.join(objects)})")
    lines.append("  (:init")
    lines += [f"    {atom}" for atom in init]
    lines.append("  )")
    lines.append("  (:goal (and")
    lines += [f"    {atom}" for atom in goal]
    if metric is None:
        lines.append("  )))")
    else:
        lines += ["  ))", f"  (:metric {metric}))"]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------- blocks


def _towers(blocks: list[str], rng: random.Random) -> list[list[str]]:
    """A random arrangement of ``blocks`` into towers, each listed bottom first."""
    order = blocks[:]
    rng.shuffle(order)
    towers: list[list[str]] = []
    for block in order:
        if towers and rng.random() < 0.6:
            rng.choice(towers).append(block)
        else:
            towers.append([block])
    return towers


def blocks_problem(n: int, seed: int) -> GeneratedProblem:
    """``n`` blocks in random towers; the goal is another random set of towers (``on`` only)."""
    rng = random.Random(f"blocks-{n}-{seed}")
    blocks = [f"b{i}" for i in range(1, n + 1)]
    start = _towers(blocks, rng)
    init = ["(hand-empty)"]
    for tower in start:
        init.append(f"(on-table {tower[0]})")
        init += [f"(on {top} {below})" for below, top in zip(tower, tower[1:], strict=False)]
        init.append(f"(free {tower[-1]})")
    while True:
        goal = sorted(
            f"(on {top} {below})"
            for tower in _towers(blocks, rng)
            for below, top in zip(tower, tower[1:], strict=False)
        )
        if goal and not set(goal) <= set(init):
            break
    name = f"blocks-{n}-{seed}"
    return GeneratedProblem("blocks", name, _problem(name, "tower", blocks, init, goal))


# ------------------------------------------------------------------------------- porter


def porter_problem(rooms: int, parcels: int, seed: int) -> GeneratedProblem:
    """Parcels lying in random rooms, two hands; the goal puts them in other rooms."""
    rng = random.Random(f"porter-{rooms}-{parcels}-{seed}")
    room_names = [f"room{chr(ord('a') + i)}" for i in range(rooms)]
    parcel_names = [f"parcel{i}" for i in range(1, parcels + 1)]
    hands = ["left", "right"]
    init = [f"(room {r})" for r in room_names]
    init += [f"(parcel {p})" for p in parcel_names]
    init += [f"(hand {h})" for h in hands] + [f"(empty {h})" for h in hands]
    init.append(f"(robot-in {room_names[0]})")
    goal = []
    for parcel in parcel_names:
        here = rng.choice(room_names)
        there = rng.choice([r for r in room_names if r != here])
        init.append(f"(lies-in {parcel} {here})")
        goal.append(f"(lies-in {parcel} {there})")
    name = f"porter-{rooms}-{parcels}-{seed}"
    return GeneratedProblem(
        "porter", name, _problem(name, "porter", room_names + parcel_names + hands, init, goal)
    )


# --------------------------------------------------------------------------------- lift


def lift_problem(floors: int, people: int, seed: int) -> GeneratedProblem:
    """People waiting on random floors, each wanting another; the goal: all arrived."""
    rng = random.Random(f"lift-{floors}-{people}-{seed}")
    floor_names = [f"f{i}" for i in range(floors)]
    person_names = [f"p{i}" for i in range(1, people + 1)]
    init = [f"(floor {f})" for f in floor_names] + [f"(person {p})" for p in person_names]
    init += [
        f"(above {low} {high})"
        for i, low in enumerate(floor_names)
        for high in floor_names[i + 1 :]
    ]
    for person in person_names:
        start, end = rng.sample(floor_names, 2)
        init += [f"(waits-at {person} {start})", f"(wants {person} {end})"]
    init.append(f"(cabin-at {rng.choice(floor_names)})")
    goal = [f"(arrived {p})" for p in person_names]
    name = f"lift-{floors}-{people}-{seed}"
    return GeneratedProblem(
        "lift", name, _problem(name, "lift", person_names + floor_names, init, goal)
    )


# ---------------------------------------------------------------------------- transport


def transport_problem(places: int, cargo: int, seed: int) -> GeneratedProblem:
    """A connected road network of plain places and depots (the constant ``hub`` among
    them), two trucks and a cart (a vehicle that cannot drive) parked at the hub; the
    goal stores each cargo at a depot it does not start at."""
    rng = random.Random(f"transport-{places}-{cargo}-{seed}")
    plain = [f"town{i}" for i in range(1, places + 1)]
    depots = ["depot1", "depot2"]
    nodes = ["hub"] + depots + plain
    order = nodes[:]
    rng.shuffle(order)
    roads = set()
    for i in range(1, len(order)):  # a random spanning tree keeps every place reachable
        roads.add(frozenset((order[i], rng.choice(order[:i]))))
    for _ in range(places // 2):
        a, b = rng.sample(nodes, 2)
        roads.add(frozenset((a, b)))
    init = [f"(road {a} {b})" for pair in sorted(map(sorted, roads)) for a, b in
            (pair, pair[::-1])]
    trucks = ["truck1", "truck2"]
    init += [f"(parked {t} {rng.choice(nodes)})" for t in trucks]
    init.append("(parked cart hub)")
    goal = []
    cargo_names = [f"crate{i}" for i in range(1, cargo + 1)]
    for crate in cargo_names:
        start = rng.choice(nodes)
        init.append(f"(stored {crate} {start})")
        goal.append(f"(stored {crate} {rng.choice([d for d in ['hub'] + depots if d != start])})")
    objects = [f"{' '.join(plain)} - place", f"{' '.join(depots)} - depot",
               f"{' '.join(trucks)} - truck", "cart - vehicle",
               f"{' '.join(cargo_names)} - cargo"]
    name = f"transport-{places}-{cargo}-{seed}"
    return GeneratedProblem("transport", name, _problem(name, "transport", objects, init, goal))


# --------------------------------------------------------------------------------- doors


def doors_problem(cells: int, locks: int, seed: int) -> GeneratedProblem:
    """A corridor of ``cells`` with ``locks`` of its passages doors, each door's key lying
    somewhere before it; the goal is the far end, behind every door."""
    rng = random.Random(f"doors-{cells}-{locks}-{seed}")
    names = [f"cell{i}" for i in range(cells)]
    keys = [f"key{i}" for i in range(1, locks + 1)]
    doors = sorted(rng.sample(range(cells - 1), locks))
    init = ["(at cell0)"]
    for i in range(cells - 1):
        a, b = names[i], names[i + 1]
        if i in doors:
            key = keys[doors.index(i)]
            init += [f"(door {a} {b} {key})", f"(door {b} {a} {key})"]
        else:
            init += [f"(link {a} {b})", f"(link {b} {a})"]
    for key, position in zip(keys, doors, strict=True):
        init += [f"(locked {key})", f"(key-at {key} {names[rng.randint(0, position)]})"]
    objects = [f"{' '.join(names)} - cell", f"{' '.join(keys)} - key"]
    name = f"doors-{cells}-{locks}-{seed}"
    return GeneratedProblem("doors", name,
                            _problem(name, "doors", objects, init, [f"(at {names[-1]})"]))


# ---------------------------------------------------------------------------- briefcase


def briefcase_problem(places: int, items: int, keys: int, seed: int) -> GeneratedProblem:
    """``places`` places on a 4x4 grid (``home``, a constant of the domain, among them) at
    Manhattan distances, which keep the triangle inequality as road maps do; ``items``
    items and ``keys`` keys lying about, some already packed; the briefcase somewhere,
    perhaps locked. The goal takes every item to another place, and may ask for the
    briefcase locked, or back home.

    Always solvable: the briefcase travels locked or not and unlocks at home, so it can
    fetch each item and leave it at its place; to finish locked it drops the keys first.
    """
    rng = random.Random(f"briefcase-{places}-{items}-{keys}-{seed}")
    names = ["home"] + [f"place{i}" for i in range(1, places)]
    cells = dict(zip(names, rng.sample([(x, y) for x in range(4) for y in range(4)], places),
                     strict=True))
    here = rng.choice(names)
    init = [f"(at briefcase {here})"]
    item_names = [f"item{i}" for i in range(1, items + 1)]
    key_names = [f"key{i}" for i in range(1, keys + 1)]
    start = {}
    for thing in item_names + key_names:
        start[thing] = rng.choice(names)
        init.append(f"(at {thing} {start[thing]})")
        if start[thing] == here and rng.random() < 0.5:
            init.append(f"(in {thing})")
    key_inside = any(f"(in {k})" in init for k in key_names)
    if not key_inside and rng.random() < 0.5:  # as `lock` leaves it: no key locked in
        init.append("(locked)")
    init += [  # every ordered pair, a place to itself too: UP flags a numeric fluent left
        # undefined (UNDEFINED_INITIAL_NUMERIC), and none of its planners or compilers take it
        f"(= (distance {a} {b}) {abs(xa - xb) + abs(ya - yb)})"
        for a, (xa, ya) in cells.items()
        for b, (xb, yb) in cells.items()
    ]
    init.append("(= (total-cost) 0)")
    goal = [f"(at {item} {rng.choice([p for p in names if p != start[item]])})"
            for item in item_names]
    if rng.random() < 0.5:
        goal.append("(locked)")
    if here != "home" and rng.random() < 0.4:
        goal.append("(at briefcase home)")
    objects = [f"{' '.join(names[1:])} - place", f"{' '.join(item_names)} - item",
               f"{' '.join(key_names)} - key"]
    name = f"briefcase-{places}-{items}-{keys}-{seed}"
    return GeneratedProblem("briefcase", name, _problem(name, "briefcase", objects, init, goal,
                                                        metric="minimize (total-cost)"))


# -------------------------------------------------------------------------------- suites

#: Six problems per domain, smallest first: (generator, size arguments).
SUITES: dict[str, list[tuple[Callable[..., GeneratedProblem], tuple[int, ...]]]] = {
    "blocks": [(blocks_problem, (n,)) for n in (3, 4, 4, 5, 5, 6)],
    "porter": [(porter_problem, size) for size in ((2, 2), (2, 3), (3, 3), (3, 4), (4, 4),
                                                     (4, 5))],
    "lift": [(lift_problem, size) for size in ((3, 1), (3, 2), (4, 2), (4, 3), (5, 3), (6, 4))],
    "transport": [(transport_problem, size) for size in ((2, 1), (3, 1), (3, 2), (4, 2),
                                                           (5, 3), (6, 3))],
    "doors": [(doors_problem, size) for size in ((3, 1), (4, 1), (4, 2), (5, 2), (6, 2),
                                                   (7, 3))],
}


#: The same for ``FEATURE_DOMAINS``, kept apart from ``SUITES`` (see the module doc).
FEATURE_SUITES: dict[str, list[tuple[Callable[..., GeneratedProblem], tuple[int, ...]]]] = {
    "briefcase": [(briefcase_problem, size) for size in ((3, 1, 1), (3, 2, 1), (4, 2, 1),
                                                         (4, 2, 2), (5, 2, 2), (5, 3, 2))],
}


def suite(domain: str, seed: int = 0) -> list[GeneratedProblem]:
    """The six problems of ``domain`` (any of ``ALL_DOMAINS``) for ``seed``, smallest
    first; each problem has a seed of its own (two of one size still differ)."""
    domain_file(domain)  # names the known domains if ``domain`` is not one
    sizes = SUITES[domain] if domain in SUITES else FEATURE_SUITES[domain]
    return [make(*size, 1000 * seed + i) for i, (make, size) in enumerate(sizes)]


class ProblemFiles:
    """Every suite (of ``ALL_DOMAINS``) written once as files under ``folder`` and read
    with our reader.

    Files rather than strings because the reader under test (``read_pddl_problem``)
    takes paths, as a user's does; reading is cached since UP's parser is slow.
    """

    def __init__(self, folder: Path, seed: int = 0) -> None:
        self.folder = folder
        self._paths: dict[str, list[Path]] = {}
        for domain in ALL_DOMAINS:
            sub = folder / domain
            sub.mkdir(parents=True, exist_ok=True)
            paths = []
            for problem in suite(domain, seed):
                path = sub / f"{problem.name}.pddl"
                path.write_text(problem.text, encoding="utf-8")
                paths.append(path)
            self._paths[domain] = paths

    def paths(self, domain: str) -> list[Path]:
        """Problem files of ``domain``, smallest first."""
        return list(self._paths[domain])

    def read(self, domain: str, index: int = 0) -> Problem:
        """Problem ``index`` of ``domain`` as unified-planning reads it with our reader."""
        return _read(domain_file(domain), self._paths[domain][index])


@cache
def _read(domain: Path, problem: Path) -> Problem:
    return read_pddl_problem(domain, problem)
