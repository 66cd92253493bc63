"""The Reacher world: visits are stops, precedences lock balls, skills obey the rules."""

from __future__ import annotations

import math
import random
from collections.abc import Iterator

import numpy as np
import pytest

from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.core.world import RenderedWorld, SymbolicWorld
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.errors import InputError, UnknownName
from skills.reacher import COLOURS, BallLayout, Precedences, reacher_successor
from skills.reacher.arm import MIN_REACH, REACH, ArmState, forward, inverse
from skills.reacher.controllers import IKPDController, make_controller
from skills.reacher.env import ReacherGoalEnv, observe, settled
from skills.reacher.layout import BALL_INNER, BALL_OUTER, MIN_SEPARATION, VISIT_RADIUS
from skills.reacher.render import pixel_of
from skills.reacher.symbols import at_atom, goal_colour, goto, reacher_universe, visited_atom
from skills.reacher.world import VISITED_RING, ReacherWorld

pytestmark = pytest.mark.pybullet


@pytest.fixture(scope="module")
def world() -> Iterator[ReacherWorld]:
    """One simulator for the module (seed 0's layout, the paper's precedences)."""
    w = ReacherWorld(seed=0, controller="ik")
    yield w
    w.close()


# A layout for sweeping over red: red on the x axis, the others well off the sweep's arc.
SWEEP = BallLayout((("red", (0.15, 0.0)), ("green", (-0.15, 0.0)), ("blue", (0.0, 0.15)),
                    ("yellow", (0.0, -0.15)), ("white", (-0.1, 0.1))))


def drive(world: ReacherWorld, goal: tuple[float, float], watch: tuple[float, float],
          steps: int = 240) -> float:
    """Run the IK + PD controller to ``goal`` through ``control_step``; the closest the
    fingertip came to ``watch`` on the way."""
    controller = IKPDController()
    state = world.arm.state()
    obs = observe(state, goal)
    controller.begin(obs)
    closest = math.dist(state.tip, watch)
    for _ in range(steps):
        state = world.control_step(controller.act(obs))
        obs = observe(state, goal)
        closest = min(closest, math.dist(state.tip, watch))
        if settled(state, goal):
            break
    assert settled(state, goal)
    return closest


# ---- the vocabulary -------------------------------------------------------------------


def test_signature_is_zero_ary_with_the_papers_names() -> None:
    universe = reacher_universe()
    sig = universe.signature
    assert universe.objects == ()
    assert {p.name for p in sig.predicates} == {
        "RedVisited", "GreenVisited", "BlueVisited", "YellowVisited", "WhiteVisited",
        "AtRed", "AtGreen", "AtBlue", "AtYellow", "AtWhite"}
    assert all(p.arity == 0 for p in sig.predicates)
    groundings = [g for op in sig.operators for g in universe.groundings(op)]
    assert groundings == [GroundAction(f"GoTo{c.title()}") for c in COLOURS]
    assert str(goto("red")) == "GoToRed()" and str(visited_atom("red")) == "RedVisited()"
    with pytest.raises(UnknownName, match=r"GoToPurple\(\).*GoToGreen\(\), GoToRed\(\)"):
        goal_colour(GroundAction("GoToPurple"))
    with pytest.raises(UnknownName, match="unknown reacher action GoToRed\\(x\\)"):
        goal_colour(GroundAction("GoToRed", ("x",)))


def test_analytic_ik_inverts_forward_kinematics() -> None:
    rng = random.Random(0)
    for _ in range(200):
        q = (rng.uniform(-math.pi, math.pi), rng.uniform(-2.9, 2.9))
        solution = inverse(forward(q), near=q)
        assert solution is not None
        assert np.allclose(solution, q, atol=1e-6)  # the nearer elbow is the one it came from
    assert inverse((0.3, 0.0)) is None and inverse((0.0, 0.0)) is None
    assert 0.017 < MIN_REACH < BALL_INNER < BALL_OUTER < REACH


# ---- labelling ------------------------------------------------------------------------


