"""Pictures of Room states: a text map for terminals and logs, a PNG for reports.

Both draw the same things from a ``RoomSnapshot`` (walls, doors, locks in their
colour, lying keys, room names, the agent, and optionally a route), so a route
printed in a log and one in a figure can be compared cell by cell. Only the layout
and the snapshot are imported: the env and the world call this module, so it must
not import them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from PIL import Image, ImageDraw, ImageFont

from skills.room.layout import Cell, Pair, RoomLayout
from skills.room.snapshot import RoomSnapshot, RoomView, RoutedRoomView

StateLike = RoomSnapshot | RoomView
"""What a picture is drawn from: a snapshot, or an env or world showing one."""

COLOR_RGB: dict[str, tuple[int, int, int]] = {
    "red": (214, 48, 49),
    "blue": (31, 111, 199),
    "green": (46, 160, 67),
    "yellow": (230, 180, 0),
    "purple": (142, 84, 196),
    "orange": (240, 128, 24),
}
_FALLBACK_RGB = (120, 120, 120)

_WALL = (52, 60, 76)
_FLOOR = (247, 245, 240)
_VISITED = (228, 237, 247)
_GRIDLINE = (232, 228, 220)
_LABEL = (128, 134, 146)
_INK = (24, 30, 42)
_BACKGROUND = (255, 255, 255)


def _rgb(color: str) -> tuple[int, int, int]:
    return COLOR_RGB.get(color, _FALLBACK_RGB)


def _darker(rgb: tuple[int, int, int], f: float = 0.65) -> tuple[int, int, int]:
    r, g, b = rgb
    return (int(r * f), int(g * f), int(b * f))


def _snapshot(state: StateLike | None) -> RoomSnapshot | None:
    if state is None or isinstance(state, RoomSnapshot):
        return state
    return state.get_snapshot()


def _label_cell(layout: RoomLayout, room: str) -> Cell:
    """Where to write a room's name: the top-left, unless a key lies there.

    Keys are never on doorsteps or the centre, so some pair of cells along the top
    or bottom edge is always free for a name two cells wide.
    """
    keys = {offset for _, r, offset in layout.keys if r == room}
    n = layout.room_size
    for dr in (0, n - 1):
        for dc in range(n - 1):
            if (dr, dc) not in keys and (dr, dc + 1) not in keys:
                return layout.room_cell(room, (dr, dc))
    return layout.room_origin(room)


# ---------------------------------------------------------------------- text


def render_ascii(
    layout: RoomLayout,
    state: StateLike | None = None,
    route: Sequence[Cell] | None = None,
    legend: bool = True,
) -> str:
    """A text map, two characters per cell so rooms look square in a terminal.

    ``##`` wall, blank floor or open door, ``RR`` a locked red door, ``kr`` the red
    key, ``@@`` the agent, ``..`` the route and ``SS`` its start. Without ``state``
    only the layout is drawn (all locks shut, all keys lying, no agent).
    """
    snap = _snapshot(state)
    lines = ["".join(row).rstrip() for row in _ascii_grid(layout, snap, route)]
    if legend:
        lines += _ascii_legend(layout, snap, route)
    return "\n".join(lines)


def _ascii_floor(layout: RoomLayout, opened: frozenset[Pair]) -> list[list[str]]:
    """Walls everywhere, then room floors and doors carved out; shut locks keep a colour."""
    grid = [["##"] * layout.width for _ in range(layout.height)]
    for room in layout.room_names:
        for r, c in layout.room_cells(room):
            grid[r][c] = "  "
    locks = layout.lock_map
    for (r, c), pair in layout.door_cells().items():
        color = locks.get(pair)
        grid[r][c] = color[0].upper() * 2 if color and pair not in opened else "  "
    return grid


def _ascii_grid(
    layout: RoomLayout, snap: RoomSnapshot | None, route: Sequence[Cell] | None
) -> list[list[str]]:
    """The map's cells, drawn bottom layer first so later marks win a shared cell."""
    grid = _ascii_floor(layout, snap.opened if snap else frozenset())
    if route:
        for r, c in route:
            grid[r][c] = ".."
    for room in layout.room_names:  # names over the route: a map must stay readable
        r, c = _label_cell(layout, room)
        text = room.ljust(4)
        grid[r][c], grid[r][c + 1] = text[:2], text[2:4]
    if route:
        sr, sc = route[0]
        grid[sr][sc] = "SS"
    held = snap.held if snap else frozenset()
    for color, room, offset in layout.keys:
        if color not in held:
            r, c = layout.room_cell(room, offset)
            grid[r][c] = "k" + color[0].lower()
    if snap is not None:
        grid[snap.pos[0]][snap.pos[1]] = "@@"
    return grid


