"""The Reacher's learned skill: the shipped policy file, its reaches and its critic costs."""

from __future__ import annotations

import json
import math
import pickle
import shutil
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.errors import InputError, UnknownName
from ltl2pddl.io.files import FileFormatError, NoSuchFile, RefusingToOverwrite
from skills.reacher import BallLayout, Precedences
from skills.reacher.arm import ArmState, forward, inverse
from skills.reacher.controllers import (
    CONTROLLERS,
    ReacherPolicyController,
    make_controller,
    shared_policy_controller,
)
from skills.reacher.costs import SCALE, critic_costs
from skills.reacher.encoding import POSITION_SCALE, encode
from skills.reacher.env import SETTLE_SPEED, ReacherGoalEnv, observe
from skills.reacher.policy_file import (
    DEFAULT_POLICY,
    OBSERVATION_ID,
    check_policy_file,
    load_reacher_policy,
    reacher_policy_argument,
    save_reacher_policy,
)
from skills.reacher.symbols import goto
from skills.reacher.training import (
    DEFAULT_SETTINGS,
    ReachTrainingEnv,
    retrain_reacher_policy,
    train_reacher_policy,
)
from skills.reacher.world import ReacherWorld

pytestmark = pytest.mark.pybullet


@pytest.fixture(scope="module")
def learned() -> ReacherPolicyController:
    """The shipped policy, as ``make_controller("learned")`` gives it to every world."""
    return shared_policy_controller()


@pytest.fixture(autouse=True)
def _keep_torch_threads() -> Iterator[None]:
    """Training sets torch to one thread; other tests get their setting back."""
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


@pytest.fixture()
def copied(tmp_path: Path) -> Path:
    """The shipped policy's two files, copied to be tampered with."""
    for suffix in (".json", ".pt"):
        shutil.copy(DEFAULT_POLICY.with_suffix(suffix), tmp_path)
    return tmp_path / DEFAULT_POLICY.name


def _edit(path: Path, **skill: Any) -> None:
    data = json.loads(path.read_text())
    data["skill"].update(skill)
    path.write_text(json.dumps(data))


# ---- the shipped file -------------------------------------------------------------------


def test_the_shipped_policy_loads_without_unpickling(monkeypatch: pytest.MonkeyPatch) -> None:
    """Weights come through torch's weights-only loader, and Python's unpickling functions
    are never called."""
    calls: list[dict[str, Any]] = []
    real_load = torch.load

    def spy(*args: Any, **kwargs: Any) -> Any:
        calls.append(kwargs)
        return real_load(*args, **kwargs)

    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("something was unpickled")

    import stable_baselines3  # noqa: F401  (imported before the patch: modules that bind
    # pickle's functions at import would keep the refusing stand-ins for later tests)

    monkeypatch.setattr(torch, "load", spy)
    for name in ("load", "loads"):
        monkeypatch.setattr(pickle, name, refuse)
    model, skill = load_reacher_policy()
    assert calls and all(c.get("weights_only") is True for c in calls)
    assert skill["observation"] == OBSERVATION_ID
    assert [m.out_features for m in model.policy.actor.latent_pi[::2]] == [256, 256]
    assert not list(DEFAULT_POLICY.parent.glob("*.zip"))
    assert DEFAULT_POLICY.with_suffix(".pt").stat().st_size < 1_500_000


def test_tampered_weights_are_refused(copied: Path) -> None:
    weights = copied.with_suffix(".pt")
    data = bytearray(weights.read_bytes())
    data[-100] ^= 0xFF
    weights.write_bytes(bytes(data))
    with pytest.raises(FileFormatError, match="weights_sha256 differs"):
        load_reacher_policy(copied)
    with pytest.raises(FileFormatError, match="weights_sha256 differs"):
        reacher_policy_argument(str(copied))


@pytest.mark.parametrize(("field", "value", "match"), [
    ("observation", "reacher-some-other-encoding", "skill.observation"),
    ("joint_damping", 0.02, "skill.joint_damping"),
    ("substeps", 8, "skill.substeps"),
])
def test_a_policy_for_another_encoding_or_arm_is_refused(copied: Path, field: str,
                                                         value: Any, match: str) -> None:
    _edit(copied, **{field: value})
    with pytest.raises(FileFormatError, match=match):
        check_policy_file(copied)
    with pytest.raises(FileFormatError, match=match):
        ReacherPolicyController.load(copied)


def test_policy_paths(copied: Path, tmp_path: Path) -> None:
    assert check_policy_file(copied.with_suffix(".pt")) == copied
    assert check_policy_file(copied.with_suffix("")) == copied
    assert reacher_policy_argument(None) is None
    with pytest.raises(NoSuchFile, match="train-skill --domain reacher"):
        check_policy_file(tmp_path / "missing.json")
    (tmp_path / "q.zip").write_bytes(b"PK")
    with pytest.raises(FileFormatError, match=r"description \(.json\)"):
        check_policy_file(tmp_path / "q.zip")
    with pytest.raises(UnknownName, match="learned, ik"):
        make_controller("bfs")
    with pytest.raises(InputError, match="not for 'ik'"):
        make_controller("ik", copied)
    assert CONTROLLERS == ("learned", "ik")
    assert make_controller("learned") is shared_policy_controller(DEFAULT_POLICY)


# ---- acting -------------------------------------------------------------------------------


def test_the_numpy_actor_acts_as_sb3_predicts(learned: ReacherPolicyController) -> None:
    env = ReacherGoalEnv()
    try:
        for seed in range(5):
            obs, _ = env.reset(seed=seed)
            sb3, _ = learned.model.predict(encode(obs), deterministic=True)
            np.testing.assert_allclose(learned.act(obs), sb3, atol=1e-5)
    finally:
        env.close()


