"""A blocks controller that misses on purpose, to make skills fail the way physics can."""

from __future__ import annotations

from skills.blocks.arm import Arm
from skills.blocks.controllers import Controller


class Clumsy:
    """Moves like ``inner`` but ends every grasp or release approach ``offset`` metres to
    the side: the skill runs to the end and its effect does not happen."""

    name = "clumsy"

    def __init__(self, inner: Controller, offset: float = 0.06) -> None:
        self.inner, self.offset = inner, offset

    def move_to(self, arm: Arm, target: tuple[float, float, float], fine: bool = False) -> bool:
        if fine:
            target = (target[0] + self.offset, target[1], target[2])
        return self.inner.move_to(arm, target, fine)
