"""PyBullet, imported once and without its start-up banner.

pybullet's C module writes "pybullet build time: ..." to the process's stderr when it
is imported. That breaks the command line's promise of one line on stderr for an error
(and clutters every run), and being C, it bypasses ``sys.stderr``: file descriptor 2
itself is pointed at /dev/null for the import. Every module imports PyBullet from here.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def _descriptor_2_silenced() -> Iterator[None]:
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


with _descriptor_2_silenced():
    import pybullet as p
    import pybullet_data

__all__ = ["p", "pybullet_data"]
