"""The Room domain (Xu & Fekri 2022): a grid of rooms with walls, coloured locks and keys.

``RoomEnv`` is the low-level gymnasium grid, ``RoomWorld`` its ``SymbolicWorld`` face
executing ``FromTo(X,Y)`` with a controller: the shortest-path ones (``bfs``, the
reference) or the learned one (``LearnedRoomController``, a DQN policy that sees the
current room only; trained by ``skills.room.training``, measured by
``skills.room.evaluation``). Importing this package imports neither torch nor pybullet
(the learned controller loads torch when it is built), so planning over Room stays light.
"""

from skills.room.env import RoomEnv
from skills.room.layout import RoomLayout
from skills.room.learned import LearnedRoomController
from skills.room.render import render_ascii, render_image, render_png
from skills.room.snapshot import RoomSnapshot
from skills.room.world import RoomWorld, room_signature

__all__ = [
    "LearnedRoomController",
    "RoomEnv",
    "RoomLayout",
    "RoomSnapshot",
    "RoomWorld",
    "render_ascii",
    "render_image",
    "render_png",
    "room_signature",
]
