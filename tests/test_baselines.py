"""The RL baselines: the task environment, double Q-learning and QRM.

The update rules are checked against optimal values computed by value iteration on a
line of cells (whose model the test knows), pinned to closed-form values; the settings
are chosen so that a wrong rule shows: ``initial_q`` is non-zero, so a missing terminal
mask adds the untouched value of an accepting state, and QRM's check uses experience from
one automaton state only, so a non-counterfactual update leaves the other untouched.
"""

from __future__ import annotations

import json
import random
import subprocess
import sys
from collections.abc import Sequence

import pytest

from learners.baselines import (
    QRM,
    DoubleQLearning,
    Method,
    Progress,
    TabularConfig,
    TabularLearner,
    TaskEnv,
    reset_undecided,
)
from ltl2pddl.core.symbols import (
    Atom,
    GroundAction,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    State,
    Universe,
)
from ltl2pddl.core.world import ExecutionResult, SymbolicWorld, WorldBase
from ltl2pddl.errors import EngineError, InputError, UnknownName
from ltl2pddl.ltl import Automaton, ltl_to_automaton, parse_formula
from ltl2pddl.ltl.liveness import live_states
from skills.room.layout import RoomLayout
from skills.room.world import RoomWorld

RIGHT, LEFT = GroundAction("Right"), GroundAction("Left")
GAMMA, GOAL, FAIL = 0.9, 1.0, -0.1


class Line(WorldBase):
    """Cells ``c0 .. c(n-1)`` in a row. ``Right`` and ``Left`` move one cell and fail,
    changing nothing, off either end. Episodes start in one of ``starts`` (by seed)."""

    def __init__(self, n: int = 4, starts: Sequence[int] = (0,)) -> None:
        signature = Signature(
            "line",
            predicates=(Predicate("At", ("cell",)),),
            operators=(OperatorSignature("Right"), OperatorSignature("Left")),
            type_parents=(("object", None), ("cell", "object")),
        )
        self.universe = Universe(signature, tuple(Object(f"c{i}", "cell") for i in range(n)))
        self.n, self.starts, self.at = n, tuple(starts), starts[0]

    @staticmethod
    def label(cell: int) -> State:
        return frozenset({Atom("At", (f"c{cell}",))})

    def successor(self, cell: int, action: GroundAction) -> int | None:
        """The model the learners do not have: where ``action`` leads, None if it fails."""
        nxt = cell + (1 if action == RIGHT else -1)
        return nxt if 0 <= nxt < self.n else None

    def reset(self, seed: int | None = None) -> State:
        self.at = random.Random(seed).choice(self.starts)
        return self.labels()

    def labels(self) -> State:
        return self.label(self.at)

    def local_actions(self) -> list[GroundAction]:
        return [RIGHT, LEFT]

    def all_actions(self) -> list[GroundAction]:
        return [RIGHT, LEFT]

    def execute(self, action: GroundAction) -> ExecutionResult:
        nxt = self.successor(self.at, action)
        if nxt is None:
            return ExecutionResult(self.labels(), False)
        self.at = nxt
        return ExecutionResult(self.labels(), True)


def automaton_of(world: SymbolicWorld, formula: str) -> Automaton:
    return ltl_to_automaton(parse_formula(formula, world.universe))


def optimal_q(world: Line, automaton: Automaton, gamma: float = GAMMA
              ) -> dict[tuple[int, int, GroundAction], float]:
    """``Q*(z, cell, a)`` for every undecided automaton state and every cell, by value
    iteration on the product (the world's model is known here), with the task's reward."""
    live = live_states(automaton)

    def decided(z: int) -> bool:
        return z in automaton.accepting or z not in live

    undecided = [z for z in automaton.states if not decided(z)]
    value = {(z, c): 0.0 for z in automaton.states for c in range(world.n)}
    q: dict[tuple[int, int, GroundAction], float] = {}
    for _ in range(500):
        for z in undecided:
            for cell in range(world.n):
                for action in (RIGHT, LEFT):
                    nxt = world.successor(cell, action)
                    if nxt is None:
                        z2, c2, r = z, cell, FAIL
                    else:
                        z2, c2 = automaton.step(z, world.label(nxt)), nxt
                        r = GOAL if z2 in automaton.accepting else 0.0
                    q[z, cell, action] = r + (0.0 if decided(z2) else gamma * value[z2, c2])
                value[z, cell] = max(q[z, cell, RIGHT], q[z, cell, LEFT])
    return q


