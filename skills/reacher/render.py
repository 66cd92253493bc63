"""Top-down pictures of the Reacher, through PyBullet's CPU TinyRenderer.

Looking straight down the shoulder's axis shows the arm's plane undistorted: image
columns follow x, rows follow -y, at a fixed scale, so ``pixel_of`` can say where a ball
appears (tests check the dimming of locked balls there). TinyRenderer needs no display
and no GPU, which keeps frames identical on every machine.
"""

from __future__ import annotations

import math

import numpy as np

from skills.blocks.bullet import p

CAMERA_HEIGHT = 1.0
"""Metres above the shoulder."""
HALF_EXTENT = 0.33
"""Half the picture's side (m) in the arm's plane: the 0.21 m reach and the arena's walls
at 0.3 m."""
_FOV = math.degrees(2 * math.atan(HALF_EXTENT / CAMERA_HEIGHT))


def top_down(client: int, width: int = 240, height: int = 240) -> np.ndarray:
    """An RGB image (height x width x 3, uint8) of ``client``'s scene from above."""
    view = p.computeViewMatrix((0.0, 0.0, CAMERA_HEIGHT), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                               physicsClientId=client)
    proj = p.computeProjectionMatrixFOV(_FOV, width / height, 0.1, 2.0, physicsClientId=client)
    _, _, rgba, _, _ = p.getCameraImage(width, height, view, proj,
                                        renderer=p.ER_TINY_RENDERER, physicsClientId=client)
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3].copy()


def pixel_of(point: tuple[float, float], width: int = 240, height: int = 240,
             z: float = 0.0) -> tuple[int, int]:
    """(row, column) where the plane point ``point`` at height ``z`` appears in
    ``top_down``'s picture (the field of view is vertical; columns scale by the aspect)."""
    scale = HALF_EXTENT * (CAMERA_HEIGHT - z) / CAMERA_HEIGHT
    col = (point[0] / (scale * width / height) + 1.0) * width / 2
    row = (1.0 - point[1] / scale) * height / 2
    return int(round(row)), int(round(col))


def dimmed(rgba: tuple[float, float, float, float], amount: float = 0.7
           ) -> tuple[float, float, float, float]:
    """``rgba`` faded towards the floor's grey by ``amount``: how a locked ball is drawn."""
    grey = 0.45
    r, g, b, a = rgba
    return (r + (grey - r) * amount, g + (grey - g) * amount, b + (grey - b) * amount, a)


def ring(image: np.ndarray, point: tuple[float, float], radius: float,
         rgb: tuple[int, int, int] = (255, 255, 255), width: float = 1.5) -> None:
    """Draw a circle of ``radius`` metres around the plane point ``point`` into ``image``
    (in place): how a visited ball is marked, since its colour alone cannot say so."""
    height, width_px = image.shape[:2]
    row, col = pixel_of(point, width_px, height)
    pixels = radius * height / (2 * HALF_EXTENT)
    rows, cols = np.ogrid[:height, :width_px]
    distance = np.hypot(rows - row, cols - col)
    image[np.abs(distance - pixels) <= width / 2] = rgb
