"""Baseline 1 of Xu & Fekri (IJCNN 2022): tabular double Q-learning on the product.

The agent learns ``Q(z, s, op)`` over the automaton state ``z``, the symbolic state
``s`` and the grounded operator ``op``, from the task's reward alone: it knows nothing
of the automaton's transitions beyond what each step shows (the reward, the next ``z``
and whether the episode is decided). Every transition goes into the replay buffer, and
after every environment step minibatches from it are replayed (``common.py``).

Double Q-learning (van Hasselt, NeurIPS 2010) keeps two tables A and B. Each replayed
experience updates one of them, chosen by a fair coin from the learner's generator; for
A the target is::

    r + gamma * Q_B(z2, s2, argmax_a Q_A(z2, s2, a)) * (1 - done)

(B symmetrically): one table picks the best next operator, the other prices it, which
removes the max operator's overestimation when outcomes are noisy (skills that fail at
random). ``done`` is true when ``z2`` is accepting or dead; a truncated episode still
bootstraps. The greedy policy maximises ``Q_A + Q_B``, ties going to the first operator
in the environment's order, so it is deterministic.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar, Literal

from learners.baselines.common import Experience, TabularLearner, argmax
from learners.baselines.task_env import TaskEnv
from ltl2pddl.core.symbols import GroundAction, State
from ltl2pddl.errors import InputError

TableName = Literal["A", "B"]


class DoubleQLearning(TabularLearner):
    """Tabular double Q-learning over ``(z, s, op)``, with replay (module docstring)."""

    kind: ClassVar[str] = "double-q"
    table_names: ClassVar[tuple[str, ...]] = ("A", "B")

    def values(self, z: int, s: State, actions: Sequence[GroundAction]) -> list[float]:
        """``Q_A + Q_B`` for each action: what the greedy policy maximises."""
        sid = self.state_index.find(s)
        aids = self.action_index.ids(actions)
        a = self.tables["A"].values_id(z, sid, aids)
        b = self.tables["B"].values_id(z, sid, aids)
        return [x + y for x, y in zip(a, b, strict=True)]

    def q_value(self, z: int, s: State, action: GroundAction) -> float:
        """The estimate of ``Q(z, s, action)``: the mean of the two tables."""
        sid = self.state_index.find(s)
        return (self.tables["A"].get(z, sid, action) + self.tables["B"].get(z, sid, action)) / 2

    def learn(self, experience: Experience, env: TaskEnv) -> None:
        """Update A or B, by a fair coin."""
        self.update(experience, "A" if self.rng.random() < 0.5 else "B")

    def update(self, experience: Experience, table: TableName) -> None:
        """One double-Q update of ``table`` from ``experience``: the other table prices the
        next operator that ``table`` ranks best."""
        if table not in self.table_names:
            raise InputError(f"update: table must be 'A' or 'B', got {table!r}")
        chosen = self.tables[table]
        other = self.tables["B" if table == "A" else "A"]
        e = experience
        target = e.r
        if not e.done:
            aids = self.action_sets.ids[e.actions2]
            best = aids[argmax(chosen.values_id(e.z2, e.sid2, aids))]
            target += self.config.gamma * other.get_id(e.z2, e.sid2, best)
        chosen.update_id(e.z, e.sid, self.action_index.intern(e.action), target,
                         self.config.learning_rate)


__all__ = ["DoubleQLearning", "TableName"]
