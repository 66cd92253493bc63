"""Room layouts: which rooms are walled off, which doors are locked, where keys lie.

A layout is pure data (frozen, hashable) so that a world, its env, a rendering and
a saved experiment can all refer to the same map without copying it. Geometry that
follows from the numbers (cell coordinates of rooms and doors) lives here too, so
that the env, the controllers and the renderer cannot disagree about it.

Rooms are named ``r1..rN`` row-major from the top-left. The cell grid puts one
wall line between neighbouring rooms and around the border; a room of size ``s``
occupies ``s x s`` interior cells and a door is the single wall cell in the middle
of a shared wall.
"""

from __future__ import annotations

import functools
from collections import deque
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, replace
from random import Random
from typing import Any

from ltl2pddl.errors import EngineError, InputError, UnknownName

Cell = tuple[int, int]
"""A (row, col) position in the global cell grid."""

Pair = frozenset[str]
"""An unordered pair of neighbouring rooms: a shared wall, with or without a door."""

COLORS: tuple[str, ...] = ("red", "blue", "green", "yellow", "purple", "orange")
"""Lock/key colours in the order random layouts hand them out."""


def room_name(index: int) -> str:
    """The name of the ``index``-th room (0-based, row-major)."""
    return f"r{index + 1}"


def _color_rank(color: str) -> tuple[int, str]:
    """Order colours as in ``COLORS`` (then alphabetically) so output is stable."""
    return (COLORS.index(color) if color in COLORS else len(COLORS), color)