def test_a_visit_needs_a_stop() -> None:
    """Sweeping over red at speed registers nothing; stopping on it does."""
    with ReacherWorld(layout=SWEEP, precedences=Precedences.none(), controller="ik") as w:
        w.reset(0)
        red = SWEEP.position("red")
        r, before, after = math.hypot(*red), -0.6, 0.6
        start = inverse((r * math.cos(before), r * math.sin(before)))
        assert start is not None
        w.arm.set_joints(start)
        closest = drive(w, (r * math.cos(after), r * math.sin(after)), watch=red)
        assert closest < VISIT_RADIUS / 4  # it did pass right over red ...
        assert w.labels() == frozenset()  # ... at speed, so red was not visited
        w.arm.set_joints(inverse(red) or (0.0, 0.0))  # teleported onto red, at rest
        w.control_step((0.0, 0.0))
        assert w.labels() == {visited_atom("red"), at_atom("red")}


def test_visited_stays_and_at_ends_when_leaving(world: ReacherWorld) -> None:
    world.reset(1)
    red = world.execute(goto("red"))
    assert red.success and red.state == {visited_atom("red"), at_atom("red")}
    for _ in range(30):  # swing the shoulder away from red
        state = world.control_step((1.0, 0.0))
    assert math.dist(state.tip, world.layout.position("red")) > VISIT_RADIUS
    assert world.labels() == {visited_atom("red")}
    green = world.execute(goto("green"))
    assert green.success
    assert green.state == {visited_atom("red"), visited_atom("green"), at_atom("green")}
    blue = world.execute(goto("blue"))
    assert blue.state == {visited_atom(c) for c in ("red", "green", "blue")} | {at_atom("blue")}


class Spy:
    """The IK + PD controller, remembering where it last left the fingertip."""

    name = "spy"

    def __init__(self) -> None:
        self.inner = IKPDController()
        self.last: dict[str, np.ndarray] | None = None

    def begin(self, obs: dict[str, np.ndarray]) -> None:
        self.inner.begin(obs)

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        self.last = obs
        return self.inner.act(obs)


def test_a_locked_ball_registers_nothing_and_the_state_is_restored() -> None:
    spy = Spy()
    with ReacherWorld(seed=0, controller=spy) as w:
        w.reset(2)
        assert w.execute(goto("red")).success  # start from a ball: AtRed must survive too
        w.control_step((0.3, -0.2))  # and with the arm moving
        w.control_step((0.3, -0.2))
        before, arm_before = w.labels(), w.arm.state()
        steps_before = w.control_steps
        result = w.execute(goto("yellow"))  # yellow needs blue
        assert not result.success and result.cost > 0
        assert spy.last is not None  # the arm did stop on yellow ...
        assert math.dist(spy.last["achieved_goal"], w.layout.position("yellow")) < 0.006
        assert w.last_outcome == {visited_atom("red")}  # ... which registered nothing
        assert w.labels() == before == result.state
        assert w.arm.state() == arm_before  # positions and speeds, exactly
        assert w.control_steps == steps_before + result.cost
        assert w.stats["locked"] == 1
        assert w.execute(goto("blue")).success
        assert w.execute(goto("yellow")).success


def test_going_where_the_fingertip_is_fails_without_moving(world: ReacherWorld) -> None:
    world.reset(3)
    assert world.execute(goto("white")).success
    arm, labels = world.arm.state(), world.labels()
    again = world.execute(goto("white"))
    assert not again.success and again.cost == 0.0 and again.state == labels
    assert world.arm.state() == arm
    assert goto("white") not in world.local_actions() and len(world.local_actions()) == 4


def test_every_goto_succeeds_on_a_fixed_seed(world: ReacherWorld) -> None:
    world.reset(0)
    visited: set[str] = set()
    for colour in world.precedences.order():
        result = world.execute(goto(colour))
        visited.add(colour)
        assert result.success, colour
        assert result.state == {visited_atom(c) for c in visited} | {at_atom(colour)}
        assert 0 < result.cost < world.max_reach_steps
        assert settled(world.arm.state(), world.layout.position(colour))


# ---- precedences and layouts -----------------------------------------------------------


def test_default_precedences_are_the_papers_table() -> None:
    default = Precedences.default()
    assert set(default.edges) == {("red", "green"), ("blue", "yellow")}
    assert default == Precedences.of({"yellow": ["blue", "blue"], "green": ["red"]})
    assert not default.unlocked("green", []) and default.unlocked("green", ["red"])
    assert Precedences.none().order() == COLOURS
    with ReacherWorld(seed=0) as w:  # the world's defaults: the paper's table, learned skills
        assert w.precedences == default
        assert w.controller.name == "learned"