def _ascii_legend(
    layout: RoomLayout, snap: RoomSnapshot | None, route: Sequence[Cell] | None
) -> list[str]:
    """The symbols used, wrapped to the map's width, and what the agent holds."""
    parts = ["@@ agent", "## wall"]
    parts += [f"{c[0].upper() * 2} {c} lock" for c in layout.colors]
    parts += [f"k{c[0].lower()} {c} key" for c in layout.colors]
    if route:
        parts += ["SS/.. route"]
    lines = _wrap_entries(parts, max(2 * layout.width, 40))
    if snap is not None:
        keys = ", ".join(sorted(snap.held)) or "none"
        lines.append(f"agent in {snap.room}; keys held: {keys}")
    return lines


def _wrap_entries(parts: Sequence[str], width: int) -> list[str]:
    """Lines of ``parts`` two spaces apart, wrapped between entries, never inside one."""
    lines: list[str] = []
    line = ""
    for part in parts:
        if line and len(line) + 2 + len(part) > width:
            lines.append(line)
            line = ""
        line = f"{line}  {part}" if line else part
    lines.append(line)
    return lines


# ---------------------------------------------------------------------- images


@lru_cache(maxsize=16)
def _font(size: int, bold: bool = True) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    names = ("DejaVuSans-Bold.ttf",) if bold else ("DejaVuSans.ttf",)
    for name in (*names, "DejaVuSans.ttf", "Arial.ttf"):
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    return ImageFont.load_default(size=size)


@dataclass(frozen=True)
class _Canvas:
    """Where a layout's cells fall in a picture drawn ``ss`` times its final size.

    ``cs`` is a cell's side in pixels at that size; a margin of half a cell surrounds
    the map, and the title line above it is one and a half cells high.
    """

    layout: RoomLayout
    cs: int
    ss: int

    @property
    def margin(self) -> int:
        return self.cs // 2

    @property
    def header(self) -> int:
        return int(self.cs * 1.5)

    @property
    def width(self) -> int:
        return self.layout.width * self.cs + 2 * self.margin

    @property
    def height(self) -> int:
        return self.layout.height * self.cs + 2 * self.margin + self.header

    @property
    def title_y(self) -> float:
        """The vertical middle of the title line."""
        return self.header / 2 + self.margin / 2

    def box(self, rc: Cell, inset: float = 0.0) -> tuple[float, float, float, float]:
        x0 = self.margin + rc[1] * self.cs + inset
        y0 = self.header + self.margin + rc[0] * self.cs + inset
        return (x0, y0, x0 + self.cs - 2 * inset, y0 + self.cs - 2 * inset)

    def centre(self, rc: Cell) -> tuple[float, float]:
        x0, y0, _, _ = self.box(rc)
        return (x0 + self.cs / 2, y0 + self.cs / 2)


