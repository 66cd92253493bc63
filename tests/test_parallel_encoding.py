"""Top-level conjuncts compiled as automata run side by side: the same language as the
single automaton, a product that grows with the number of conjuncts instead of 2^n, and
plans as short as BFS over the explicit product finds."""

from __future__ import annotations

import random

import pytest

from ltl2pddl.app.bench.taskcheck import ALL_ENGINES, check_tasks
from ltl2pddl.backends.local import LocalBackend
from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom
from ltl2pddl.engines.bfs import shortest_plan
from ltl2pddl.engines.solve import solve
from ltl2pddl.errors import InputError
from ltl2pddl.execution.replay import replay
from ltl2pddl.io.plans import plan_to_ground_actions
from ltl2pddl.ltl import FAMILIES, Task, conj, ltl_to_automaton, parse_formula, sample_tasks
from ltl2pddl.ltl.conjunction import ConjunctionAutomaton, conjuncts, instruction_automaton
from ltl2pddl.ltl.progression import ProgressionAutomaton
from skills.room import RoomWorld

ROOMS = [Atom("At", (f"r{i}",)) for i in range(1, 17)]


def eventualities(n: int) -> str:
    return " & ".join(f"F At(r{i})" for i in range(1, n + 1))


def conjunction_tasks(n: int, seed: int) -> list[Task]:
    """Conjunctions of two or three sampled tasks of the paper's families (over ``At``,
    so that their orders are real): components of several states each."""
    rng = random.Random(seed)
    out = []
    for i in range(n):
        parts = [sample_tasks(rng.choice(FAMILIES), ROOMS, 1, seed=seed * 100 + i * 10 + k)[0]
                 for k in range(rng.choice((2, 3)))]
        formula = conj(*(p.formula for p in parts))
        out.append(Task("conjunction", formula, str(formula)))  # type: ignore[arg-type]
    return out


def test_the_joint_run_accepts_exactly_the_words_the_single_automaton_accepts() -> None:
    """On random label sequences over the atoms the conjuncts mention, and on the words
    that reach acceptance: the two automata agree at every prefix."""
    rng = random.Random(3)
    for task in conjunction_tasks(10, seed=5):
        single = ltl_to_automaton(task.formula)
        joint = instruction_automaton(task.formula, "cosafe", "parallel")
        assert isinstance(joint, ConjunctionAutomaton)
        atoms = sorted(task.formula.atoms(), key=str)
        for _ in range(30):
            q, r = single.step(single.initial, frozenset()), joint.step(joint.initial,
                                                                         frozenset())
            for _ in range(12):
                label = frozenset(rng.sample(atoms, rng.randint(0, 1)))
                q, r = single.step(q, label), joint.step(r, label)
                assert (q in single.accepting) == (r in joint.accepting), task.text


def test_a_conjunction_of_twelve_eventualities_compiles_linearly(
        room_model: LearnedModel) -> None:
    world = RoomWorld()
    init = world.reset(seed=0)
    formula = parse_formula(eventualities(12), world.universe)
    automaton = instruction_automaton(formula, encoding="parallel")  # 2^12 in one
    assert isinstance(automaton, ConjunctionAutomaton) and automaton.size == 4096
    product = compile_product(room_model, world.universe, init, automaton)
    assert product.sync_actions == 12 * 3  # per conjunct: q0 stays, q0 -> q1, q1 stays
    fluents = {f.name for f in product.problem.fluents}
    assert {f"sync-pending-{i}" for i in range(1, 13)} <= fluents
    assert sum(name.startswith("aut") for name in fluents) == 24


@pytest.mark.engines
def test_fast_downward_solves_twelve_eventualities_as_short_as_bfs(
        room_model: LearnedModel) -> None:
    """BFS over the explicit product runs on the joint automaton too (it only steps it),
    so the reference needs no 4,096-state automaton either."""
    world = RoomWorld()
    init = world.reset(seed=0)
    formula = parse_formula(eventualities(12), world.universe)
    automaton = instruction_automaton(formula, encoding="parallel")
    product = compile_product(room_model, world.universe, init, automaton)
    result = solve(product.problem, "fast-downward-opt", timeout=120)
    assert result.solved, result.message
    plan = plan_to_ground_actions(product.exported, result.plan)
    bfs = shortest_plan(room_model, world.universe, init, automaton)
    assert bfs.plan is not None and len(plan) == len(bfs.plan)
    start = {a.args[0] for a in init if a.predicate == "At"}
    assert {f"r{i}" for i in range(1, 13)} <= start | {a.args[1] for a in plan}


