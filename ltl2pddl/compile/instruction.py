"""An LTL instruction (and a problem's PDDL3 constraints) compiled into a user's PDDL problem.

``compile_instruction(problem, "F(car-at(car1,port2) & F aboard(car2))")`` is the whole
front end for a classical planning user: the problem is checked to be classical (features
outside it named by their PDDL requirement), the formula is parsed against the problem's
own ground atoms (PDDL names, matched ignoring case), its automaton built by Spot, and
compiled by the one product compiler (``compile_automaton``). The problem's goal stays a
condition on the final state unless ``keep_goal=False``.

PDDL3 trajectory constraints (``(:constraints ...)``) are instructions too: each becomes an
LTLf formula over the same atoms (``ltl2pddl.compile.constraints``), conjoined with the
user's formula, and the product carries them instead of the constraints. Since ``always``
constrains every state of the plan, a problem with constraints is compiled under LTLf
semantics (a co-safe formula beside them reads the same on the plan's finite trace).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from unified_planning.model import Problem
from unified_planning.plans import SequentialPlan

from ltl2pddl.compile.automaton import CompiledAutomaton, compile_automaton
from ltl2pddl.core.symbols import Atom
from ltl2pddl.errors import ArgumentTypeError, InputError, expect_float, expect_type, kind_of
from ltl2pddl.io.up_problem import ProblemAtoms, check_classical, problem_atoms
from ltl2pddl.ltl.formula import (
    Formula,
    FormulaAtomError,
    Semantics,
    _parse_formula,
    check_cosafe,
    check_semantics,
    check_tree,
    conj,
)
from ltl2pddl.ltl.liveness import AutomatonLike

__all__ = ["InstructionProduct", "compile_instruction", "instruction_atoms"]


@dataclass(frozen=True)
class InstructionProduct:
    """A compiled instruction: the product problem, how plans map back, and what it means."""

    compiled: CompiledAutomaton
    formula: Formula
    """The whole instruction the automaton reads: the user's formula and the constraints."""
    semantics: Semantics
    atoms: ProblemAtoms = field(repr=False)
    user_formula: Formula | None = None
    constraints: Formula | None = None
    """The problem's PDDL3 constraints as one LTLf formula (None when it has none)."""
    constraint_texts: tuple[str, ...] = ()

    @property
    def problem(self) -> Problem:
        """The product problem, for any UP engine."""
        return self.compiled.problem

    @property
    def original(self) -> Problem:
        return self.compiled.original

    @property
    def automaton(self) -> AutomatonLike:
        return self.compiled.automaton

    @property
    def map_back_action_instance(self) -> Any:
        return self.compiled.map_back_action_instance

    def map_back_plan(self, plan: SequentialPlan) -> SequentialPlan:
        return self.compiled.map_back_plan(plan)

    def compiler_result(self, engine_name: str = "ltl2pddl") -> Any:
        return self.compiled.compiler_result(engine_name)


def instruction_atoms(problem: Problem) -> ProblemAtoms:
    """The atoms an instruction over ``problem`` may use (after the classical check)."""
    return problem_atoms(check_classical(problem))


