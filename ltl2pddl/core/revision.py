"""A model revised on one operator from what execution showed: the new model and what changed.

Learning while acting (``execution.follow`` with an adapter) relearns one operator at a
time when the world contradicts the model. A user wants to see what the robot learned
from bumping into the world ("pass: + ¬locked(k), from 1 failed attempt"), and a run that
saves the adapted model must say which transitions changed it; both read a ``Revision``.
It lives in the core because the learner makes it and the executor and the app read it.
"""

from __future__ import annotations

from dataclasses import dataclass

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import Literal, Rule
from ltl2pddl.core.symbols import Transition


@dataclass(frozen=True)
class RuleChange:
    """How one rule of the operator differs before and after; a rule with no counterpart
    (an effect seen for the first time, or one no longer learned) is ``new`` or ``removed``."""

    rule: str
    added: tuple[Literal, ...] = ()
    dropped: tuple[Literal, ...] = ()
    new: bool = False
    removed: bool = False

    def __str__(self) -> str:
        if self.new:
            return f"new rule {self.rule}"
        if self.removed:
            return f"rule {self.rule} dropped"
        return ", ".join([f"+ {lit}" for lit in self.added] + [f"- {lit}" for lit in self.dropped])


@dataclass(frozen=True)
class Revision:
    """``model`` is the old one with ``operator``'s rules relearned from all the data.

    ``evidence`` are the executed transitions of the operator that the old model did not
    predict (what triggered the revision); ``unexplained`` counts the operator's
    transitions, old and new, whose successor the new rules give no probability: 0 when
    the relearned rules still explain everything seen (the learner's own check against
    forgetting), more only where the data contradict themselves (a skill that failed
    unreported)."""

    operator: str
    model: LearnedModel
    changes: tuple[RuleChange, ...]
    evidence: tuple[Transition, ...]
    transitions: int
    unexplained: int
    seconds: float
    warm: bool
    """True when the old rules, minimally changed, fit all the data and the network did
    not have to be trained again."""

    @property
    def changed(self) -> bool:
        return bool(self.changes)

    @property
    def failures(self) -> int:
        """Failed attempts among the evidence (the world refused what the model allowed)."""
        return sum(not t.changed for t in self.evidence)

    def describe(self) -> str:
        """One line: ``pass: + ¬locked(k), from 1 failed attempt``."""
        what = "; ".join(str(c) for c in self.changes) or "no change to the rules"
        failed = self.failures
        others = len(self.evidence) - failed
        causes = [_count(failed, "failed attempt")] if failed else []
        causes += [_count(others, "unexpected outcome")] if others else []
        line = f"{self.operator}: {what}, from {' and '.join(causes) or 'no surprise'}"
        if self.unexplained:
            line += (f" ({self.unexplained} of the operator's {self.transitions} transitions "
                     "still unexplained)")
        return line


def rule_changes(operator: str, old: tuple[Rule, ...], new: tuple[Rule, ...]
                 ) -> tuple[RuleChange, ...]:
    """The differences between ``old`` and ``new`` rules of ``operator``, each new rule
    compared with the old one of the same effects (and parameters), where there is one."""
    def key(rule: Rule) -> tuple[object, ...]:
        return (rule.parameters, frozenset(o.effect for o in rule.outcomes))

    before = {key(r): r for r in old if r.operator == operator}
    after = {key(r): r for r in new if r.operator == operator}
    changes: list[RuleChange] = []
    for k, rule in after.items():
        was = before.get(k)
        if was is None:
            changes.append(RuleChange(rule.name, new=True))
            continue
        added = tuple(lit for lit in rule.precondition if lit not in was.precondition)
        dropped = tuple(lit for lit in was.precondition if lit not in rule.precondition)
        if added or dropped:
            changes.append(RuleChange(rule.name, added, dropped))
    changes += [RuleChange(r.name, removed=True) for k, r in before.items() if k not in after]
    return tuple(changes)


def _count(n: int, what: str) -> str:
    return f"{n} {what}" + ("" if n == 1 else "s")