@pytest.mark.engines
def test_every_engine_answers_conjunctions_in_both_encodings_as_bfs_does(
        room_model: LearnedModel) -> None:
    """The task check (valid plans, optimal engines as short as BFS over the explicit
    product of the single automaton) on the same tasks, compiled each way."""
    world = RoomWorld()
    init = world.reset(seed=0)
    tasks = conjunction_tasks(3, seed=11)
    for encoding in ("single", "parallel"):
        outcomes = check_tasks(room_model, world.universe, init, tasks, ALL_ENGINES,
                               encoding=encoding, backend=LocalBackend(2))
        assert len(outcomes) == len(tasks) * len(ALL_ENGINES)
        bad = [o for o in outcomes if not o.ok]
        assert not bad, (encoding, bad)


@pytest.mark.engines
def test_replanning_starts_the_joint_run_where_it_stands(room_model: LearnedModel) -> None:
    """``start`` is a joint state: with the first conjunct already satisfied, the plan
    only serves the others, and replays through the single automaton from there."""
    world = RoomWorld()
    init = world.reset(seed=0)
    formula = parse_formula("F At(r16) & F At(r2)", world.universe)
    joint = instruction_automaton(formula, encoding="parallel")
    assert isinstance(joint, ConjunctionAutomaton)
    first, second = joint.components
    start = joint.encode([min(first.accepting), second.step(second.initial, frozenset(init))])
    product = compile_product(room_model, world.universe, init, joint, start=start)
    result = solve(product.problem, "fast-downward-opt", timeout=60)
    plan = plan_to_ground_actions(product.exported, result.plan)
    alone = ltl_to_automaton(parse_formula("F At(r2)", world.universe))
    bfs = shortest_plan(room_model, world.universe, init, alone)
    assert bfs.plan is not None and len(plan) == len(bfs.plan)
    assert replay(room_model, world.universe, init, joint, plan, start=start).accepted


def test_auto_keeps_small_conjunctions_in_one_automaton_and_parallel_is_refused_elsewhere(
        ) -> None:
    world = RoomWorld()
    small = parse_formula(eventualities(2), world.universe)
    assert not isinstance(instruction_automaton(small), ConjunctionAutomaton)
    # five eventualities: F, & and literals only, so witnesses (the linear encoding)
    assert isinstance(instruction_automaton(parse_formula(eventualities(5), world.universe)),
                      ProgressionAutomaton)
    untils = " & ".join(f"(!At(r{i}) U At(r{i + 5}))" for i in range(1, 6))
    assert isinstance(instruction_automaton(parse_formula(untils, world.universe)),
                      ProgressionAutomaton)  # 2^5 = 32 states: the linear encoding reads it
    # co-safe only semantically (F a | G F a is F a): Spot alone reads it, side by side
    spot_only = " & ".join(f"(F At(r{i}) | G F At(r{i}))" for i in range(1, 6))
    assert isinstance(instruction_automaton(parse_formula(spot_only, world.universe)),
                      ConjunctionAutomaton)
    assert conjuncts(parse_formula("(F At(r1) & F At(r2)) & F At(r3)", world.universe)) == \
        tuple(parse_formula(f"F At(r{i})", world.universe) for i in (1, 2, 3))
    sequence = parse_formula("F(At(r1) & F At(r2))", world.universe)
    with pytest.raises(InputError, match="no two distinct ones: use --encoding single"):
        instruction_automaton(sequence, encoding="parallel")
    twice = parse_formula("F At(r1) & F At(r2) & F At(r1)", world.universe)
    assert conjuncts(twice) == conjuncts(parse_formula("F At(r1) & F At(r2)", world.universe))
    with pytest.raises(InputError, match="no two distinct ones"):
        instruction_automaton(parse_formula("F At(r1) & F At(r1)", world.universe),
                              encoding="parallel")
    with pytest.raises(InputError, match="unknown encoding 'both'"):
        instruction_automaton(small, encoding="both")


def test_ltlf_conjuncts_side_by_side_accept_what_the_single_automaton_accepts() -> None:
    """Under LTLf accepting states are not absorbing: the joint run must accept exactly
    when every component accepts after the last label (as PDDL3 constraints need)."""
    import itertools

    world = RoomWorld()
    text = "F At(r1) & G(At(r2) -> F At(r3)) & G !At(r4) & (!At(r3) W At(r1))"
    ltlf = parse_formula(text, world.universe, semantics="ltlf")
    joint = instruction_automaton(ltlf, "ltlf", "parallel")
    single = instruction_automaton(ltlf, "ltlf", "single")
    assert isinstance(joint, ConjunctionAutomaton) and joint.semantics == "ltlf"
    atoms = sorted(ltlf.atoms())
    letters = [frozenset(a for a, on in zip(atoms, bits, strict=True) if on)
               for bits in itertools.product((False, True), repeat=len(atoms))]
    checked = 0
    for length in (1, 2, 3):
        for word in itertools.product(letters, repeat=length):
            q = joint.step(joint.initial, word[0])
            for label in word[1:]:
                q = joint.step(q, label)
            assert (q in joint.accepting) == single.accepts(list(word)), word
            checked += 1
    assert checked == 16 + 16**2 + 16**3
