"""Shared fixtures: a Room model learned once per test session."""

from __future__ import annotations

import pytest

from learners import learn_model
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.data.collect import collect_dataset
from skills.room import RoomWorld


@pytest.fixture(scope="session")
def room_model() -> LearnedModel:
    """Room rules learned from K=50 random trajectories of the default layout (seed 0)."""
    world = RoomWorld()
    return learn_model(collect_dataset(world, 50, 100, seed=0), seed=0, progress=False)


@pytest.fixture(scope="session")
def blocks_model() -> LearnedModel:
    """Blocks rules learned from the symbolic world (fast); the PyBullet world has the same
    vocabulary and semantics, which ``tests/test_blocks_learning.py`` checks."""
    from skills.blocks import BlocksWorld

    data = collect_dataset(BlocksWorld(4), 50, 60, seed=0)
    return learn_model(data, seed=0, progress=False)
