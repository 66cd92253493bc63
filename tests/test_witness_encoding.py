"""The witness encoding of ``F``/``&``/``|`` formulas (``compile.witness``): a trace has a
plan through the product exactly when the formula holds on one of its prefixes, and the
product stays linear in the formula with no step-by-step processing.

The domain forces one trace: action ``advance-i`` moves from position ``i`` to ``i+1``
and sets the propositions to the trace's next label. A plan can stop at any position, so
the product is solvable iff some prefix satisfies the formula (co-safe) - the question an
explicit search over the product answers without a planner, for hundreds of random
formulas and traces.
"""

from __future__ import annotations

import random
from collections import deque

import pytest
from unified_planning.model import Problem
from unified_planning.plans import ActionInstance
from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction

from ltl2pddl.compile.automaton import compile_automaton
from ltl2pddl.compile.witness import compile_witnesses
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom
from ltl2pddl.ltl import formula as ltl
from ltl2pddl.ltl.progression import ProgressionAutomaton, nnf
from ltl2pddl.ltl.terms import in_fragment, terms
from ltl2pddl.ltl.trace import holds_on_trace

PROPS = ("p", "q", "r", "s")


def _random_formula(rng: random.Random, depth: int) -> ltl.Formula:
    if depth == 0 or rng.random() < 0.25:
        atom = ltl.Prop(Atom(rng.choice(PROPS)))
        return ltl.Not(atom) if rng.random() < 0.2 else atom
    kind = rng.choice(("F", "F", "and", "or"))
    if kind == "F":
        return ltl.Eventually(_random_formula(rng, depth - 1))
    parts = tuple(_random_formula(rng, depth - 1) for _ in range(rng.choice((2, 2, 3))))
    return ltl.And(parts) if kind == "and" else ltl.Or(parts)


def _trace_problem(trace: list[frozenset[Atom]]) -> tuple[Problem, dict[Atom, object]]:
    problem = Problem("trace")
    props = {Atom(p): Fluent(p, BoolType()) for p in PROPS}
    at = [Fluent(f"pos{i}", BoolType()) for i in range(len(trace))]
    for f in [*props.values(), *at]:
        problem.add_fluent(f, default_initial_value=False)
    problem.set_initial_value(at[0](), True)
    for atom, f in props.items():
        problem.set_initial_value(f(), atom in trace[0])
    for i in range(len(trace) - 1):
        act = InstantaneousAction(f"advance{i}")
        act.add_precondition(at[i]())
        act.add_effect(at[i](), False)
        act.add_effect(at[i + 1](), True)
        for atom, f in props.items():
            act.add_effect(f(), atom in trace[i + 1])
        problem.add_action(act)
    return problem, {a: f() for a, f in props.items()}


def _solvable(problem: Problem) -> bool:
    """Breadth-first search over the product with UP's simulator."""
    from unified_planning.engines.sequential_simulator import UPSequentialSimulator

    simulator = UPSequentialSimulator(problem)
    if True:
        start = simulator.get_initial_state()
        seen = {start}
        queue = deque([start])
        while queue:
            state = queue.popleft()
            if simulator.is_goal(state):
                return True
            for action in problem.actions:
                instance = ActionInstance(action)
                if simulator.is_applicable(state, instance):
                    after = simulator.apply(state, instance)
                    if after is not None and after not in seen:
                        seen.add(after)
                        queue.append(after)
    return False


def test_terms_are_the_formula() -> None:
    """The normal form (a disjunction of terms, each a guard and what must follow from its
    earliest position) says of every prefix what the formula says."""
    rng = random.Random(0)
    compared = 0
    for _ in range(300):
        formula = nnf(_random_formula(rng, 3), "cosafe")
        if not in_fragment(formula):
            continue
        form = terms(formula)
        rebuilt = ltl.disj(*(ltl.conj(t.guard, *t.then) for t in form)) if form else ltl.FALSE
        for _ in range(10):
            trace = [frozenset(Atom(p) for p in PROPS if rng.random() < 0.3)
                     for _ in range(rng.randint(1, 5))]
            assert holds_on_trace(rebuilt, trace) == holds_on_trace(formula, trace), formula
            compared += 1
    assert compared > 2000