def is_acyclic(precedences: Precedences) -> bool:
    """Kahn's algorithm, independent of ``Precedences``' own check."""
    edges = set(precedences.edges)
    left = set(COLOURS)
    while left:
        free = [b for b in left if not any(after == b and before in left
                                           for before, after in edges)]
        if not free:
            return False
        left -= set(free)
    return True


def test_random_precedences_are_acyclic_and_reproducible() -> None:
    drawn = [Precedences.random(seed) for seed in range(100)]
    assert drawn == [Precedences.random(seed) for seed in range(100)]
    assert all(is_acyclic(d) for d in drawn)
    assert len(set(drawn)) > 50
    assert sum(len(d.edges) for d in drawn) > 100  # not all empty
    chain = Precedences.random(3, edge_probability=1.0)
    assert len(chain.edges) == 10 and is_acyclic(chain)
    assert Precedences.random(3, edge_probability=0.0) == Precedences.none()
    for d in drawn[:20]:
        order = d.order()
        assert sorted(order) == sorted(COLOURS)
        assert all(d.unlocked(b, order[:i]) for i, b in enumerate(order))


def test_bad_precedences_are_refused_with_their_names() -> None:
    with pytest.raises(UnknownName, match="'purple'.*green, red, blue, yellow, white"):
        Precedences.of({"purple": ["red"]})
    with pytest.raises(UnknownName, match="'pink' required by green"):
        Precedences.of({"green": ["pink"]})
    with pytest.raises(InputError, match="cycle: green -> red -> green"):
        Precedences.of({"red": ["green"], "green": ["red"]})
    with pytest.raises(InputError, match="cycle: blue -> yellow -> white -> blue"):
        Precedences.of({"blue": ["yellow"], "yellow": ["white"], "white": ["blue"]})
    with pytest.raises(InputError, match="cycle: red -> red"):
        Precedences.of({"red": ["red"]})
    with pytest.raises(InputError, match="list of colours, got the string 'red'"):
        Precedences.of({"green": "red"})
    with pytest.raises(InputError, match="edge_probability"):
        Precedences.random(0, edge_probability=1.5)


def test_layouts_are_seeded_and_validated() -> None:
    layout = BallLayout.random(4)
    assert layout == BallLayout.random(4) != BallLayout.random(5)
    points = [xy for _, xy in layout.positions]
    assert all(BALL_INNER <= math.hypot(*xy) <= BALL_OUTER for xy in points)
    assert min(math.dist(a, b) for i, a in enumerate(points) for b in points[i + 1:]) \
        >= MIN_SEPARATION
    good = dict(SWEEP.positions)
    with pytest.raises(InputError, match="the red and white balls are 0.010 m apart"):
        BallLayout(tuple({**good, "white": (0.15, 0.01)}.items()))
    with pytest.raises(InputError, match="the blue ball at .* 0.200 m from the shoulder"):
        BallLayout(tuple({**good, "blue": (0.0, 0.2)}.items()))
    with pytest.raises(InputError, match="no position for white"):
        BallLayout(tuple((c, xy) for c, xy in good.items() if c != "white"))
    with pytest.raises(UnknownName, match="'pink'"):
        BallLayout((*SWEEP.positions, ("pink", (0.1, 0.1))))


# ---- the world as a whole ----------------------------------------------------------------


def test_seeds_make_runs_reproducible() -> None:
    plan = [goto(c) for c in ("green", "red", "green", "white", "yellow", "blue", "yellow")]
    runs = []
    for _ in range(2):
        with ReacherWorld(seed=3, controller="ik") as w:
            w.reset(11)
            start = w.arm.state()
            results = [w.execute(a) for a in plan]
            runs.append((w.layout, start, results, w.arm.state()))
    assert runs[0] == runs[1]
    assert [r.success for r in runs[0][2]] == [False, True, True, True, False, True, True]
    with ReacherWorld(seed=4, controller="ik") as other:
        assert other.layout != runs[0][0]
        other.reset(11)
        starts = {other.arm.state().q}
        other.reset(12)
        starts.add(other.arm.state().q)
        assert len(starts) == 2


