"""unified-planning's own route for temporal goals: PDDL3 trajectory constraints.

UP compiles ``sometime`` / ``sometime-before`` / ``always`` constraints away with its
``TrajectoryConstraintsRemover``. That fragment expresses only some instructions; we
translate the ones it expresses *exactly*, so that the comparison with our product
compilation is about cost, not about different tasks:

* ``F p`` becomes ``sometime p``; a conjunction of such formulas becomes the set of
  constraints;
* ``G !p`` (under LTLf) becomes ``always (not p)``;
* a sequence ``F(a & F(b & ...))`` over atoms that no rule of the model ever deletes
  (``Visited``) is the same as "each atom at some point", since an atom that stays
  true once true is still true when the later ones come: it becomes ``sometime`` of
  each. Over atoms that can become false again (``On``) the order matters and PDDL3's
  ``sometime-before`` is not the same thing, so such formulas are refused.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom, State, Universe
from ltl2pddl.errors import InputError
from ltl2pddl.io.pddl_writer import build_export
from ltl2pddl.ltl.formula import Always, And, Eventually, Formula, Not, Prop


class NotExpressible(InputError):
    """The instruction lies outside what PDDL3 trajectory constraints express exactly."""


@dataclass(frozen=True)
class Pddl3Problem:
    with_constraints: Any
    compiled: Any
    compile_seconds: float
    sometime: tuple[Atom, ...]
    never: tuple[Atom, ...]

    @property
    def size(self) -> tuple[int, int]:
        """(actions, fluents) of the compiled problem."""
        return len(self.compiled.actions), len(self.compiled.fluents)


def constraints_of(formula: Formula, model: LearnedModel) -> tuple[list[Atom], list[Atom]]:
    """(atoms that must hold at some point, atoms that must never hold), or NotExpressible."""
    monotone = model.monotone_predicates()
    sometime: list[Atom] = []
    never: list[Atom] = []

    def visit(f: Formula) -> None:
        if isinstance(f, And):
            for part in f.operands:
                visit(part)
        elif isinstance(f, Always) and isinstance(f.operand, Not) and isinstance(
                f.operand.operand, Prop):
            never.append(f.operand.operand.atom)
        elif isinstance(f, Eventually):
            sometime.extend(_sequence_atoms(f.operand, monotone))
        else:
            raise NotExpressible(f"`{f}` has no exact PDDL3 trajectory-constraint form")

    visit(formula)
    return sometime, never


def _sequence_atoms(f: Formula, monotone: frozenset[str]) -> list[Atom]:
    if isinstance(f, Prop):
        return [f.atom]
    if (isinstance(f, And) and len(f.operands) == 2 and isinstance(f.operands[0], Prop)
            and isinstance(f.operands[1], Eventually)):
        head = f.operands[0].atom
        if head.predicate not in monotone:
            raise NotExpressible(
                f"the order in `F({f})` matters because {head.predicate} can become false "
                f"again; PDDL3's sometime-before does not say the same"
            )
        return [head, *_sequence_atoms(f.operands[1].operand, monotone)]
    raise NotExpressible(f"`F({f})` has no exact PDDL3 trajectory-constraint form")


def pddl3_problem(
    model: LearnedModel, universe: Universe, init: State, formula: Formula
) -> Pddl3Problem:
    """The domain with the instruction as trajectory constraints, and UP's compilation."""
    from unified_planning.engines import CompilationKind
    from unified_planning.engines.compilers.trajectory_constraints_remover import (
        TrajectoryConstraintsRemover,
    )
    from unified_planning.shortcuts import Always as UpAlways
    from unified_planning.shortcuts import Not as UpNot
    from unified_planning.shortcuts import Sometime

    sometime, never = constraints_of(formula, model)
    built = build_export(model, universe, init, goal=None, name="pddl3-route")
    problem = built.problem
    for atom in sometime:
        problem.add_trajectory_constraint(Sometime(built.ground(atom, "instruction")))
    for atom in never:
        problem.add_trajectory_constraint(UpAlways(UpNot(built.ground(atom, "instruction"))))
    started = time.perf_counter()
    result = TrajectoryConstraintsRemover().compile(
        problem, CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING
    )
    seconds = time.perf_counter() - started
    return Pddl3Problem(problem, result.problem, seconds, tuple(sometime), tuple(never))