def render_image(
    obj: RoomView,
    route: Sequence[Cell] | None = None,
    title: str | None = None,
    cell: int = 28,
) -> Image.Image:
    """Draw the current state (and ``route``, by default a world's own route).

    Drawn at twice the size and scaled down, which is PIL's simplest anti-aliasing.
    """
    snap = obj.get_snapshot()
    if route is None and isinstance(obj, RoutedRoomView):
        route = obj.route
    canvas = _Canvas(obj.layout, cs=cell * 2, ss=2)
    img = Image.new("RGB", (canvas.width, canvas.height), _BACKGROUND)
    draw = ImageDraw.Draw(img)
    _draw_rooms(draw, canvas, snap)
    _draw_doors(draw, canvas, snap)
    _draw_lying_keys(draw, canvas, snap)
    if route and len(route) > 0:
        _draw_route(img, [canvas.centre(rc) for rc in route], canvas.cs, canvas.ss)
        draw = ImageDraw.Draw(img)
    _draw_agent(draw, canvas, snap.pos)
    _draw_header(draw, canvas, snap, title)
    size = (canvas.width // canvas.ss, canvas.height // canvas.ss)
    return img.resize(size, Image.Resampling.LANCZOS)


def _draw_rooms(draw: ImageDraw.ImageDraw, canvas: _Canvas, snap: RoomSnapshot) -> None:
    """The whole map dark (walls), then each room's floor, grid lines and name."""
    layout, cs, ss = canvas.layout, canvas.cs, canvas.ss
    draw.rectangle(
        canvas.box((0, 0))[:2] + canvas.box((layout.height - 1, layout.width - 1))[2:],
        fill=_WALL,
    )
    label_font = _font(int(cs * 0.42))
    for room in layout.room_names:
        floor = _VISITED if room in snap.visited else _FLOOR
        (r0, c0), n = layout.room_origin(room), layout.room_size
        x0, y0, _, _ = canvas.box((r0, c0))
        _, _, x1, y1 = canvas.box((r0 + n - 1, c0 + n - 1))
        draw.rectangle((x0, y0, x1, y1), fill=floor)
        for k in range(1, n):
            draw.line((x0 + k * cs, y0, x0 + k * cs, y1), fill=_GRIDLINE, width=ss)
            draw.line((x0, y0 + k * cs, x1, y0 + k * cs), fill=_GRIDLINE, width=ss)
        if room == snap.room:
            draw.rectangle((x0, y0, x1, y1), outline=_INK, width=2 * ss)
        lx, ly, _, _ = canvas.box(_label_cell(layout, room))
        draw.text((lx + cs * 0.18, ly + cs * 0.1), room, fill=_LABEL, font=label_font)


def _draw_doors(draw: ImageDraw.ImageDraw, canvas: _Canvas, snap: RoomSnapshot) -> None:
    """Door cells carved out of the walls; an opened lock keeps a coloured frame."""
    layout, cs, ss = canvas.layout, canvas.cs, canvas.ss
    locks = layout.lock_map
    for rc, pair in layout.door_cells().items():
        a, b = layout.ordered(pair)
        floor = _VISITED if {a, b} & snap.visited else _FLOOR
        draw.rectangle(canvas.box(rc), fill=floor)
        color = locks.get(pair)
        if color is None:
            continue
        if pair in snap.opened:
            draw.rectangle(canvas.box(rc, cs * 0.08), outline=_rgb(color), width=3 * ss)
        else:
            _draw_lock(draw, canvas, rc, _rgb(color))


def _draw_lock(
    draw: ImageDraw.ImageDraw, canvas: _Canvas, rc: Cell, rgb: tuple[int, int, int]
) -> None:
    """A shut lock: a coloured rounded block with a keyhole."""
    cs = canvas.cs
    draw.rounded_rectangle(
        canvas.box(rc, cs * 0.04),
        radius=cs * 0.14,
        fill=rgb,
        outline=_darker(rgb),
        width=2 * canvas.ss,
    )
    cx, cy = canvas.centre(rc)
    hr = cs * 0.11
    draw.ellipse((cx - hr, cy - hr * 1.6, cx + hr, cy + hr * 0.4), fill=_WALL)
    draw.polygon(
        [
            (cx - hr * 0.55, cy),
            (cx + hr * 0.55, cy),
            (cx + hr * 0.9, cy + hr * 2.2),
            (cx - hr * 0.9, cy + hr * 2.2),
        ],
        fill=_WALL,
    )


def _draw_lying_keys(draw: ImageDraw.ImageDraw, canvas: _Canvas, snap: RoomSnapshot) -> None:
    """Every key not yet held, on its cell."""
    layout = canvas.layout
    for color, room, offset in layout.keys:
        if color not in snap.held:
            at = canvas.centre(layout.room_cell(room, offset))
            _draw_key(draw, at, canvas.cs, _rgb(color), canvas.ss)


def _draw_agent(draw: ImageDraw.ImageDraw, canvas: _Canvas, pos: Cell) -> None:
    """A dark disc with a white rim and a white centre, drawn over the route."""
    ax, ay = canvas.centre(pos)
    ar, rim, white = canvas.cs * 0.34, 2 * canvas.ss, (255, 255, 255)
    draw.ellipse((ax - ar, ay - ar, ax + ar, ay + ar), fill=_INK, outline=white, width=rim)
    draw.ellipse((ax - ar * 0.32, ay - ar * 0.32, ax + ar * 0.32, ay + ar * 0.32), fill=white)


def _draw_header(
    draw: ImageDraw.ImageDraw, canvas: _Canvas, snap: RoomSnapshot, title: str | None
) -> None:
    """The title on the left; on the right one ring per key, filled once it is held."""
    cs, ss, y = canvas.cs, canvas.ss, canvas.title_y
    text = title if title is not None else f"{canvas.layout.name}: agent in {snap.room}"
    draw.text((canvas.margin, y), text, fill=_INK, font=_font(int(cs * 0.55)), anchor="lm")
    x = float(canvas.width - canvas.margin)
    r = cs * 0.22
    for color in reversed([c for c, _, _ in canvas.layout.keys]):
        cx = x - r
        ring = (cx - r, y - r, cx + r, y + r)
        if color in snap.held:
            draw.ellipse(ring, fill=_rgb(color), outline=_darker(_rgb(color)), width=ss)
        else:
            draw.ellipse(ring, outline=_rgb(color), width=ss)
        x = cx - r - cs * 0.15
    small = _font(int(cs * 0.42), bold=False)
    draw.text((x, y), "keys held", fill=_LABEL, font=small, anchor="rm")


def _draw_key(
    draw: ImageDraw.ImageDraw,
    at: tuple[float, float],
    cs: float,
    rgb: tuple[int, int, int],
    ss: int,
) -> None:
    """A coloured dot with a short key bit, readable even at small sizes."""
    cx, cy = at
    r = cs * 0.24
    edge = _darker(rgb)
    draw.rectangle(
        (cx, cy - cs * 0.06, cx + cs * 0.38, cy + cs * 0.06), fill=rgb, outline=edge, width=ss
    )
    draw.rectangle(
        (cx + cs * 0.24, cy, cx + cs * 0.32, cy + cs * 0.18), fill=rgb, outline=edge, width=ss
    )
    draw.ellipse(
        (cx - r - cs * 0.08, cy - r, cx + r - cs * 0.08, cy + r), fill=rgb, outline=edge, width=ss
    )
    hr = r * 0.35
    draw.ellipse((cx - cs * 0.08 - hr, cy - hr, cx - cs * 0.08 + hr, cy + hr), fill=(255, 255, 255))


def _draw_route(img: Image.Image, points: list[tuple[float, float]], cs: float, ss: int) -> None:
    """A translucent polyline with rounded joints, an open start ring and an arrowhead."""
    overlay = Image.new("RGBA", img.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(overlay)
    ink = (*_INK, 150)
    w = max(ss, int(cs * 0.16))
    # collapse repeats so joints are not drawn many times on top of each other
    pts = [p for i, p in enumerate(points) if i == 0 or p != points[i - 1]]
    if len(pts) > 1:
        draw.line(pts, fill=ink, width=w, joint="curve")
        for x, y in pts[1:-1]:
            draw.ellipse((x - w / 2, y - w / 2, x + w / 2, y + w / 2), fill=ink)
        (x0, y0), (x1, y1) = pts[-2], pts[-1]
        ang = math.atan2(y1 - y0, x1 - x0)
        tip = (x1 - math.cos(ang) * cs * 0.36, y1 - math.sin(ang) * cs * 0.36)
        size = cs * 0.3
        left = (tip[0] - size * math.cos(ang - 0.5), tip[1] - size * math.sin(ang - 0.5))
        right = (tip[0] - size * math.cos(ang + 0.5), tip[1] - size * math.sin(ang + 0.5))
        draw.polygon([tip, left, right], fill=(*_INK, 220))
    img.paste(Image.alpha_composite(img.convert("RGBA"), overlay).convert("RGB"))
    draw2 = ImageDraw.Draw(img)
    sx, sy = pts[0]
    r = cs * 0.22
    draw2.ellipse(
        (sx - r, sy - r, sx + r, sy + r), fill=(255, 255, 255), outline=_INK, width=2 * ss
    )


def render_png(
    world_or_env: RoomView,
    path: str | Path,
    route: Sequence[Cell] | None = None,
    title: str | None = None,
    cell: int = 28,
) -> Path:
    """Write the picture of ``render_image`` to ``path`` (parents created) and return it."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    render_image(world_or_env, route=route, title=title, cell=cell).save(out, format="PNG")
    return out
