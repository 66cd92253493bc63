"""Reading a forked child's answer with a deadline."""

from __future__ import annotations

import os
import select
import time
from collections.abc import Callable


def read_until(fd: int, deadline: float, check: Callable[[], bool] | None = None,
               every: float = 0.1) -> bytes | None:
    """All a child writes to ``fd`` before it closes the pipe; None if that is not by
    ``deadline`` (``time.monotonic``), so that the caller can kill a child that runs on.
    ``check``, if given, is asked every ``every`` seconds while the child is silent
    whether it may go on; when it says no, the answer is None too."""
    chunks: list[bytes] = []
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            return None
        wait = left if check is None else min(left, every)
        ready, _, _ = select.select([fd], [], [], wait)
        if not ready:
            if check is not None and not check():
                return None
            continue
        chunk = os.read(fd, 1 << 16)
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)