def cell_of(state: State) -> int:
    (atom,) = [a for a in state if a.predicate == "At"]
    return int(atom.args[0][1:])


def entries(learner: TabularLearner, table: str) -> list[tuple[int, int, GroundAction, float]]:
    """``(z, cell, action, value)`` for every entry the table holds."""
    states = learner.state_index.states
    return [(z, cell_of(states[sid]), a, v) for z, sid, a, v in learner.tables[table].entries()]


EXPLORE = TabularConfig(gamma=GAMMA, learning_rate=0.5, epsilon_start=1.0, epsilon_end=1.0,
                        epsilon_decay_steps=0, buffer_size=2000, batch_size=16,
                        initial_q=0.5, seed=0)
"""Pure exploration (ε = 1), a non-zero initial value (so that a missing terminal mask
shows), and enough replay that a deterministic world's values converge exactly."""


# --------------------------------------------------------------------------------------------
# The environment


def test_env_rewards_failures_and_acceptance() -> None:
    world = Line(4)
    automaton = automaton_of(world, "F At(c2)")
    env = TaskEnv(world, automaton, max_steps=10)
    z0, s0 = env.reset(0)
    assert z0 == automaton.step(automaton.initial, s0) and cell_of(s0) == 0 and not env.over
    failed = env.step(LEFT)
    assert not failed.success and failed.r == FAIL and failed.z2 == z0 and failed.s2 == s0
    moved = env.step(RIGHT)
    assert moved.success and moved.r == 0.0 and not moved.done and not moved.truncated
    goal = env.step(RIGHT)
    assert goal.accepted and goal.done and goal.r == GOAL and env.over
    assert env.steps == 3 and goal.next_actions == (RIGHT, LEFT)
    with pytest.raises(InputError, match="reset first"):
        env.step(RIGHT)


def test_env_ends_on_a_dead_state_and_truncates() -> None:
    world = Line(4)
    dead = TaskEnv(world, automaton_of(world, "!At(c1) U At(c3)"))
    dead.reset(0)
    t = dead.step(RIGHT)
    assert t.done and not t.accepted and t.r == 0.0 and dead.over
    short = TaskEnv(world, automaton_of(world, "F At(c3)"), max_steps=2)
    short.reset(0)
    assert not short.step(RIGHT).episode_over
    t = short.step(RIGHT)
    assert t.truncated and not t.done and short.over


def test_reset_undecided_redraws_starts_where_the_task_holds() -> None:
    world = Line(4, starts=(0, 1, 2, 3))
    env = TaskEnv(world, automaton_of(world, "F At(c3)"))
    seed = next(k for k in range(100) if random.Random(k).choice(world.starts) == 3)
    env.reset(seed)
    assert env.over  # accepted before moving
    z, s, used = reset_undecided(env, seed)
    assert used != seed and cell_of(s) != 3 and not env.over
    fixed = Line(4, starts=(3,))
    with pytest.raises(EngineError, match="already decided"):
        reset_undecided(TaskEnv(fixed, automaton_of(fixed, "F At(c3)")), 0, tries=3)


def test_env_and_config_refuse_bad_settings() -> None:
    world = Line(4)
    automaton = automaton_of(world, "F At(c3)")
    with pytest.raises(InputError, match="max_steps"):
        TaskEnv(world, automaton, max_steps=0)
    with pytest.raises(UnknownName, match="'some'"):
        TaskEnv(world, automaton, actions="some")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="hidden predicate.*At"):
        TaskEnv(world, automaton, hidden=("At",))
    for bad in ({"gamma": 1.5}, {"learning_rate": 0.0}, {"batch_size": 0},
                {"epsilon_start": 0.1, "epsilon_end": 0.2}, {"seed": -1},
                {"initial_q": float("nan")}):
        name = next(iter(bad))
        with pytest.raises(InputError, match=name):
            TabularConfig(**bad)


# --------------------------------------------------------------------------------------------
# The update rules against Q*