def test_learned_visits_succeed_on_a_fixed_seed(learned: ReacherPolicyController) -> None:
    """From one fixed start, all five balls in an order the precedences allow."""
    with ReacherWorld(seed=3, controller=learned) as world:
        world.reset(seed=11)
        for colour in ("white", "blue", "red", "green", "yellow"):
            result = world.execute(goto(colour))
            assert result.success, (colour, world.last_outcome)
            assert 0 < result.cost < world.max_reach_steps  # stopped: settled, not timed out
        assert world.stats["success"] == 5


# ---- critic costs -----------------------------------------------------------------------

# The fingertip starts at (0.15, 0); the balls lie ever farther from it.
NEAR_TO_FAR = BallLayout((("red", (0.15, 0.05)), ("green", (0.09, 0.12)),
                          ("blue", (-0.03, 0.15)), ("yellow", (-0.13, 0.08)),
                          ("white", (-0.15, -0.04))))


def test_critic_costs_are_higher_for_farther_balls(learned: ReacherPolicyController) -> None:
    with ReacherWorld(layout=NEAR_TO_FAR, precedences=Precedences.none(),
                      controller=learned) as world:
        q = inverse((0.15, 0.0), near=(0.0, 0.5))
        assert q is not None
        world.arm.set_joints(q)
        cost = critic_costs(world, learned)
        prices = [cost(goto(c)) for c in ("red", "green", "blue", "yellow", "white")]
        assert all(math.isfinite(c) and c >= SCALE for c in prices)
        assert prices == sorted(prices) and prices[0] < prices[-1] - SCALE, prices
        assert len({round(c) for c in prices}) == 5  # tenths: rounding keeps them apart
        with pytest.raises(UnknownName, match="not a GoTo grounding"):
            cost(GroundAction("Pick", ("red",)))
        assert world.execute(goto("red")).success
        here = critic_costs(world, learned)
        assert here(goto("red")) == SCALE / (1 - learned.gamma)  # already there: never
        assert here(goto("green")) < here(goto("white"))


def test_critic_batch_equals_single_evaluations(learned: ReacherPolicyController) -> None:
    with ReacherWorld(seed=2, controller=learned) as world:
        state = world.arm.state()
        goals = [xy for _, xy in world.layout.positions]
        views = [observe(state, g) for g in goals]
        batch = learned.cost_to_go({k: np.stack([v[k] for v in views]) for k in views[0]})
        single = [learned.cost_to_go({k: v[k][None] for k in v})[0] for v in views]
        np.testing.assert_allclose(batch, single, rtol=1e-9)


# ---- training -------------------------------------------------------------------------------


TINY = replace(DEFAULT_SETTINGS, learning_starts=200, batch_size=32, buffer_size=10_000)
REST = ArmState((0.3, 1.0), (0.0, 0.0), forward((0.3, 1.0)), (0.0, 0.0))


def test_the_reward_is_on_encoded_goals_and_may_ask_for_a_stop() -> None:
    goal = np.array([0.1, 0.1]) * POSITION_SCALE
    at = np.array([[0.1, 0.104], [0.1, 0.104], [0.1, 0.106]]) * POSITION_SCALE
    infos = [{"speed": 0.001}, {"speed": 0.05}, {"speed": 0.0}]
    plain, stop = ReachTrainingEnv(), ReachTrainingEnv(stop_speed=SETTLE_SPEED)
    try:
        assert plain.compute_reward(at, np.tile(goal, (3, 1)), infos).tolist() == [0, 0, -1]
        assert stop.compute_reward(at, np.tile(goal, (3, 1)), infos).tolist() == [0, -1, -1]
        assert stop.compute_reward(at[0], goal, infos[0]) == 0
        obs, info = plain.reset(seed=0, options={"goal": (0.1, 0.1)})
        np.testing.assert_allclose(obs["desired_goal"], goal, rtol=1e-6)
        assert plain.observation_space.contains(obs)
    finally:
        plain.close()
        stop.close()


def test_a_tiny_training_run_saves_a_policy_that_loads(tmp_path: Path) -> None:
    report = retrain_reacher_policy(tmp_path / "tiny.json", steps=300, seed=1, progress=False,
                                    reach_count=1, chain_count=1, settings=TINY)
    assert report.path == tmp_path / "tiny.json" and not report.passed
    controller = ReacherPolicyController.load(report.path)
    model, skill = load_reacher_policy(report.path)
    assert skill["steps"] == 300 and skill["observation"] == OBSERVATION_ID
    action = controller.act(observe(REST, (0.1, 0.1)))
    assert action.shape == (2,) and np.all(np.abs(action) <= 1)
    with pytest.raises(RefusingToOverwrite):
        retrain_reacher_policy(report.path, steps=300, progress=False)


def test_the_same_seed_trains_the_same_weights(tmp_path: Path) -> None:
    a = train_reacher_policy(250, seed=4, progress=False, settings=TINY)
    b = train_reacher_policy(250, seed=4, progress=False, settings=TINY)
    for (k, x), (_, y) in zip(a.policy.state_dict().items(), b.policy.state_dict().items(),
                              strict=True):
        assert torch.equal(x, y), k
    path = save_reacher_policy(a, tmp_path / "a.json", steps=250)
    with pytest.raises(InputError, match="observation is recorded"):
        save_reacher_policy(a, tmp_path / "b.json", observation="mine")
    assert check_policy_file(path) == path

