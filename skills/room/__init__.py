"""The Room domain (Xu & Fekri 2022): a grid of rooms with walls, coloured locks and keys.

``RoomEnv`` is the low-level gymnasium grid, ``RoomWorld`` its ``SymbolicWorld`` face
with one controller per direction executing ``FromTo(X,Y)``. Nothing here imports
torch or pybullet, so planning over Room stays light.
"""

from skills.room.env import RoomEnv
from skills.room.layout import RoomLayout
from skills.room.render import render_ascii, render_image, render_png
from skills.room.snapshot import RoomSnapshot
from skills.room.world import RoomWorld, room_signature

__all__ = [
    "RoomEnv",
    "RoomLayout",
    "RoomSnapshot",
    "RoomWorld",
    "render_ascii",
    "render_image",
    "render_png",
    "room_signature",
]
