"""Shared fixtures (models learned once per session, the tests' own PDDL files) and the
test tiers.

Tiers: a test that starts planning-engine processes (or a planner call's forked child)
is marked ``engines``, one that
drives PyBullet ``pybullet``, one that runs MONA ``mona`` (in the module's
``pytestmark`` or on the test). ``make test-fast`` leaves those out, and the longer
end-to-end checks marked ``slow``. So that the fast tier cannot quietly start doing
the slow things, an unmarked test that starts a planner or MONA process, or that loads
or connects PyBullet, fails and says which mark it needs.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from learners import learn_model
from ltl2pddl.app import domains
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.engines import forked
from tests.pddl_problems import ProblemFiles

#: What an engine or MONA process's command line contains: the UP engines' own launchers
#: (Fast Downward, SymK, ENHSP on Java, pyperplan) and MONA.
ENGINE_COMMANDS = ("downward", "symk", "enhsp", "pyperplan")
ENGINE_PROGRAMS = ("mona", "java")


def _is_engine(args: Any) -> bool:
    words = args.split() if isinstance(args, str) else [str(w) for w in args]
    if not words:
        return False
    line = " ".join(words).lower()
    return Path(words[0]).name in ENGINE_PROGRAMS or any(c in line for c in ENGINE_COMMANDS)


@pytest.fixture(autouse=True)
def _tier_matches_what_the_test_does(
    request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch
) -> Iterator[None]:
    """Fail an unmarked test that does what its tier leaves out (see the module doc)."""
    marks = {m.name for m in request.node.iter_markers()}
    if not marks & {"engines", "mona"}:
        original = subprocess.Popen.__init__

        def guarded(self: subprocess.Popen[Any], args: Any, *rest: Any, **kw: Any) -> None:
            if _is_engine(args):
                pytest.fail(f"{request.node.nodeid} starts the process {args!r}; mark it "
                            f"`engines` (planners) or `mona` so that `make test-fast` "
                            f"leaves it out", pytrace=False)
            original(self, args, *rest, **kw)

        monkeypatch.setattr(subprocess.Popen, "__init__", guarded)

        def forks(*_: Any, **__: Any) -> None:
            pytest.fail(f"{request.node.nodeid} runs a planner in a process of its own; "
                        f"mark it `engines` so that `make test-fast` leaves it out",
                        pytrace=False)

        monkeypatch.setattr(forked, "run", forks)
    if "pybullet" in marks:
        yield
        return
    loaded = "pybullet" in sys.modules
    if loaded:
        def refuse(*_: Any, **__: Any) -> None:
            pytest.fail(f"{request.node.nodeid} connects to PyBullet; mark it `pybullet`",
                        pytrace=False)

        monkeypatch.setattr(sys.modules["pybullet"], "connect", refuse)
    yield
    if not loaded and "pybullet" in sys.modules:
        pytest.fail(f"{request.node.nodeid} imports PyBullet; mark it `pybullet`",
                    pytrace=False)


@pytest.fixture(scope="session")
def pddl_files(tmp_path_factory: pytest.TempPathFactory) -> ProblemFiles:
    """The tests' own domains' generated problems, written once (see tests/pddl_problems.py)."""
    return ProblemFiles(tmp_path_factory.mktemp("pddl"))


@pytest.fixture(scope="session")
def room_model() -> LearnedModel:
    """Room rules learned from K=50 random trajectories of the default layout (seed 0), as
    the benchmarks learn them."""
    return domains.room_model(seed=0)


@pytest.fixture(scope="session")
def blocks_model() -> LearnedModel:
    """Blocks rules learned from the symbolic world (fast); the PyBullet world has the same
    vocabulary and semantics, which
    ``tests/test_blocks_pybullet.py`` checks (``test_random_walk_follows_the_symbolic_rules``)."""
    from skills.blocks import BlocksWorld

    data = collect_dataset(BlocksWorld(4), 50, 60, seed=0)
    return learn_model(data, seed=0, progress=False)
