"""ltl2pddl as a unified-planning plugin.

``import ltl2pddl.up; ltl2pddl.up.register()`` adds to UP's factory the value-iteration
planner ``ltl2pddl-vi`` and the compiler ``ltl2pddl`` (kind
``CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING``, in place of UP's own remover)::

    with Compiler(name="ltl2pddl", problem_kind=problem.kind,
                  compilation_kind=CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING) as c:
        result = c.compile(problem, CompilationKind.TRAJECTORY_CONSTRAINTS_REMOVING)
    plan = planner_result.plan.replace_action_instances(result.map_back_action_instance)

``compile_instruction(problem, "F(...)")`` does the same for an LTL formula (its result's
``compiler_result()`` is UP's ``CompilerResult``).
"""

from __future__ import annotations

from typing import Any

from ltl2pddl.compile.instruction import InstructionProduct, compile_instruction

__all__ = ["InstructionProduct", "compile_instruction", "register"]

COMPILER = "ltl2pddl"


def register(environment: Any = None) -> None:
    """Add ``ltl2pddl-vi`` and the ``ltl2pddl`` compiler to UP's factory (of ``environment``,
    by default UP's global one); calling it again changes nothing."""
    from unified_planning.environment import get_environment

    from ltl2pddl.engines.vi.engine import register as register_vi

    register_vi()
    factory = (environment or get_environment()).factory
    if COMPILER not in factory.engines:
        factory.add_engine(COMPILER, "ltl2pddl.compile.up_compiler", "Ltl2pddlCompiler")
