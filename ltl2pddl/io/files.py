"""Versioned JSON files written atomically.

Our own files are JSON with a ``format`` tag and a ``schema_version`` so that a file
from another tool or another release is refused with a message that says what it
is, rather than half-loaded.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Collection, Iterator
from pathlib import Path
from typing import Any

from ltl2pddl.errors import ArgumentTypeError, InputError, Ltl2pddlError


class FileFormatError(InputError):
    """A file is not ours, is corrupt, or was written by another schema version."""


class RefusingToOverwrite(Ltl2pddlError, FileExistsError):
    """A user's file would be replaced without ``overwrite=True`` (``--force``)."""


class UnreadableFile(Ltl2pddlError, OSError):
    """An input file cannot be read (a directory, no permission); the message names the
    file, so a user with several inputs knows which one to fix."""


class NoSuchFile(UnreadableFile, FileNotFoundError):
    """An input file does not exist; still a ``FileNotFoundError`` for callers that ask."""


class OutputNotWritten(Ltl2pddlError, OSError):
    """An output could not be written after the work was done (a full disk, a file size
    limit, a folder that went away): the command line prints it and exits 1, the answer
    already printed."""


@contextlib.contextmanager
def file_set(out: Path, names: Collection[str], *, overwrite: bool = False
             ) -> Iterator[Path]:
    """A staging folder inside ``out`` in which the caller writes the files ``names``;
    on leaving, they move into ``out`` together (renames within one folder, with SIGINT
    and SIGTERM held), so that an interruption or a full disk leaves the old set or the
    new one, never a mixture. On any error the staging folder goes and ``out`` is as it
    was; an OS error is an ``OutputNotWritten`` that names ``out`` and the cause."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".ltl2pddl-staging-", dir=out))
    except OSError as exc:
        raise OutputNotWritten(f"cannot write into {out}: {exc.strerror or exc}") from None
    try:
        try:
            yield stage
            missing = [n for n in names if not (stage / n).is_file()]
            if missing:
                raise OutputNotWritten(f"{', '.join(missing)} were not written; nothing in "
                                       f"{out} was changed")
            present = [n for n in names if (out / n).exists()]
            if present and not overwrite:
                raise RefusingToOverwrite(f"{out} now holds {', '.join(present)}; pass --force "
                                          f"to replace them")
            previous = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
            try:
                for name in names:
                    os.replace(stage / name, out / name)
                _fsync_folder(out)
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, previous)
        except OSError as exc:
            if isinstance(exc, Ltl2pddlError):
                raise
            where = f" ({exc.filename})" if exc.filename else ""
            raise OutputNotWritten(f"could not write the outputs into {out}: "
                                   f"{exc.strerror or exc}{where}; nothing there was "
                                   f"changed") from None
    finally:
        shutil.rmtree(stage, ignore_errors=True)


_HELD = frozenset({signal.SIGINT, signal.SIGTERM})


def _fsync_folder(folder: Path) -> None:
    """Make the renames into ``folder`` durable (where the file system allows it)."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def read_text(path: str | os.PathLike[str]) -> str:
    """The UTF-8 text of a user's input file (without a byte order mark), or an error
    that names the file."""
    if not isinstance(path, str | os.PathLike):
        raise ArgumentTypeError(f"expected a file path (a str or os.PathLike), got "
                                f"{type(path).__name__}")
    source = Path(path)
    try:
        if source.exists() and not source.is_dir() and not source.is_file():
            # a FIFO or a device would block the read, or never end
            raise UnreadableFile(f"{source} is not a regular file (a pipe, socket or device)")
        # an editor's byte order mark is not part of the text (JSON and PDDL readers
        # would call it a syntax error at line 1, column 1)
        return source.read_text(encoding="utf-8").removeprefix("\ufeff")
    except FileNotFoundError:
        raise NoSuchFile(f"{source}: no such file") from None
    except IsADirectoryError:
        raise UnreadableFile(f"{source} is a folder, not a file") from None
    except UnicodeDecodeError as exc:
        raise FileFormatError(
            f"{source} is not UTF-8 text ({exc.reason} at byte {exc.start})"
        ) from None
    except OSError as exc:
        raise UnreadableFile(f"{source}: cannot read it ({exc.strerror or exc})") from None


def atomic_write_text(path: str | os.PathLike[str], text: str, *, overwrite: bool = False) -> Path:
    """Write ``text`` to ``path`` so that readers see the old file or the new, never half.

    A user's existing file is kept unless ``overwrite`` is set.
    """
    return atomic_write_bytes(path, text.encode("utf-8"), overwrite=overwrite)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, *,
                       overwrite: bool = False) -> Path:
    """``atomic_write_text`` for binary files (images, policies)."""
    target = Path(path)
    if target.exists() and not overwrite:
        raise RefusingToOverwrite(
            f"{target} already exists; pass --force (overwrite=True) to replace it"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a saved file should not be
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def write_json(
    path: str | os.PathLike[str],
    fmt: str,
    version: int,
    body: dict[str, Any],
    *,
    overwrite: bool = False,
) -> Path:
    document = {"format": fmt, "schema_version": version, **body}
    return atomic_write_text(path, json.dumps(document, indent=1) + "\n", overwrite=overwrite)


def read_json(
    path: str | os.PathLike[str], fmt: str, version: int, *, older: Collection[int] = ()
) -> dict[str, Any]:
    """Read one of our files, checking its format tag and schema version.

    ``older`` lists earlier schema versions the caller still converts, so that files
    written before a format change keep loading; the document keeps its
    ``schema_version`` for the caller to tell them apart.
    """
    text = read_text(path)
    source = Path(path)
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FileFormatError(
            f"{source} is not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg}); "
            f"the file is corrupt or truncated — regenerate it"
        ) from None
    except RecursionError:
        # Python's JSON reader recurses once per level; none of our files nests past a few
        raise FileFormatError(
            f"{source} is nested deeper than the JSON reader allows (about "
            f"{sys.getrecursionlimit()} levels); it is not a file ltl2pddl wrote"
        ) from None
    if not isinstance(document, dict) or document.get("format") != fmt:
        found = document.get("format") if isinstance(document, dict) else type(document).__name__
        raise FileFormatError(f"{source} is not a {fmt} file (format tag: {found!r})")
    found_version = document.get("schema_version")
    if isinstance(found_version, bool) or not isinstance(found_version, int):
        raise FileFormatError(f"{source}: schema_version must be an integer, got "
                              f"{json.dumps(found_version)}")
    if found_version != version and found_version not in older:
        raise FileFormatError(
            f"{source} has schema version {found_version!r}, but this ltl2pddl reads version "
            f"{version}; re-create it with this version (e.g. `ltl2pddl learn ...`)"
        )
    return document
