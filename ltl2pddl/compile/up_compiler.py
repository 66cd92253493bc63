"""The instruction compilation as a unified-planning compiler (``name="ltl2pddl"``).

UP users remove PDDL3 trajectory constraints with ``Compiler(name=...,
compilation_kind=CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING)``; this engine answers to
the same kind, so swapping ours in for UP's ``TrajectoryConstraintsRemover`` is one name.
Unlike UP's remover it does not ground the problem: the constraints (and an LTL formula,
given as the engine's ``formula`` parameter) become an automaton compiled into the lifted
domain (``compile_instruction``). Its ``map_back_action_instance`` drops the automaton's
sync steps and gives the original problem's action instances.
"""

from __future__ import annotations

from typing import Any

import unified_planning.engines as engines
from unified_planning.engines.mixins.compiler import CompilationKind, CompilerMixin
from unified_planning.engines.results import CompilerResult
from unified_planning.model import ProblemKind
from unified_planning.model.problem_kind_versioning import LATEST_PROBLEM_KIND_VERSION

from ltl2pddl.errors import InputError

NAME = "ltl2pddl"

_SUPPORTED = {
    "set_problem_class": ("ACTION_BASED",),
    "set_typing": ("FLAT_TYPING", "HIERARCHICAL_TYPING"),
    "set_conditions_kind": ("NEGATIVE_CONDITIONS", "DISJUNCTIVE_CONDITIONS", "EQUALITIES",
                            "EXISTENTIAL_CONDITIONS", "UNIVERSAL_CONDITIONS"),
    "set_effects_kind": ("CONDITIONAL_EFFECTS", "FORALL_EFFECTS",
                         "STATIC_FLUENTS_IN_BOOLEAN_ASSIGNMENTS",
                         "FLUENTS_IN_BOOLEAN_ASSIGNMENTS"),
    "set_quality_metrics": ("ACTIONS_COST", "PLAN_LENGTH"),
    "set_actions_cost_kind": ("STATIC_FLUENTS_IN_ACTIONS_COST", "INT_NUMBERS_IN_ACTIONS_COST",
                              "REAL_NUMBERS_IN_ACTIONS_COST"),
    "set_constraints_kind": ("TRAJECTORY_CONSTRAINTS", "STATE_INVARIANTS"),
}
"""Classical planning, as ``io.up_problem.check_classical`` has it."""


class Ltl2pddlCompiler(engines.engine.Engine, CompilerMixin):
    """PDDL3 constraints, and an optional LTL ``formula``, compiled into the domain.

    Parameters (``Compiler(name="ltl2pddl", params={...})``): ``formula`` (text over the
    problem's atoms; default none, only the constraints), ``semantics`` (``cosafe`` or
    ``ltlf``), ``encoding`` (``auto``, ``single``, ``parallel``), ``keep_goal`` (default
    True).
    """

    def __init__(self, formula: str | None = None, semantics: str = "cosafe",
                 encoding: str = "auto", keep_goal: bool = True) -> None:
        engines.engine.Engine.__init__(self)
        CompilerMixin.__init__(self, CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING)
        self._formula = formula
        self._semantics = semantics
        self._encoding = encoding
        self._keep_goal = keep_goal

    @property
    def name(self) -> str:
        return NAME

    @staticmethod
    def supported_kind() -> ProblemKind:
        kind = ProblemKind(version=LATEST_PROBLEM_KIND_VERSION)
        for setter, features in _SUPPORTED.items():
            for feature in features:
                getattr(kind, setter)(feature)
        return kind

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return bool(problem_kind <= Ltl2pddlCompiler.supported_kind())

    @staticmethod
    def supports_compilation(compilation_kind: CompilationKind) -> bool:
        return compilation_kind == CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING

    @staticmethod
    def resulting_problem_kind(problem_kind: ProblemKind,
                               compilation_kind: CompilationKind | None = None) -> ProblemKind:
        kind = problem_kind.clone()
        kind.unset_constraints_kind("TRAJECTORY_CONSTRAINTS")
        kind.unset_constraints_kind("STATE_INVARIANTS")  # UP's name for `always`
        kind.set_conditions_kind("NEGATIVE_CONDITIONS")  # ¬sync-pending
        return kind

    def _compile(self, problem: Any, compilation_kind: CompilationKind) -> CompilerResult:
        from ltl2pddl.compile.instruction import compile_instruction

        if not problem.trajectory_constraints and self._formula is None:
            raise InputError(f"the ltl2pddl compiler has nothing to compile: problem "
                             f"{problem.name!r} has no trajectory constraints and no "
                             f"formula was given (params={{'formula': ...}})")
        product = compile_instruction(problem, self._formula, self._semantics, self._encoding,
                                      keep_goal=self._keep_goal)
        result: CompilerResult = product.compiler_result(NAME)
        return result
