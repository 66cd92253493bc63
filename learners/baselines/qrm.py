"""Baseline 2 of Xu & Fekri (IJCNN 2022): Q-learning for reward machines (QRM).

Icarte et al. (ICML 2018) keep one table ``q_z(s, op)`` per automaton state ``z`` and
use what a reward machine knows that a plain learner does not: the automaton's
transitions. Any experience ``(s, op, s')`` can be replayed *counterfactually* for every
automaton state ``z``, as if the agent had been in ``z`` when it happened::

    z' = step(z, L(s'))   (z' = z when the operator failed: the world did not change,
                           and, as in ``follow``, the automaton reads no failed step)
    r  = task_reward(z' accepting, success)
    q_z(s, op) <- q_z(s, op) + alpha * (r + gamma * max_a q_{z'}(s', a) * (1 - done') - q_z(s, op))

where ``done'`` says ``z'`` is accepting or dead (the bootstrap is 0 there). So one walk
through the world teaches every stage of the task at once, also stages the agent never
reached. Greedy execution follows ``q_{z}`` of the current automaton state.

Experiences come from the same replay buffer as double Q-learning's (``common.py``):
each replayed experience is applied to every automaton state the episode can be in
(those reachable from ``initial`` in at least one step, minus accepting and dead ones,
whose values are 0 by definition). The ``z`` the agent was actually in is not used.
Single (not double) Q-learning, as in the QRM paper.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

from learners.baselines.common import Experience, TabularLearner
from learners.baselines.task_env import TaskEnv, task_reward
from ltl2pddl.core.symbols import GroundAction, State


class RewardMachine:
    """A task's automaton as QRM replays it: the states to learn and, for an experience's
    next state, each one's successor and reward (memoised)."""

    def __init__(self, env: TaskEnv) -> None:
        self.env = env
        self.automaton = env.automaton
        self.states = tuple(q for q in _reachable_after_one_step(env) if not env.decided(q))
        """The automaton states learned, in ascending order."""
        self._replays: dict[tuple[int, bool], tuple[tuple[int, int, float, bool], ...]] = {}

    def replays(self, sid2: int, s2: State, success: bool
                ) -> tuple[tuple[int, int, float, bool], ...]:
        """``(z, z', reward, z' undecided)`` for every learned ``z``, of an experience
        ending in ``s2`` (state number ``sid2``): all a replay needs of the automaton,
        memoised, since it depends on nothing else."""
        key = (sid2, success)
        found = self._replays.get(key)
        if found is None:
            env, replays = self.env, []
            for z in self.states:
                z2 = self.automaton.step(z, s2) if success else z
                reward = task_reward(z2 in self.automaton.accepting, success,
                                     env.goal_reward, env.fail_reward)
                replays.append((z, z2, reward, not env.decided(z2)))
            found = self._replays[key] = tuple(replays)
        return found


def _reachable_after_one_step(env: TaskEnv) -> list[int]:
    """The automaton states some non-empty word leads to from ``initial``."""
    out: dict[int, set[int]] = {}
    for src, guard, dst in env.automaton.edges:
        if guard:
            out.setdefault(src, set()).add(dst)
    seen: set[int] = set()
    frontier = sorted(out.get(env.automaton.initial, ()))
    while frontier:
        q = frontier.pop()
        if q not in seen:
            seen.add(q)
            frontier.extend(out.get(q, ()))
    return sorted(seen)


class QRM(TabularLearner):
    """One table per automaton state, every experience replayed for every one of them."""

    kind: ClassVar[str] = "qrm"
    table_names: ClassVar[tuple[str, ...]] = ("Q",)
    _machine: RewardMachine | None = None

    def _fresh(self) -> None:
        super()._fresh()
        self._machine = None

    def bind(self, env: TaskEnv) -> None:
        """Read the automaton of ``env`` (again only when the environment changed)."""
        if self._machine is None or self._machine.env is not env:
            self._machine = RewardMachine(env)

    def values(self, z: int, s: State, actions: Sequence[GroundAction]) -> list[float]:
        """``q_z(s, a)`` for each action."""
        return self.tables["Q"].values(z, self.state_index.find(s), actions)

    def q_value(self, z: int, s: State, action: GroundAction) -> float:
        """``q_z(s, action)``."""
        return self.tables["Q"].get(z, self.state_index.find(s), action)

    def learn(self, experience: Experience, env: TaskEnv) -> None:
        self.update(experience, env)

    def update(self, experience: Experience, env: TaskEnv) -> None:
        """Replay ``experience`` for every automaton state (module docstring).

        The inner loop of the whole baseline (a batch of 32 replays per operator, each for
        every automaton state), so ``QTable.values_id``/``update_id`` are inlined here; the
        arithmetic, and its order, are theirs."""
        self.bind(env)
        assert self._machine is not None
        e = experience
        rows, initial = self.tables["Q"].rows, self.tables["Q"].initial
        gamma, rate = self.config.gamma, self.config.learning_rate
        sid, sid2 = e.sid, e.sid2
        aids = self.action_sets.ids[e.actions2]
        aid = self.action_index.intern(e.action)
        for z, z2, reward, live in self._machine.replays(sid2, self.state_index.states[sid2],
                                                         e.success):
            target = reward
            if live:
                row = rows.get((z2, sid2))
                target += gamma * max([initial] * len(aids) if row is None
                                      else [row.get(a, initial) for a in aids])
            row = rows.setdefault((z, sid), {})
            old = row.get(aid, initial)
            row[aid] = old + rate * (target - old)


__all__ = ["QRM", "RewardMachine"]