def test_optimal_values_have_their_closed_form() -> None:
    world = Line(4)
    automaton = automaton_of(world, "F At(c3)")
    q = optimal_q(world, automaton)
    z = automaton.step(automaton.initial, world.label(0))
    assert q[z, 2, RIGHT] == pytest.approx(GOAL)
    assert q[z, 0, RIGHT] == pytest.approx(GAMMA**2)  # reward on the third step
    assert q[z, 1, LEFT] == pytest.approx(GAMMA**3)  # one step back, then three on
    assert q[z, 0, LEFT] == pytest.approx(FAIL + GAMMA**3)  # a failed step costs a step


@pytest.mark.parametrize("method", [DoubleQLearning, QRM])
def test_learned_values_match_the_optimal_ones(method: type[TabularLearner]) -> None:
    world = Line(4)
    automaton = automaton_of(world, "F At(c3)")
    learner = method(EXPLORE)
    learner.train(TaskEnv(world, automaton, max_steps=20), 3000)
    q = optimal_q(world, automaton)
    for table in learner.table_names:
        found = entries(learner, table)
        assert len(found) == 6  # one undecided automaton state, cells c0..c2, two operators
        for z, cell, action, value in found:
            assert value == pytest.approx(q[z, cell, action], abs=1e-6), (table, z, cell, action)


def test_double_q_prices_the_next_operator_with_the_other_table() -> None:
    world = Line(4)
    env = TaskEnv(world, automaton_of(world, "F At(c3)"))
    learner = DoubleQLearning(TabularConfig(gamma=0.5, learning_rate=1.0))
    env.reset(0)
    e = learner.remember(env.step(RIGHT))  # c0 -> c1
    a, b = learner.tables["A"], learner.tables["B"]
    for table, right, left in ((a, 1.0, 0.0), (b, 4.0, 10.0)):
        table.update(e.z2, e.sid2, RIGHT, right, 1.0)
        table.update(e.z2, e.sid2, LEFT, left, 1.0)
    learner.update(e, "A")  # A picks Right at c1, B prices it at 4 (not A's 1, not B's max 10)
    assert a.get(e.z, e.sid, RIGHT) == pytest.approx(0.5 * 4.0)
    learner.update(e, "B")  # B picks Left at c1, A prices it at 0
    assert b.get(e.z, e.sid, RIGHT) == pytest.approx(0.0)
    env.step(RIGHT)
    final = learner.remember(env.step(RIGHT))  # c2 -> c3: accepted, nothing follows
    a.update(final.z2, final.sid2, RIGHT, 7.0, 1.0)
    b.update(final.z2, final.sid2, RIGHT, 7.0, 1.0)
    learner.update(final, "A")
    assert a.get(final.z, final.sid, RIGHT) == pytest.approx(GOAL)


def test_qrm_learns_a_stage_it_never_was_in() -> None:
    """All experience is gathered before the first subgoal (``max_steps=1`` from starts
    other than it), yet QRM's table for the second stage has its optimal values.

    c0 is never left, so ``q(c0, .)`` keeps ``initial_q``; with 0, below the true values,
    that one unknown does not leak into the other entries through the max."""
    world = Line(5, starts=(1, 2, 3, 4))
    automaton = automaton_of(world, "F(At(c0) & F At(c4))")
    env = TaskEnv(world, automaton, max_steps=1)
    learner = QRM(TabularConfig(gamma=GAMMA, learning_rate=0.5, epsilon_start=1.0,
                                epsilon_end=1.0, epsilon_decay_steps=0, batch_size=16,
                                initial_q=0.0, seed=1))
    learner.train(env, 3000)
    first = automaton.step(automaton.initial, world.label(2))
    second = automaton.step(first, world.label(0))
    assert {e.z for e in learner.buffer.items} == {first} and second != first
    q = optimal_q(world, automaton)
    checked = 0
    for z, cell, action, value in entries(learner, "Q"):
        if z == second and (cell, action) != (1, LEFT):  # c1 -> c0: c0 was never left
            assert value == pytest.approx(q[z, cell, action], abs=1e-6), (cell, action)
            checked += 1
    assert checked == 7  # c1..c4 times two operators, but for c1's Left


