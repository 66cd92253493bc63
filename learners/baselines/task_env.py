"""An LTL task as an episodic RL environment over a world's high-level operators.

The RL baselines of Xu & Fekri (IJCNN 2022) act with the same skills our planner uses,
but learn no model of the world: they see the product of the automaton state ``z`` and
the symbolic state ``s = L(s)`` and are rewarded by the task alone. This module is that
product, seen as an episode:

* ``reset(seed) -> (z, s)``, where ``z = automaton.step(automaton.initial, L(s0))``: the
  automaton reads the first state's label before any action (the word convention of
  ``ltl2pddl.ltl.automaton``, the one ``ltl2pddl.execution.follow`` starts with);
* ``step(action)`` executes one operator in the world and returns a :class:`Transition`.
  A failed operator restored the world, and, as in ``follow``, it is no step of the
  trace: the automaton does not read it (``z2 == z``, ``s2 == s``);
* reward: ``goal_reward`` when ``z2`` is accepting, ``fail_reward`` when the operator
  failed, else 0 (:func:`task_reward`, shared with QRM's counterfactual rewards so both
  agree with the environment);
* the episode ends when ``z2`` is accepting or dead (outside ``live_states``: the task is
  decided, ``Transition.done``) or when ``max_steps`` operators were executed in it
  (``Transition.truncated``). The two are kept apart as gymnasium does: a learner must
  not treat running out of time as a terminal state (its target still bootstraps).

Step counting: ``env.steps`` counts every operator this environment ever executed,
whoever asked (training or evaluation). The learners count their own training steps
(``training_steps``) and ``evaluate`` returns the steps it used, so a caller that wants
the two apart reads those, or gives evaluation its own ``TaskEnv`` over its own world.

A ``TaskEnv`` keeps the episode in progress (``z``, ``s``, ``t``, ``over``), so it should
be the only one driving its world: give a second ``TaskEnv`` (for evaluation, say) its
own world.

``hidden`` predicates are left out of what the agent observes (e.g. ``Visited`` in Room,
which only ever grows and so makes almost every state new to a table); the automaton
still reads every atom it mentions, since a hidden predicate the formula mentions is
refused.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import Literal

from ltl2pddl.core.symbols import GroundAction, State
from ltl2pddl.core.world import SymbolicWorld
from ltl2pddl.errors import EngineError, InputError, UnknownName, expect_float, expect_int
from ltl2pddl.ltl.liveness import AutomatonLike, live_states

ActionSet = Literal["all", "local"]
ACTION_SETS: tuple[ActionSet, ...] = ("all", "local")

REDRAW_STRIDE = 7919
"""Seed stride between redraws of a start that already decides the task (as
``ltl2pddl.execution.follow.follow_tasks``)."""


@dataclass(frozen=True)
class Transition:
    """One operator executed in an episode: ``(z, s, a, r, z2, s2)`` and how it ended.

    ``done``: ``z2`` is accepting or dead, so nothing follows (targets are masked by it);
    ``truncated``: the episode's step budget ran out although the task is undecided.
    ``next_actions`` are the operators the agent may choose in ``s2`` (the targets' max
    runs over them). ``success`` is the world's verdict on the operator.
    """

    z: int
    s: State
    a: GroundAction
    r: float
    z2: int
    s2: State
    done: bool
    accepted: bool
    truncated: bool
    success: bool
    next_actions: tuple[GroundAction, ...]
    cost: float = 1.0

    @property
    def episode_over(self) -> bool:
        return self.done or self.truncated


def task_reward(accepted: bool, success: bool, goal_reward: float, fail_reward: float) -> float:
    """The task's reward for one operator: the goal reward on acceptance, the failure
    penalty for an operator the world refused, else 0."""
    if accepted:
        return goal_reward
    return fail_reward if not success else 0.0


class TaskEnv:
    """One LTL task in one world, as episodes of operator executions (module docstring)."""

    def __init__(
        self,
        world: SymbolicWorld,
        automaton: AutomatonLike,
        max_steps: int = 100,
        fail_reward: float = -0.1,
        goal_reward: float = 1.0,
        actions: ActionSet = "all",
        hidden: Collection[str] = (),
    ) -> None:
        if not isinstance(world, SymbolicWorld):
            raise InputError(f"TaskEnv: world must be a SymbolicWorld, got "
                             f"{type(world).__name__}")
        for name in ("initial", "accepting", "edges", "step"):
            if not hasattr(automaton, name):
                raise InputError(f"TaskEnv: automaton has no {name!r}; pass an Automaton "
                                 "from ltl2pddl.ltl.ltl_to_automaton")
        self.max_steps = expect_int(max_steps, "TaskEnv: max_steps", minimum=1)
        self.fail_reward = expect_float(fail_reward, "TaskEnv: fail_reward")
        self.goal_reward = expect_float(goal_reward, "TaskEnv: goal_reward")
        if actions not in ACTION_SETS:
            raise UnknownName(f"TaskEnv: unknown action set {actions!r}; use one of: "
                              f"{', '.join(ACTION_SETS)}")
        self.action_set: ActionSet = actions
        self.hidden = frozenset(_hidden(hidden, automaton))
        self.world = world
        self.automaton = automaton
        self.live = live_states(automaton)
        self._all = tuple(world.all_actions())
        self.steps = 0
        """Every operator this environment executed, training and evaluation alike."""
        self.episodes = 0
        """How many episodes were started (``reset`` calls)."""
        self.z = automaton.initial
        self.s: State = frozenset()
        self.t = 0
        """Operators executed in the current episode."""
        self.over = True
        """No episode is running: never reset, or the last one ended."""

    def decided(self, z: int) -> bool:
        """Is the task decided in automaton state ``z`` (accepted, or lost for good)?"""
        return z in self.automaton.accepting or z not in self.live

    def observe(self, labels: State) -> State:
        """What the agent sees of L(s): the labels without the hidden predicates."""
        if not self.hidden:
            return frozenset(labels)
        return frozenset(a for a in labels if a.predicate not in self.hidden)

    def reset(self, seed: int | None = None) -> tuple[int, State]:
        """Start an episode from ``world.reset(seed)``; ``(z0, s0)``. When the start already
        decides the task the episode is over at once (see :func:`reset_undecided`)."""
        self.s = self.observe(self.world.reset(seed=seed))
        self.z = self.automaton.step(self.automaton.initial, self.s)
        self.t = 0
        self.episodes += 1
        self.over = self.decided(self.z)
        return self.z, self.s

    def actions(self) -> tuple[GroundAction, ...]:
        """The operators the agent may choose now: every grounding the skills could
        attempt (``"all"``, what our random data collection draws from) or those from the
        current place only (``"local"``)."""
        if self.action_set == "all":
            return self._all
        return tuple(self.world.local_actions())

    def step(self, action: GroundAction) -> Transition:
        """Execute ``action`` once in the world and advance the automaton on success."""
        if self.over:
            raise InputError("TaskEnv.step: no episode is running; call reset first")
        outcome = self.world.execute(action)
        self.steps += 1
        self.t += 1
        s2 = self.observe(outcome.state)
        z2 = self.automaton.step(self.z, s2) if outcome.success else self.z
        accepted = z2 in self.automaton.accepting
        done = accepted or z2 not in self.live
        truncated = not done and self.t >= self.max_steps
        transition = Transition(
            z=self.z, s=self.s, a=action,
            r=task_reward(accepted, outcome.success, self.goal_reward, self.fail_reward),
            z2=z2, s2=s2, done=done, accepted=accepted, truncated=truncated,
            success=outcome.success, next_actions=self.actions(), cost=outcome.cost,
        )
        self.z, self.s = z2, s2
        self.over = transition.episode_over
        return transition


def reset_undecided(env: TaskEnv, seed: int, tries: int = 50) -> tuple[int, State, int]:
    """``env.reset`` from the first of ``seed, seed + 7919, seed + 2 * 7919, ...`` whose
    start does not already decide the task: a task that holds (or is lost) before the
    agent moves tests nothing, as ``follow_tasks`` says. ``(z0, s0, seed used)``.

    Raises EngineError when ``tries`` starts all decide it (a world with a fixed start
    where the task already holds: the task is trivial there).
    """
    seed = expect_int(seed, "reset_undecided: seed")
    tries = expect_int(tries, "reset_undecided: tries", minimum=1)
    for k in range(tries):
        start = seed + k * REDRAW_STRIDE
        z, s = env.reset(start)
        if not env.over:
            return z, s, start
    raise EngineError(f"the task is already decided at every one of {tries} starts tried "
                      f"from seed {seed}; it tests nothing in this world")


def _hidden(hidden: Collection[str], automaton: AutomatonLike) -> set[str]:
    """The hidden predicate names, refused when the automaton reads one of them."""
    if isinstance(hidden, str) or not all(isinstance(h, str) for h in hidden):
        raise InputError(f"TaskEnv: hidden must be a collection of predicate names, got "
                         f"{hidden!r}")
    read = {atom.predicate for _, guard, _ in automaton.edges for c in guard for atom, _ in c}
    clash = sorted(set(hidden) & read)
    if clash:
        raise InputError(f"TaskEnv: hidden predicate(s) {', '.join(clash)} appear in the "
                         "task's automaton, which must read them")
    return set(hidden)


__all__ = ["ACTION_SETS", "REDRAW_STRIDE", "ActionSet", "TaskEnv", "Transition",
           "reset_undecided", "task_reward"]