def compile_instruction(
    problem: Problem,
    formula: str | Formula | None,
    semantics: str = "cosafe",
    encoding: str = "auto",
    *,
    keep_goal: bool = True,
    constraints: bool = True,
    start: int | None = None,
    deadline: float | None = None,
    seconds: float | None = None,
) -> InstructionProduct:
    """The product of ``problem`` with the instruction ``formula`` (text or a tree over the
    problem's atoms) and, with ``constraints``, the problem's own PDDL3 constraints.

    ``encoding`` is ``auto``, ``single``, ``parallel`` or ``linear``
    (``instruction_automaton``: ``linear`` is linear in the formula, by witnesses for a
    formula of ``F``, ``&``, ``|`` and literals, ``compile.witness``, and by stages for the
    rest, ``compile.linear``);
    ``keep_goal=False`` drops the problem's goal; ``start`` is an automaton state that has
    read the initial label already (replanning); ``deadline`` (``time.monotonic()``) stops a
    compilation that runs past it; ``seconds`` bounds Spot's translation.

    The arguments are checked here, once: what this calls (the parser, the automaton's
    construction, the product compiler) trusts them.
    """
    from ltl2pddl.ltl.conjunction import _instruction_automaton, check_encoding

    atoms = instruction_atoms(problem)
    reading: Semantics = check_semantics(semantics, "compile_instruction: semantics")
    expect_type(keep_goal, bool, "compile_instruction: keep_goal")
    if deadline is not None:
        deadline = expect_float(deadline, "compile_instruction: deadline")
    if seconds is not None:
        seconds = expect_float(seconds, "compile_instruction: seconds", above=0)
    check_encoding(encoding)
    constraint_formula, texts = _constraints(problem) if constraints else (None, ())
    if constraint_formula is not None:
        reading = "ltlf"
    user = _user_formula(formula, atoms, reading)
    parts = [f for f in (user, constraint_formula) if f is not None]
    if not parts:
        raise InputError(f"nothing to compile: give a formula (problem {problem.name!r} has "
                         f"no PDDL3 constraints)")
    whole = conj(*parts)
    automaton = _instruction_automaton(whole, reading, encoding, seconds)
    compiled = compile_automaton(problem, automaton, atoms.resolve, start=start,
                                 keep_goal=keep_goal, deadline=deadline)
    compiled.problem.clear_trajectory_constraints()
    return InstructionProduct(compiled, whole, reading, atoms, user, constraint_formula,
                              texts)


def _user_formula(formula: str | Formula | None, atoms: ProblemAtoms,
                  semantics: Semantics) -> Formula | None:
    """The user's formula over the problem's atoms: parsed (errors with the position), or a
    tree built in code, whose atoms are respelled and checked one by one; either way
    co-safe under ``"cosafe"``, as ``instruction_automaton`` takes it."""
    if formula is None:
        return None
    if isinstance(formula, str):
        return _parse_formula(formula, atoms.universe, semantics, atoms.canonical)
    if not isinstance(formula, Formula):
        raise ArgumentTypeError(f"compile_instruction: formula must be a str, a Formula or "
                                f"None; got {kind_of(formula)}")
    check_tree(formula, "compile_instruction: formula")
    respelled = _respelled(formula, atoms)
    if semantics == "cosafe":
        check_cosafe(respelled)
    return respelled


def _respelled(formula: Formula, atoms: ProblemAtoms) -> Formula:
    """``formula`` with each atom in the problem's spelling; an unknown one is refused."""
    mapping: dict[Atom, Atom] = {}
    for atom in formula.atoms():
        canonical = atoms.canonical(atom)
        try:
            atoms.resolve(canonical, "compile_instruction: formula")
        except InputError as error:
            raise FormulaAtomError(str(formula), 0, str(error)) from None
        mapping[atom] = canonical
    if all(a == b for a, b in mapping.items()):
        return formula
    return _rename(formula, mapping)


def _rename(formula: Formula, mapping: dict[Atom, Atom]) -> Formula:
    """A copy of the tree with its atoms renamed (the tree's classes rebuilt field by field)."""
    import dataclasses

    from ltl2pddl.ltl.formula import Prop

    if isinstance(formula, Prop):
        return Prop(mapping.get(formula.atom, formula.atom))
    changes: dict[str, Any] = {}
    node: Any = formula  # every node class is a frozen dataclass
    for item in dataclasses.fields(node):
        value = getattr(formula, item.name)
        if isinstance(value, Formula):
            changes[item.name] = _rename(value, mapping)
        elif isinstance(value, tuple) and value and isinstance(value[0], Formula):
            changes[item.name] = tuple(_rename(v, mapping) for v in value)
    return dataclasses.replace(node, **changes) if changes else formula


def _constraints(problem: Problem) -> tuple[Formula | None, tuple[str, ...]]:
    """The problem's PDDL3 constraints as one LTLf formula, and as text for messages."""
    if not problem.trajectory_constraints:
        return None, ()
    from ltl2pddl.compile.constraints import constraint_texts, constraints_formula

    return constraints_formula(problem), tuple(constraint_texts(problem))