# --------------------------------------------------------------------------------------------
# Room, reproducibility, continuation


def room_env(formula: str, max_steps: int = 30) -> TaskEnv:
    world = RoomWorld(RoomLayout.counterexample(), controller="bfs")
    return TaskEnv(world, automaton_of(world, formula), max_steps=max_steps)


ROOM = TabularConfig(epsilon_decay_steps=1000, seed=0)


@pytest.mark.parametrize("method", [DoubleQLearning, QRM])
def test_greedy_policy_solves_a_room_task(method: type[TabularLearner]) -> None:
    learner = method(ROOM)
    learner.train(room_env("F At(r2)"), 1500)
    result = learner.evaluate(room_env("F At(r2)"), episodes=3)
    assert result.success_rate == 1.0
    assert result.steps == 3 * 2  # r6 -> r3 -> r2, the shortest route


@pytest.mark.parametrize("method", [DoubleQLearning, QRM])
def test_same_seed_same_tables_and_evaluation(method: type[TabularLearner]) -> None:
    task = "F(At(r2) & F At(r9))"
    runs = []
    for seed in (3, 3, 4):
        learner = method(TabularConfig(epsilon_decay_steps=500, seed=seed))
        learner.train(room_env(task), 600)
        runs.append((learner.state_dict(), learner.evaluate(room_env(task), 3, seed=5)))
    assert runs[0] == runs[1]
    assert runs[0][0]["tables"] != runs[2][0]["tables"]


@pytest.mark.parametrize("method", [DoubleQLearning, QRM])
def test_continued_training_equals_uninterrupted(method: type[TabularLearner]) -> None:
    """Train 700 steps, or 310, save to JSON, restore into a new learner and train 390 more
    in the same environment (mid-episode at the split): the same state either way."""
    task = "F(At(r2) & F At(r9))"
    config = TabularConfig(epsilon_decay_steps=500, buffer_size=500, seed=2)
    whole = method(config)
    whole.train(room_env(task), 700)
    env = room_env(task)
    first = method(config)
    first.train(env, 310)
    assert not env.over  # the split falls inside an episode, which the second half continues
    saved = json.loads(json.dumps(first.state_dict()))
    resumed = method()
    resumed.load_state_dict(saved)
    assert resumed.state_dict() == first.state_dict()
    resumed.train(env, 390)
    assert resumed.state_dict() == whole.state_dict()
    with pytest.raises(InputError, match="not"):
        (QRM if method is DoubleQLearning else DoubleQLearning)().load_state_dict(saved)


def test_callback_checkpoints_stop_and_evaluation_learns_nothing() -> None:
    learner = DoubleQLearning(ROOM)
    assert isinstance(learner, Method) and isinstance(QRM(), Method)
    evaluation = room_env("F At(r2)")
    seen: list[Progress] = []

    def checkpoint(progress: Progress) -> bool:
        seen.append(progress)
        before = learner.state_dict()
        learner.evaluate(evaluation, 2)
        assert learner.state_dict() == before
        return progress.training_steps >= 600

    report = learner.train(room_env("F At(r2)"), 1000, checkpoint, every=200)
    assert [p.training_steps for p in seen] == [200, 400, 600]
    assert report.stopped and report.steps == 600 == learner.training_steps
    assert seen[-1].epsilon == pytest.approx(ROOM.epsilon(600))


def test_state_dicts_refuse_malformed_data() -> None:
    world = Line(4)
    learner = QRM(EXPLORE)
    learner.train(TaskEnv(world, automaton_of(world, "F At(c3)")), 50)
    saved = learner.state_dict()
    assert QRM.from_state_dict(saved).state_dict() == saved
    with pytest.raises(InputError, match="gama"):
        QRM().load_state_dict({**saved, "config": {**saved["config"], "gama": 0.5}})
    with pytest.raises(InputError, match="malformed operator"):
        QRM().load_state_dict({**saved, "action_sets": [["Right"]]})
    with pytest.raises(InputError, match="malformed qrm state"):
        QRM().load_state_dict({k: v for k, v in saved.items() if k != "buffer"})


def test_ltl2pddl_does_not_import_the_baselines() -> None:
    code = "import sys, ltl2pddl; assert 'learners.baselines' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)