@pytest.mark.parametrize("seed", range(4))
def test_a_trace_has_a_plan_exactly_when_a_prefix_satisfies_the_formula(seed: int) -> None:
    rng = random.Random(seed)
    checked = 0
    while checked < 40:
        formula = _random_formula(rng, 3)
        automaton = ProgressionAutomaton(formula, "cosafe")
        if not in_fragment(automaton.normal):
            continue
        trace = [frozenset(Atom(p) for p in PROPS if rng.random() < 0.35)
                 for _ in range(rng.randint(1, 5))]
        problem, expressions = _trace_problem(trace)
        problem.add_goal(True)
        compiled = compile_automaton(problem, automaton, lambda a, _, e=expressions: e[a],
                                     keep_goal=False)
        assert "witnesses" in compiled.note  # not the staged encoding
        expected = any(automaton.accepts(trace[:k]) for k in range(1, len(trace) + 1))
        assert _solvable(compiled.problem) == expected, (formula, trace)
        checked += 1


def test_the_encoding_is_linear_in_the_formula() -> None:
    """64 ordered visits: one witness and one action each, nothing per step."""
    atoms = [ltl.Prop(Atom(f"v{i}")) for i in range(64)]
    formula: ltl.Formula = ltl.Eventually(atoms[-1])
    for atom in reversed(atoms[:-1]):
        formula = ltl.Eventually(ltl.And((atom, formula)))
    problem = Problem("visits")
    fluents = {a.atom: Fluent(a.atom.predicate, BoolType()) for a in atoms}
    for f in fluents.values():
        problem.add_fluent(f, default_initial_value=False)
    used: set[str] = set()

    def fresh(name: str) -> str:
        k = sum(1 for u in used if u.startswith(name))
        used.add(f"{name}_{k}")
        return f"{name}_{k}"

    encoding = compile_witnesses(problem, nnf(formula, "cosafe"), lambda a: fluents[a](),
                                fresh, lambda a: False)
    assert encoding is not None
    assert encoding.witnesses == 64 and len(encoding.actions) == 64
    assert encoding.fluents == 64


def test_a_formula_outside_the_fragment_gets_the_staged_encoding() -> None:
    p, q = ltl.Prop(Atom("p")), ltl.Prop(Atom("q"))
    for formula in (ltl.Until(p, q), ltl.Eventually(ltl.Next(q))):
        trace = [frozenset({Atom("p")}), frozenset({Atom("q")})]
        problem, expressions = _trace_problem(trace)
        compiled = compile_automaton(problem, ProgressionAutomaton(formula, "cosafe"),
                                     lambda a, _, e=expressions: e[a], keep_goal=False)
        assert "stage by stage" in compiled.note
        assert _solvable(compiled.problem)


def test_sixty_four_ordered_visits_parse_and_compile() -> None:
    """129 levels deep: within the parser's limit, and every stage after it walks the tree
    without a RecursionError (``bench formulas`` goes up to n = 64)."""
    names = [f"v{i}" for i in range(64)]
    text = f"F {names[-1]}"
    for name in reversed(names[:-1]):
        text = f"F({name} & {text})"
    formula = ltl.parse_formula(text)
    assert len(formula.atoms()) == 64
    trace = [frozenset({Atom("v0")})]
    problem, expressions = _trace_problem(trace)
    automaton = ProgressionAutomaton(formula, "cosafe")
    compiled = compile_automaton(problem, automaton, lambda a, _: expressions.get(a, False),
                                 keep_goal=False)
    assert "64 eventualities" in compiled.note


@pytest.mark.engines
def test_an_engine_that_reads_no_costs_plans_on_witnesses(room_model: LearnedModel) -> None:
    """The product's 0-cost witnesses come with a cost metric; pyperplan, satisficing and
    blind to costs, gets the problem without it (the plan is validated as always)."""
    from ltl2pddl.compile.product import compile_product
    from ltl2pddl.engines.solve import solve
    from ltl2pddl.io.plans import plan_to_ground_actions
    from ltl2pddl.ltl.formula import parse_formula
    from skills.room import RoomWorld

    world = RoomWorld()
    init = world.reset(seed=0)
    text = "F(At(r3) & F(At(r7) & F(At(r12) & F(At(r5) & F At(r9)))))"
    automaton = ProgressionAutomaton(parse_formula(text, world.universe), "cosafe")
    product = compile_product(room_model, world.universe, init, automaton)
    assert product.problem.quality_metrics  # the witnesses' prices
    result = solve(product.problem, "pyperplan", timeout=60)
    assert result.solved, result.message
    plan = plan_to_ground_actions(product.exported, result.plan)
    assert [a.args[1] for a in plan if a.args[1] in ("r3", "r7", "r12", "r5", "r9")][-1] == "r9"
