"""Frames of a run with a caption, written as numbered PNGs and an animated GIF.

A caption on every frame (the operator being executed, the automaton state) makes a
GIF readable without the log beside it, which is how people look at one in a README.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from ltl2pddl.errors import InputError
from ltl2pddl.io.files import atomic_write_bytes


class FrameRecorder:
    """Collects captioned frames; pass it as ``world.recorder``."""

    def __init__(self) -> None:
        self.frames: list[Image.Image] = []
        self.caption = ""

    def __call__(self, rgb: np.ndarray) -> None:
        self.add(rgb)

    def add(self, rgb: np.ndarray, repeat: int = 1) -> None:
        image = Image.fromarray(np.asarray(rgb, dtype=np.uint8))
        if self.caption:
            draw = ImageDraw.Draw(image)
            w = image.width
            draw.rectangle((0, 0, w, 14), fill=(255, 255, 255))
            draw.text((4, 2), self.caption, fill=(0, 0, 0))
        self.frames.extend([image] * repeat)

    def write_pngs(self, folder: Path, overwrite: bool = False) -> list[Path]:
        paths = []
        for i, frame in enumerate(self.frames):
            path = folder / f"frame_{i:04d}.png"
            atomic_write_bytes(path, _encode(frame, "PNG"), overwrite=overwrite)
            paths.append(path)
        return paths

    def write_gif(self, path: Path, frame_ms: int = 100, overwrite: bool = False) -> None:
        """One shared palette keeps the file small; the last frame is held for 2 s."""
        if not self.frames:
            raise InputError("no frames were recorded")
        durations = [frame_ms] * (len(self.frames) - 1) + [2000]
        data = _encode(self.frames[0], "GIF", save_all=True, append_images=self.frames[1:],
                       loop=0, duration=durations, optimize=True)
        atomic_write_bytes(path, data, overwrite=overwrite)


def _encode(image: Image.Image, fmt: str, **options: Any) -> bytes:
    buffer = io.BytesIO()
    image.save(buffer, format=fmt, **options)
    return buffer.getvalue()
