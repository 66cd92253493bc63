"""The process table, read from ``/proc`` (psutil is not a dependency): what the tests of
planner calls check to see that nothing a call started outlives it."""

from __future__ import annotations

import os
import signal
from pathlib import Path
from typing import Any

import pytest

from ltl2pddl.engines import forked


def processes() -> dict[int, tuple[int, int, str]]:
    """Every live process now (not the zombies, which have ended): pid -> (parent pid,
    process group, command line)."""
    table = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:  # it ended while we looked
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # the name may hold spaces
        if fields[0] != "Z":
            table[int(entry.name)] = (int(fields[1]), int(fields[2]), cmdline)
    return table


def in_group(group: int) -> list[str]:
    """The live processes of a process group, as command lines."""
    return [cmd for _, pgrp, cmd in processes().values() if pgrp == group]


def blocked(pid: int) -> set[signal.Signals]:
    """The signals a process blocks (``SigBlk`` in its status)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigBlk:"):
            mask = int(line.split()[1], 16)
            return {s for s in signal.Signals if mask >> (s - 1) & 1}
    raise AssertionError(f"no SigBlk line for process {pid}")


def engine_folder(pid: int) -> Path | None:
    """The folder a planner call's child works in, if ``pid`` is one."""
    try:
        folder = Path(os.readlink(f"/proc/{pid}/cwd"))
    except OSError:
        return None
    return folder if folder.name.startswith("ltl2pddl-engine-") else None


class Recorded:
    """The process groups and folders ``solve`` creates, recorded as they are made."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.groups: list[int] = []
        self.folders: list[str] = []
        mkdtemp = forked.tempfile.mkdtemp
        recorded = self

        class Groups(set[int]):
            def add(self, group: int) -> None:
                recorded.groups.append(group)
                super().add(group)

        def make_folder(*args: Any, **kwargs: Any) -> str:
            folder = mkdtemp(*args, **kwargs)
            recorded.folders.append(folder)
            return folder

        monkeypatch.setattr(forked, "_LIVE_GROUPS", Groups(forked._LIVE_GROUPS))
        monkeypatch.setattr(forked.tempfile, "mkdtemp", make_folder)

    def left_behind(self) -> list[str]:
        left = [cmd for group in self.groups for cmd in in_group(group)]
        return left + [f for f in self.folders if Path(f).exists()]