def test_random_walk_respects_the_precedences(world: ReacherWorld) -> None:
    assert isinstance(world, SymbolicWorld) and isinstance(world, RenderedWorld)
    data = collect_dataset(world, trajectories=5, max_steps=20, seed=0)
    transitions = data.transitions
    assert len(transitions) == 100
    outcomes = {"success": 0, "locked": 0, "there": 0}
    for t in transitions:
        want = reacher_successor(t.state, t.action, world.precedences)
        assert t.next_state == (t.state if want is None else want), t
        colour = goal_colour(t.action)
        if want is not None:
            outcomes["success"] += 1
            assert t.cost is not None and t.cost > 0
        elif at_atom(colour) in t.state:
            outcomes["there"] += 1
        else:
            outcomes["locked"] += 1
            assert not world.precedences.unlocked(
                colour, {c for c in COLOURS if visited_atom(c) in t.state})
    assert outcomes["success"] > 50 and outcomes["locked"] > 0 and outcomes["there"] > 0


def test_render_dims_locked_balls() -> None:
    with ReacherWorld(layout=SWEEP, controller="ik") as w:
        w.reset(0)

        def green_pixel() -> np.ndarray:
            image = w.render(160, 160)
            assert image.shape == (160, 160, 3) and image.dtype == np.uint8
            row, col = pixel_of(SWEEP.position("green"), 160, 160)
            return image[row - 1:row + 2, col - 1:col + 2].reshape(-1, 3).mean(axis=0)

        locked = green_pixel()
        assert w.execute(goto("red")).success
        unlocked = green_pixel()
        assert unlocked[1] > locked[1] + 40  # green, bright once red is visited
        assert unlocked[1] > 1.5 * max(unlocked[0], unlocked[2])
        image = w.render(160, 160)  # visited red is ringed in white, unvisited green not
        for colour, ringed in (("red", True), ("green", False)):
            x, y = SWEEP.position(colour)
            row, col = pixel_of((x, y + VISITED_RING), 160, 160)
            assert (image[row - 1:row + 2, col - 1:col + 2] == 255).all(axis=2).any() == ringed
        frames: list[np.ndarray] = []
        w.recorder = frames.append
        assert w.execute(goto("green")).success
        assert frames and frames[0].shape == (320, 320, 3)


def test_worlds_coexist_and_close_is_idempotent() -> None:
    first, second = ReacherWorld(seed=1, controller="ik"), ReacherWorld(seed=2, controller="ik")
    first.close()
    first.close()
    second.reset(0)
    assert second.execute(goto("white")).success
    second.close()
    second.close()
    with pytest.raises(UnknownName,
                       match="unknown reacher controller 'sac'; choose one of learned, ik"):
        make_controller("sac")
    with pytest.raises(InputError, match="seed"):
        ReacherWorld(seed=-1)


# ---- the low level -----------------------------------------------------------------------


def test_the_goal_env_passes_check_env_and_the_controller_reaches_in_it() -> None:
    from gymnasium.utils.env_checker import check_env

    env = ReacherGoalEnv()
    try:
        check_env(env, skip_render_check=True)
        obs, _ = env.reset(seed=0)
        assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
        again, _ = env.reset(seed=0)
        assert all(np.array_equal(obs[k], again[k]) for k in obs)
        batch = env.compute_reward(np.zeros((4, 2)), np.array([[0, 0], [0.005, 0], [0.02, 0],
                                                               [0.1, 0.1]]), {})
        assert batch.tolist() == [0.0, 0.0, -1.0, -1.0]
        for seed in range(5):
            obs, info = env.reset(seed=seed)
            controller = IKPDController()
            controller.begin(obs)
            done = False
            while not done:
                obs, reward, terminated, truncated, info = env.step(controller.act(obs))
                done = terminated or truncated
            assert info["is_success"] and reward == 0.0
    finally:
        env.close()
        env.close()
    state = ArmState((0.0, 0.0), (0.0, 0.0), (0.21, 0.0), (0.0, 0.0))
    assert env.observation_space["observation"].contains(observe(state, (0.1, 0.1))
                                                         ["observation"])
