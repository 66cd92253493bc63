"""Argument types for the command line: numbers with ranges, and output/input paths.

Every numeric option is parsed by one of these, so that a value outside its range is
refused by argparse itself (exit 2, naming the option and the range) before any work,
rather than wrapping silently (``--trajectories 0`` meaning the default), running an
empty computation (``--epochs 0``) or ending in a library's traceback (``--seed -1``).

The path checks run before the expensive work too: ``learn --out FILE`` used to fail
after all the learning, ``run --frames FILE`` after the whole run.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
from collections.abc import Callable
from pathlib import Path

from ltl2pddl.errors import InputError
from ltl2pddl.io.files import NoSuchFile, RefusingToOverwrite, UnreadableFile

SEED_MAX = 2**32 - 1
"""numpy's legacy seeding (``np.random.seed``, used by stable-baselines3) and the C
generators behind PyBullet take 32-bit seeds; larger ones are refused here with the
range, not by a library's traceback deep in a run."""

SECONDS_MAX = 7 * 24 * 3600.0
"""A week: longer limits are typos, and ``inf`` would mean no limit at all."""


def _integer(text: str) -> int:
    try:
        return int(text.strip(), 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def int_range(low: int, high: int | None = None) -> Callable[[str], int]:
    """An integer type accepting ``low..high`` (no upper bound when ``high`` is None)."""
    allowed = f"from {low} to {high}" if high is not None else f"of at least {low}"

    def parse(text: str) -> int:
        value = _integer(text)
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"expected an integer {allowed}, got {value}")
        return value

    parse.__name__ = f"integer {allowed}"
    return parse


def int_list(low: int, high: int | None = None) -> Callable[[str], tuple[int, ...]]:
    """Comma-separated integers of ``int_range(low, high)`` (``5,20,100``), sorted, each
    once."""
    one = int_range(low, high)

    def parse(text: str) -> tuple[int, ...]:
        parts = [part for part in text.split(",") if part.strip()]
        if not parts:
            raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}")
        return tuple(sorted({one(part) for part in parts}))

    parse.__name__ = f"comma-separated integers ({one.__name__})"
    return parse


positive_int = int_range(1)
non_negative_int = int_range(0)
seed = int_range(0, SEED_MAX)


def _finite(text: str) -> float:
    try:
        value = float(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_seconds(text: str) -> float:
    """A time limit: finite, above 0, at most a week (``inf``, ``nan``, 0, -5 refused)."""
    value = _finite(text)
    if not 0 < value <= SECONDS_MAX:
        raise argparse.ArgumentTypeError(
            f"expected seconds above 0 and at most {SECONDS_MAX:g}, got {text!r}")
    return value


def seconds_or_zero(text: str) -> float:
    """A wait: finite, 0 or more, at most a week."""
    value = _finite(text)
    if not 0 <= value <= SECONDS_MAX:
        raise argparse.ArgumentTypeError(
            f"expected seconds from 0 to {SECONDS_MAX:g}, got {text!r}")
    return value


def probability(text: str) -> float:
    """A probability: a finite number from 0 to 1."""
    value = _finite(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a probability from 0 to 1, got {text!r}")
    return value


# ------------------------------------------------------------------------ paths

_SYSTEM_TREES = (Path("/proc"), Path("/sys"), Path("/dev"))


def system_tree(path: Path) -> Path | None:
    """The kernel's tree (``/proc``, ``/sys``, ``/dev``) that ``path`` lies in, if any: not a
    place for outputs, nor a folder of inputs to search."""
    resolved = path.resolve()
    return next((tree for tree in _SYSTEM_TREES
                 if resolved == tree or tree in resolved.parents), None)


def _refuse_system_tree(path: Path, option: str) -> Path:
    _refuse_dangling(path, option)
    resolved = path.resolve()
    closed = _closed_folder(resolved)
    if closed is not None:
        raise InputError(f"{option} {path}: cannot look into {closed} (permission denied)")
    tree = system_tree(resolved)
    if tree is not None:
        raise InputError(f"{option} {path}: {tree} is not a place for outputs")
    return resolved


def _refuse_dangling(path: Path, option: str) -> None:
    """A symbolic link to nothing: writing through it would create its target somewhere
    the user may not expect, and ``mkdir`` refuses it after the work."""
    with contextlib.suppress(OSError):
        if path.is_symlink() and not path.exists():
            raise InputError(f"{option} {path} is a dangling symbolic link (to "
                             f"{os.readlink(path)}); remove it, or give another path")


def _closed_folder(path: Path) -> Path | None:
    """The folder on the way to ``path`` that cannot be looked into, if there is one:
    ``Path.exists`` raises ``PermissionError`` under it, after the work."""
    last = None
    for folder in (*reversed(path.parents), path):
        try:
            folder.stat()
        except PermissionError:
            return last
        except OSError:
            return None  # missing from here on: creatable or not, said elsewhere
        last = folder
    return None


def _check_creatable(path: Path, option: str) -> None:
    """``path`` does not exist: its nearest existing ancestor must be a writable folder."""
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{option} {path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path}: cannot create it, {parent} is not writable")


def _not_empty(path: str | os.PathLike[str], option: str, what: str) -> Path:
    """``Path("")`` is the current folder: an empty option (a shell variable that was not
    set) would write there."""
    if not os.fspath(path).strip():
        raise InputError(f"{option} is empty; give {what} (\".\" for the current folder)")
    return Path(path)


def output_dir(path: str | os.PathLike[str], option: str) -> Path:
    """A folder the command writes into: existing and writable, or creatable."""
    target = _not_empty(path, option, "a folder")
    resolved = _refuse_system_tree(target, option)
    if resolved.exists():
        if not resolved.is_dir():
            raise InputError(f"{option} {target} is a file; it must be a folder")
        if not os.access(resolved, os.W_OK | os.X_OK):
            raise InputError(f"{option} {target}: the folder is not writable")
    else:
        _check_creatable(resolved, option)
    return target


def output_file(path: str | os.PathLike[str], option: str) -> Path:
    """A file the command writes: absent in a creatable place, or a replaceable file."""
    target = _not_empty(path, option, "a file name")
    resolved = _refuse_system_tree(target, option)
    if resolved.is_dir():
        raise InputError(f"{option} {target} is a folder; it must be a file name")
    if resolved.exists():
        if not os.access(resolved.parent, os.W_OK | os.X_OK):
            raise InputError(f"{option} {target}: its folder is not writable")
    else:
        _check_creatable(resolved, option)
    return target


def input_file(path: str | os.PathLike[str], option: str) -> Path:
    """A file the command reads: present, a file, readable (a missing one is reported as
    ``files.read_text`` does, so the message is the same whichever check meets it)."""
    source = Path(path)
    if not source.exists():
        raise NoSuchFile(f"{source}: no such file")
    if source.is_dir():
        raise UnreadableFile(f"{option} {source} is a folder, not a file")
    if not os.access(source, os.R_OK):
        raise UnreadableFile(f"{option} {source}: cannot read it (permission denied)")
    return source


def refuse_existing(out: Path, names: tuple[str, ...], force: bool) -> None:
    """Check every output before any work, so a refusal costs nothing and writes nothing."""
    folders = [name for name in names if (out / name).is_dir()]
    if folders:
        raise InputError(f"{out} holds folders named {', '.join(folders)}, where this "
                         f"command writes files; move them away")
    existing = [name for name in names if (out / name).exists()]
    if existing and not force:
        raise RefusingToOverwrite(
            f"{out} already holds {', '.join(existing)}; pass --force to replace them"
        )
