"""Shared fixtures: a Room model learned once per test session."""

from __future__ import annotations

import pytest

from learners import learn_model
from ltl2pddl.collect import collect_dataset
from ltl2pddl.model import LearnedModel
from skills.room import RoomWorld


@pytest.fixture(scope="session")
def room_model() -> LearnedModel:
    """Room rules learned from K=50 random trajectories of the default layout (seed 0)."""
    world = RoomWorld()
    return learn_model(collect_dataset(world, 50, 100, seed=0), seed=0, progress=False)