@dataclass(frozen=True)
class RoomLayout:
    """A rows x cols grid of square rooms with walls, coloured locks and keys.

    ``walls`` and ``locks`` may be given as any iterable of pairs / mapping; they are
    normalised in ``__post_init__`` (``walls`` to a frozenset of frozenset pairs,
    ``locks`` to a sorted tuple of ``(room, room, colour)`` triples) so that two equal
    layouts compare and hash equal however they were written down.
    ``keys`` are ``(colour, room, (dr, dc))`` with the offset inside the room; their
    order fixes the order of the key bits in the env's observation.
    """

    rows: int = 4
    cols: int = 4
    room_size: int = 5
    walls: frozenset[Pair] = frozenset()
    locks: tuple[tuple[str, str, str], ...] = ()
    keys: tuple[tuple[str, str, Cell], ...] = ()
    start: str | None = None
    name: str = "custom"

    # ------------------------------------------------------------------ validation

    def __post_init__(self) -> None:
        if not (isinstance(self.rows, int) and isinstance(self.cols, int)):
            raise TypeError("rows and cols must be integers")
        if self.rows < 1 or self.cols < 1:
            raise InputError(f"a layout needs at least one room, got {self.rows}x{self.cols}")
        if not isinstance(self.room_size, int) or self.room_size < 3:
            raise InputError(
                f"room_size must be an integer >= 3 (a centre cell plus room around it), "
                f"got {self.room_size!r}"
            )
        walls = frozenset(self._check_pair(p, "wall") for p in self.walls)
        object.__setattr__(self, "walls", walls)
        object.__setattr__(self, "locks", self._normalise_locks(self.locks, walls))
        object.__setattr__(self, "keys", self._normalise_keys(self.keys))
        if self.start is not None and self.start not in self.room_names:
            raise InputError(f"start room {self.start!r} is not a room of {self._size_text}")

    @property
    def _size_text(self) -> str:
        return f"the {self.rows}x{self.cols} layout (rooms r1..r{self.rows * self.cols})"

    def _check_pair(self, pair: Iterable[str], what: str) -> Pair:
        rooms = tuple(pair)
        unknown = [r for r in rooms if r not in self.room_names]
        if unknown:
            raise InputError(
                f"{what} {rooms!r} names unknown room(s) {unknown} of {self._size_text}"
            )
        if len(set(rooms)) != 2:
            raise InputError(f"{what} {rooms!r} must name exactly two different rooms")
        a, b = rooms
        if b not in self.grid_neighbours(a):
            raise InputError(f"{what} {a}-{b} joins rooms that are not grid neighbours")
        return frozenset(rooms)

    def _normalise_locks(
        self, locks: Any, walls: frozenset[Pair]
    ) -> tuple[tuple[str, str, str], ...]:
        items: Iterable[tuple[Iterable[str], str]]
        if isinstance(locks, Mapping):
            items = locks.items()
        else:
            items = []
            for entry in locks:
                entry = tuple(entry)
                if len(entry) != 3:
                    raise InputError(f"lock {entry!r} must be a (room, room, colour) triple")
                items.append(((entry[0], entry[1]), entry[2]))
        seen: dict[Pair, str] = {}
        for pair, color in items:
            p = self._check_pair(pair, "lock")
            if not isinstance(color, str) or not color:
                raise InputError(f"lock {sorted(p)} needs a colour name, got {color!r}")
            if p in walls:
                raise InputError(
                    f"{'-'.join(self._ordered(p))} is a wall and cannot also be locked"
                )
            if p in seen:
                raise InputError(f"door {'-'.join(self._ordered(p))} is locked twice")
            seen[p] = color
        triples = [(*self._ordered(p), c) for p, c in seen.items()]
        return tuple(sorted(triples, key=lambda t: (self.room_index(t[0]), self.room_index(t[1]))))

    def _normalise_keys(self, keys: Any) -> tuple[tuple[str, str, Cell], ...]:
        lock_colors = {c for _, _, c in self.locks}
        out: list[tuple[str, str, Cell]] = []
        colors: set[str] = set()
        cells: set[Cell] = set()
        for entry in keys:
            color, room, offset = self._check_key(entry, lock_colors, colors)
            cell = self.room_cell(room, offset)
            if cell in cells:
                raise InputError(f"{color} key shares its cell with another key")
            colors.add(color)
            cells.add(cell)
            out.append((color, room, offset))
        missing = lock_colors - colors
        if missing:
            raise InputError(f"lock colour(s) {sorted(missing, key=_color_rank)} have no key")
        return tuple(out)

    def _check_key(
        self, entry: Iterable[Any], lock_colors: set[str], taken: set[str]
    ) -> tuple[str, str, Cell]:
        """One key entry as ``(colour, room, (dr, dc))``; ``taken`` are colours already keyed."""
        fields = tuple(entry)
        if len(fields) != 3:
            raise InputError(f"key {fields!r} must be a (colour, room, (dr, dc)) triple")
        color, room, offset = fields[0], fields[1], tuple(fields[2])
        if color not in lock_colors:
            raise InputError(
                f"key {color!r} has no lock of that colour (locks: {sorted(lock_colors)})"
            )
        if color in taken:
            raise InputError(f"there are two {color} keys; each colour has exactly one key")
        if room not in self.room_names:
            raise InputError(f"{color} key lies in unknown room {room!r} of {self._size_text}")
        return (color, room, self._check_key_offset(color, room, offset))

    def _check_key_offset(self, color: str, room: str, offset: tuple[Any, ...]) -> Cell:
        """A key's place inside its room: on the floor, off the start cell and doorsteps."""
        if len(offset) != 2 or not all(
            isinstance(v, int) and 0 <= v < self.room_size for v in offset
        ):
            raise InputError(
                f"{color} key offset {offset!r} must be (dr, dc) with 0 <= dr, dc < "
                f"{self.room_size}"
            )
        centre = self.room_size // 2
        if offset == (centre, centre):
            # The agent starts on the centre cell; a key there would be "collected"
            # before the first action, which no symbolic rule could explain.
            raise InputError(
                f"{color} key may not lie on the centre cell of {room} (start cell)"
            )
        if offset in self.doorstep_offsets():
            # FromTo(X,Y) ends one step inside Y, on a doorstep; a key there would be
            # collected on *entering* Y, an effect the paper's rules do not have.
            raise InputError(
                f"{color} key may not lie on a doorstep cell of {room} "
                f"(the middle cell of a room edge), got {offset}"
            )
        return (offset[0], offset[1])

    # ------------------------------------------------------------------ rooms

    @property
    def n_rooms(self) -> int:
        return self.rows * self.cols

    @functools.cached_property
    def room_names(self) -> tuple[str, ...]:
        """Computed once per layout (a layout is immutable): the labels of every state
        and every move of a controller ask for them."""
        return tuple(room_name(i) for i in range(self.rows * self.cols))

    @functools.cached_property
    def _room_indices(self) -> dict[str, int]:
        return {room: i for i, room in enumerate(self.room_names)}

    def room_index(self, room: str) -> int:
        index = self._room_indices.get(room)
        if index is None:
            raise UnknownName(f"unknown room {room!r}; {self._size_text}")
        return index

    def room_position(self, room: str) -> tuple[int, int]:
        """(row, col) of a room in the room grid."""
        return divmod(self.room_index(room), self.cols)

    def room_at(self, row: int, col: int) -> str:
        return room_name(row * self.cols + col)

    def grid_neighbours(self, room: str) -> tuple[str, ...]:
        """Rooms sharing a wall with ``room`` (door or not), in up/down/left/right order."""
        i, j = self.room_position(room)
        out = []
        for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            ni, nj = i + di, j + dj
            if 0 <= ni < self.rows and 0 <= nj < self.cols:
                out.append(self.room_at(ni, nj))
        return tuple(out)

    def adjacent_pairs(self) -> tuple[Pair, ...]:
        """Every unordered pair of grid-neighbouring rooms, in a stable order."""
        out: list[Pair] = []
        for room in self.room_names:
            for other in self.grid_neighbours(room):
                if self.room_index(other) > self.room_index(room):
                    out.append(frozenset((room, other)))
        return tuple(out)

    def _ordered(self, pair: Pair) -> tuple[str, str]:
        a, b = sorted(pair, key=self.room_index)
        return a, b

    def ordered(self, pair: Pair) -> tuple[str, str]:
        """The two rooms of a pair, lower room number first."""
        return self._ordered(pair)

    # ------------------------------------------------------------------ doors/locks/keys

    @property
    def lock_map(self) -> dict[Pair, str]:
        return {frozenset((a, b)): c for a, b, c in self.locks}

    @property
    def doors(self) -> tuple[Pair, ...]:
        """Neighbouring pairs with a door (locked or not), i.e. not walled."""
        return tuple(p for p in self.adjacent_pairs() if p not in self.walls)

    @property
    def colors(self) -> tuple[str, ...]:
        """The colours used by this layout's locks, in ``COLORS`` order."""
        return tuple(sorted({c for _, _, c in self.locks}, key=_color_rank))

    def key_cell(self, color: str) -> Cell:
        for c, room, offset in self.keys:
            if c == color:
                return self.room_cell(room, offset)
        raise UnknownName(f"no {color} key in layout {self.name!r}")

    # ------------------------------------------------------------------ cell geometry

    def doorstep_offsets(self) -> frozenset[Cell]:
        """Room offsets next to the four possible door cells (where skills arrive)."""
        m, last = self.room_size // 2, self.room_size - 1
        return frozenset({(0, m), (last, m), (m, 0), (m, last)})

    @property
    def height(self) -> int:
        return self.rows * (self.room_size + 1) + 1

    @property
    def width(self) -> int:
        return self.cols * (self.room_size + 1) + 1

    def room_origin(self, room: str) -> Cell:
        """Global cell of the room's top-left interior cell."""
        i, j = self.room_position(room)
        step = self.room_size + 1
        return (i * step + 1, j * step + 1)

    def room_cell(self, room: str, offset: Cell) -> Cell:
        r0, c0 = self.room_origin(room)
        return (r0 + offset[0], c0 + offset[1])

    def centre_cell(self, room: str) -> Cell:
        m = self.room_size // 2
        return self.room_cell(room, (m, m))

    def room_cells(self, room: str) -> Iterator[Cell]:
        r0, c0 = self.room_origin(room)
        for dr in range(self.room_size):
            for dc in range(self.room_size):
                yield (r0 + dr, c0 + dc)

    def room_of_cell(self, cell: Cell) -> str | None:
        """The room whose interior holds ``cell``; None on walls and door cells."""
        r, c = cell
        step = self.room_size + 1
        if not (0 <= r < self.height and 0 <= c < self.width):
            return None
        if r % step == 0 or c % step == 0:
            return None
        return self.room_at(r // step, c // step)

    def door_cell(self, a: str, b: str) -> Cell:
        """The wall cell in the middle of the wall shared by neighbours ``a`` and ``b``."""
        if b not in self.grid_neighbours(a):
            raise InputError(f"{a} and {b} are not grid neighbours")
        (ia, ja), (ib, jb) = self.room_position(a), self.room_position(b)
        step, m = self.room_size + 1, self.room_size // 2
        if ia == ib:
            return (ia * step + 1 + m, max(ja, jb) * step)
        return (max(ia, ib) * step, ja * step + 1 + m)

    def door_cells(self) -> dict[Cell, Pair]:
        """Door cell -> the pair of rooms it joins (walls have none)."""
        return {self.door_cell(*self._ordered(p)): p for p in self.doors}

    # ------------------------------------------------------------------ guarantees

    def _rooms_reachable(self, start: str, open_colors: frozenset[str]) -> set[str]:
        """Rooms reachable from ``start`` through unlocked doors and locks of ``open_colors``."""
        locks = self.lock_map
        seen = {start}
        frontier = deque([start])
        while frontier:
            room = frontier.popleft()
            for other in self.grid_neighbours(room):
                pair = frozenset((room, other))
                if other in seen or pair in self.walls:
                    continue
                if pair in locks and locks[pair] not in open_colors:
                    continue
                seen.add(other)
                frontier.append(other)
        return seen

    def obtainable_keys(self, start: str) -> frozenset[str]:
        """Key colours an agent starting in ``start`` can eventually collect.

        A fixpoint: walk everywhere the held keys allow, pick up the keys lying
        there, repeat. A key behind its own lock is never obtained; a key behind
        another lock is, once that lock's key is.
        """
        held: frozenset[str] = frozenset()
        while True:
            reach = self._rooms_reachable(start, held)
            new = held | {c for c, room, _ in self.keys if room in reach}
            if new == held:
                return held
            held = new

    def guarantee_problems(self) -> list[str]:
        """Why this layout breaks the Room domain's guarantees (empty if it does not).

        The guarantees make every lock openable and every room reachable from every
        possible start room, so that random exploration can see every effect and any
        reachability instruction is satisfiable.
        """
        problems: list[str] = []
        locked_rooms = {r for a, b, _ in self.locks for r in (a, b)}
        for color, room, _ in self.keys:
            if room in locked_rooms:
                problems.append(f"the {color} key lies in {room}, which has a locked door")
        everything = frozenset(self.colors)
        first = self.room_names[0]
        unreachable = set(self.room_names) - self._rooms_reachable(first, everything)
        if unreachable:
            problems.append(
                f"rooms {sorted(unreachable, key=self.room_index)} are walled off even with "
                "all locks open"
            )
        starts = (self.start,) if self.start is not None else self.room_names
        for start in starts:
            missing = everything - self.obtainable_keys(start)
            if missing:
                problems.append(
                    f"starting in {start}, key(s) {sorted(missing, key=_color_rank)} "
                    "cannot be reached"
                )
        return problems

    # ------------------------------------------------------------------ constructors

    @classmethod
    def default(cls) -> RoomLayout:
        """The hand-designed 4x4 map.

        The middle wall (between columns 2 and 3) is closed except for two locked
        doors: red r6-r7 and blue r10-r11. The red key lies on the left (r14), the
        blue key on the right (r12), so from either half exactly one key is reachable
        before crossing over: the locks matter, and every start room can open both.
        Two more walls inside the halves (r5-r9, r11-r12) make routes non-trivial.
        Each key room has a wall, so that the data shows a key being picked up only
        on the way through an open door (the rule needs ``Connect(X,Y)``; with no
        wall in the key rooms nothing in the data could say so).

            r1 ---- r2  ##  r3 ---- r4
            |       |       |       |
            r5 ---- r6 -red- r7 --- r8
            ##      |       |       |
            r9 ---- r10 -blue- r11 ## r12 (blue key)
            |       |       |       |
            r13 --- r14 ##  r15 --- r16
                 (red key)

        ``----``/``|`` are open doors, ``##`` walls, ``-red-`` a locked door.
        """
        return cls(
            rows=4,
            cols=4,
            room_size=5,
            walls=frozenset(
                frozenset(p) for p in (("r2", "r3"), ("r14", "r15"), ("r5", "r9"), ("r11", "r12"))
            ),
            locks=(("r6", "r7", "red"), ("r10", "r11", "blue")),
            keys=(("red", "r14", (3, 1)), ("blue", "r12", (1, 3))),
            start=None,
            name="default",
        )

    @classmethod
    def counterexample(cls) -> RoomLayout:
        """The paper's counter-example: the instruction never mentions the key it needs.

        Rooms r1 and r4 are joined only through a red lock, and the red key lies in
        r8. ``F(Visited(r3) & F(Visited(r2) & F(Visited(r1) & F Visited(r4))))`` can
        only be satisfied by fetching the key first, which a planner over the learned
        model finds on its own. The agent starts in r6.

            r1 ---- r2 ---- r3
           red      |       |
            r4  ##  r5 ---- r6 (start)
            ##      |       |
            r7 ---- r8 ---- r9
                 (red key)
        """
        return cls(
            rows=3,
            cols=3,
            room_size=5,
            walls=frozenset(frozenset(p) for p in (("r4", "r5"), ("r4", "r7"))),
            locks=(("r1", "r4", "red"),),
            keys=(("red", "r8", (3, 1)),),
            start="r6",
            name="counterexample",
        )

    @classmethod
    def named(cls, name: str) -> RoomLayout:
        """A layout by name, for command lines and config files."""
        factories = {"default": cls.default, "counterexample": cls.counterexample}
        try:
            return factories[name]()
        except KeyError:
            raise UnknownName(
                f"unknown room layout {name!r}; known layouts: {sorted(factories)}"
            ) from None

    @classmethod
    def random(
        cls,
        rows: int = 4,
        cols: int = 4,
        n_locks: int = 2,
        seed: int | None = None,
        n_walls: int | None = None,
        room_size: int = 5,
        max_tries: int = 10_000,
    ) -> RoomLayout:
        """A seeded random layout satisfying ``guarantee_problems() == []``.

        Candidates are drawn (walls, then locks on remaining doors, then keys in rooms
        without a locked door) and rejected until one passes the search, because
        constructing valid layouts directly is much harder than checking them.
        ``n_walls`` defaults to about a sixth of the neighbouring pairs (4 on 4x4).
        """
        if n_locks < 0 or n_locks > len(COLORS):
            raise InputError(f"n_locks must lie in [0, {len(COLORS)}], got {n_locks}")
        probe = cls(rows=rows, cols=cols, room_size=room_size)
        n_walls = probe._checked_wall_count(n_walls)
        if 2 * n_locks > probe.n_rooms - 1 and n_locks > 0:
            raise InputError(f"{n_locks} locks do not fit a {rows}x{cols} grid with keys")
        rng = Random(seed)
        offsets = probe._key_offsets()
        label = f"random-{rows}x{cols}-l{n_locks}-w{n_walls}-s{seed}"
        for _ in range(max_tries):
            layout = probe._random_candidate(rng, n_walls, n_locks, offsets, label)
            if layout is not None and not layout.guarantee_problems():
                return layout
        raise EngineError(f"no valid {label} layout found in {max_tries} tries")

    def _checked_wall_count(self, n_walls: int | None) -> int:
        """``n_walls`` (or its default) if that many walls can leave this grid connected."""
        pairs = self.adjacent_pairs()
        spare = len(pairs) - (self.n_rooms - 1)  # walls beyond these disconnect the grid
        if n_walls is None:
            n_walls = min(spare, round(len(pairs) / 6))
        if n_walls < 0 or n_walls > spare:
            raise InputError(
                f"n_walls must lie in [0, {spare}] for a {self.rows}x{self.cols} grid, "
                f"got {n_walls}"
            )
        return n_walls

    def _key_offsets(self) -> list[Cell]:
        """Room offsets where a random key may lie: neither the start cell nor a doorstep."""
        centre = self.room_size // 2
        return [
            (dr, dc)
            for dr in range(self.room_size)
            for dc in range(self.room_size)
            if (dr, dc) != (centre, centre) and (dr, dc) not in self.doorstep_offsets()
        ]

    def _random_candidate(
        self,
        rng: Random,
        n_walls: int,
        n_locks: int,
        offsets: list[Cell],
        label: str,
    ) -> RoomLayout | None:
        """One draw of walls, locks and keys on this grid; None if it is not a layout."""
        pairs = list(self.adjacent_pairs())
        shuffled = rng.sample(pairs, len(pairs))
        walls = frozenset(shuffled[:n_walls])
        doors = shuffled[n_walls:]
        if len(doors) < n_locks:
            return None
        locked = doors[:n_locks]
        locks = tuple((*self.ordered(p), COLORS[k]) for k, p in enumerate(locked))
        locked_rooms = {r for p in locked for r in p}
        free = [r for r in self.room_names if r not in locked_rooms]
        if len(free) < 1 and n_locks:
            return None
        keys = tuple((COLORS[k], rng.choice(free), rng.choice(offsets)) for k in range(n_locks))
        try:
            return replace(self, walls=walls, locks=locks, keys=keys, start=None, name=label)
        except InputError:  # e.g. two keys drawn onto one cell
            return None
