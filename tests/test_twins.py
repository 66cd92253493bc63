"""Symbolic twins: the Reacher's labels without the arm, and skills failing at a rate."""

from __future__ import annotations

import random

import pytest

from ltl2pddl.core.world import SymbolicWorld
from ltl2pddl.errors import InputError
from skills.blocks import BlocksWorld
from skills.common.twin import FailingSkills
from skills.reacher import Precedences
from skills.reacher.symbols import goto
from skills.reacher.twin import ReacherTwin


def test_the_twin_obeys_the_precedences() -> None:
    twin = ReacherTwin()
    assert isinstance(twin, SymbolicWorld) and twin.reset(3) == frozenset()
    assert not twin.execute(goto("green")).success  # green needs red
    assert twin.execute(goto("red")).success
    assert not twin.execute(goto("red")).success  # already there
    result = twin.execute(goto("green"))
    assert result.success and {str(a) for a in result.state} == {
        "RedVisited()", "GreenVisited()", "AtGreen()"}
    assert goto("green") not in twin.local_actions() and len(twin.all_actions()) == 5


@pytest.mark.pybullet
def test_the_twin_labels_a_random_walk_as_the_simulator_does() -> None:
    from skills.reacher.world import ReacherWorld

    precedences = Precedences.random(2)
    twin = ReacherTwin(precedences)
    with ReacherWorld(seed=2, precedences=precedences, controller="ik") as world:
        rng = random.Random(0)
        assert twin.reset(0) == world.reset(0)
        for _ in range(40):
            action = rng.choice(world.all_actions())
            real, symbolic = world.execute(action), twin.execute(action)
            assert (real.success, real.state) == (symbolic.success, symbolic.state), action


def test_failing_skills_fail_at_the_rate_and_change_nothing() -> None:
    world = FailingSkills(BlocksWorld(4), failure_rate=0.2, seed=0)
    rng = random.Random(1)
    attempts = failed = 0
    for episode in range(200):
        world.reset(episode)
        for _ in range(10):  # local actions of the blocks world always succeed ...
            action = rng.choice(world.local_actions())
            before = world.labels()
            result = world.execute(action)
            attempts += 1
            if not result.success:  # ... unless made to fail, which changes nothing
                failed += 1
                assert result.state == before == world.labels()
    assert attempts == 2000 and abs(failed / attempts - 0.2) < 0.03
    replay = FailingSkills(BlocksWorld(4), failure_rate=0.2)
    outcomes = []
    for _ in range(2):
        replay.reset(7)
        outcomes.append([replay.execute(a).success for a in replay.all_actions() * 3])
    assert outcomes[0] == outcomes[1]  # an episode is reproducible from its seed
    with pytest.raises(InputError, match="failure_rate"):
        FailingSkills(BlocksWorld(4), failure_rate=1.5)


def test_failing_skills_take_a_rate_per_operator() -> None:
    world = FailingSkills(BlocksWorld(4), {"Pick": 0.5, "Place": 0.0}, seed=0)
    rng = random.Random(2)
    tried = {"Pick": 0, "Place": 0, "PutOnTable": 0}
    failed = dict.fromkeys(tried, 0)
    for episode in range(300):
        world.reset(episode)
        for _ in range(6):
            action = rng.choice(world.local_actions())
            tried[action.operator] += 1
            failed[action.operator] += not world.execute(action).success
    assert tried["Pick"] > 500 and abs(failed["Pick"] / tried["Pick"] - 0.5) < 0.06
    assert failed["Place"] == failed["PutOnTable"] == 0  # 0, and not named: never fail
    with pytest.raises(InputError, match="failure rate of Place"):
        FailingSkills(BlocksWorld(4), {"Place": -0.1})


def test_the_twin_rates_interval_is_the_exact_binomial_one() -> None:
    """No failure in n trials bounds the rate by 1 - 0.025^(1/n) (3,000 trials: 0.12%);
    a symmetric count gives a symmetric interval; the two ends are the binomial tails."""
    import math

    from ltl2pddl.app.bench.twin_rates import _at_least, _at_most, clopper_pearson

    low, high = clopper_pearson(0, 3000)
    assert low == 0.0 and math.isclose(high, 1 - 0.025 ** (1 / 3000), rel_tol=1e-9)
    low, high = clopper_pearson(50, 100)
    assert math.isclose(low + high, 1.0, rel_tol=1e-9) and 0.39 < low < 0.40
    low, high = clopper_pearson(3, 100)
    assert math.isclose(_at_least(3, 100, low), 0.025, rel_tol=1e-6)
    assert math.isclose(_at_most(3, 100, high), 0.025, rel_tol=1e-6)
    assert clopper_pearson(7, 7)[1] == 1.0 and clopper_pearson(0, 0) == (0.0, 1.0)
