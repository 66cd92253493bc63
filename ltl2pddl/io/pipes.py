"""Reading a forked child's answer with a deadline."""

from __future__ import annotations

import os
import select
import time


def read_until(fd: int, deadline: float) -> bytes | None:
    """All a child writes to ``fd`` before it closes the pipe; None if that is not by
    ``deadline`` (``time.monotonic``), so that the caller can kill a child that runs on."""
    chunks: list[bytes] = []
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            return None
        ready, _, _ = select.select([fd], [], [], left)
        if not ready:
            return None
        chunk = os.read(fd, 1 << 16)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)
