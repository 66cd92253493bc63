"""Venvs for the bench's peers that pin packages ours cannot live with.

Some peers (plan4past, SAM learning, macq) pin old releases (``pddl<0.4``, ``pyperplan``
1.3, whose top-level ``pddl`` module would shadow ours), so they run in a venv of their own
with a verified, pinned set, built once under the bench's output folder and reused. This
module is what those peers share: where the venv lives, its build in one ``pip install``
(so that pip resolves the pins together and refuses a set that does not fit), the check
that the packages import at the pinned versions, and the stamp that says a venv is
complete. A peer module (``plan4past_peer``, ``learning_peers``) names its pins, its import
check and what it tells the user; it runs its own API in that venv's python with ``-I``, so
nothing of our environment leaks in.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO

from ltl2pddl.errors import EngineError

__all__ = ["PIP_TIMEOUT", "STAMP", "ensure_pinned_venv", "peers_folder", "run_step", "tail",
           "venv_python"]

STAMP = "ltl2pddl-venv.json"
"""The file a complete venv holds: what it was built with (:func:`ensure_pinned_venv`)."""

PIP_TIMEOUT = 900.0
"""Seconds for the one ``pip install`` (small wheels; minutes only on a slow mirror)."""


def peers_folder(out_dir: Path) -> Path:
    """The folder of the peers' venvs: under the caller's output folder, so that a venv is
    never made inside the repository's tracked tree unless the caller asks for it."""
    return Path(out_dir) / ".peers"


def venv_python(venv: Path) -> Path:
    """The python of the venv at ``venv``."""
    return venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def tail(text: str, lines: int = 15) -> str:
    """The last ``lines`` lines of ``text``: where a failing tool says why."""
    return "\n".join(text.strip().splitlines()[-lines:])


def _stamp_content(pins: Sequence[str]) -> dict[str, object]:
    """What a complete venv was built with; another content (new pins, another Python) means
    the venv is rebuilt rather than trusted."""
    return {"pins": list(pins), "python": sys.version.split()[0]}


@contextlib.contextmanager
def _locked(folder: Path, name: str) -> Iterator[None]:
    """Hold an exclusive lock on ``folder/<name>.lock``, so that two bench processes do not
    build the same venv at once (the second waits, then finds it complete)."""
    folder.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:  # no flock on Windows: build without the lock
        yield
        return
    handle: IO[str]
    with open(folder / f"{name}.lock", "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def run_step(command: Sequence[str], what: str, timeout: float) -> str:
    """Run a step of a venv's build; its output, or an EngineError with its last lines."""
    try:
        done = subprocess.run(list(command), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired as error:
        output = error.output if isinstance(error.output, str) else ""
        raise EngineError(f"{what} did not finish within {timeout:g} s:\n{tail(output)}"
                          ) from None
    except OSError as error:
        raise EngineError(f"{what} could not start: {error}") from None
    if done.returncode != 0:
        raise EngineError(f"{what} failed (exit code {done.returncode}):\n{tail(done.stdout)}")
    return done.stdout


def ensure_pinned_venv(venv: Path, pins: Sequence[str], check: str,
                       expected: Mapping[str, str], *, label: str, why: str,
                       progress: Callable[[str], None] = print,
                       pip_timeout: float = PIP_TIMEOUT) -> Path:
    """The python of a venv at ``venv`` with exactly ``pins`` installed, built on first use.

    The venv is reused while its stamp file says it was built with the same ``pins`` and
    Python. The stamp is written last, after ``check`` (Python code run in the venv, whose
    last printed line is a JSON object) has printed exactly ``expected`` (typically each
    package's installed version, and what its modules report), so a build interrupted
    half-way, or one that resolved to other versions, is removed and done again. Everything
    goes in one ``pip install``. ``label`` names the peer in messages, ``why`` is said before
    a build; two processes building one venv wait for each other (a lock file beside it).
    A failure (no network, a pip error, a version off the pins) raises EngineError with the
    tool's last lines.
    """
    venv = Path(venv)
    python = venv_python(venv)
    stamp = venv / STAMP
    folder = venv.parent
    with _locked(folder, venv.name):
        if stamp.is_file() and python.exists():
            try:
                if json.loads(stamp.read_text()) == _stamp_content(pins):
                    return python
            except (OSError, ValueError):
                pass
            progress(f"the {label} venv at {venv} was built with other pins or another "
                     "Python: rebuilding it")
        elif venv.exists():
            progress(f"the {label} venv at {venv} is incomplete (an earlier build stopped "
                     "half-way): rebuilding it")
        if venv.exists():
            shutil.rmtree(venv)
        # Keep the venvs out of git even when the output folder lies inside a work tree.
        ignore = folder / ".gitignore"
        if not ignore.exists():
            ignore.write_text("# virtual environments of the bench's peers\n*\n")
        progress(f"{why}: building its venv at {venv} (one pip install of {len(pins)} pinned "
                 "packages)")
        run_step([sys.executable, "-m", "venv", str(venv)], f"creating the {label} venv", 300)
        run_step([str(python), "-I", "-m", "pip", "install", "--disable-pip-version-check",
                  "--no-input", "--progress-bar", "off", *pins],
                 f"pip install of {label}'s pinned packages", pip_timeout)
        output = run_step([str(python), "-I", "-c", check], f"importing {label} in its venv",
                          120)
        try:
            found = json.loads(output.strip().splitlines()[-1])
        except (ValueError, IndexError):
            found = {"output": tail(output)}
        if found != dict(expected):
            raise EngineError(f"the {label} venv at {venv} does not have the pinned "
                              f"versions: found {found}, expected {dict(expected)}")
        stamp.write_text(json.dumps(_stamp_content(pins)))
        progress(f"{label} venv ready at {venv}")
    return python
