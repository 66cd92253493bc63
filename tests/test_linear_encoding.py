"""The linear encoding: the formula's alternating automaton compiled into planning.

It must accept what Spot's automaton accepts, give plans as short as BFS over the
explicit product, replan from any automaton state, and grow linearly with the formula
without asking Spot for anything."""

from __future__ import annotations

import itertools
import random

import pytest

from ltl2pddl.compile.product import compile_product
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom
from ltl2pddl.engines.bfs import shortest_plan
from ltl2pddl.engines.solve import solve
from ltl2pddl.errors import InputError
from ltl2pddl.execution.replay import replay
from ltl2pddl.io.plans import plan_to_ground_actions
from ltl2pddl.ltl import formula as ltl
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from ltl2pddl.ltl.conjunction import instruction_automaton
from ltl2pddl.ltl.progression import ProgressionAutomaton, nnf, not_syntactically_cosafe
from skills.room import RoomWorld

ATOMS = [Atom("p"), Atom("q"), Atom("r")]
LABELS = [frozenset(c) for n in range(4) for c in itertools.combinations(ATOMS, n)]


def _random_formula(rng: random.Random, depth: int, cosafe: bool) -> ltl.Formula:
    if depth == 0 or rng.random() < 0.25:
        atom = ltl.Prop(rng.choice(ATOMS))
        return atom if rng.random() < 0.7 else ltl.Not(atom)
    unary = [ltl.Next, ltl.Eventually] + ([] if cosafe else [ltl.WeakNext, ltl.Always, ltl.Not])
    binary = [ltl.Until, ltl.StrongRelease] + ([] if cosafe else [
        ltl.Release, ltl.WeakUntil, ltl.Implies])
    kind = rng.choice(["and", "or", "unary", "binary"])
    sub = lambda: _random_formula(rng, depth - 1, cosafe)  # noqa: E731
    if kind in ("and", "or"):
        return (ltl.And if kind == "and" else ltl.Or)((sub(), sub()))
    if kind == "unary":
        return rng.choice(unary)(sub())
    return rng.choice(binary)(sub(), sub())


@pytest.mark.parametrize("semantics", ["ltlf", "cosafe"])
def test_the_alternating_automaton_accepts_what_spots_automaton_accepts(
        semantics: str) -> None:
    rng = random.Random(11)
    compared = 0
    for _ in range(120):
        formula = _random_formula(rng, 3, semantics == "cosafe")
        if semantics == "cosafe" and not_syntactically_cosafe(nnf(formula, "cosafe")):
            continue
        spot = ltl_to_automaton(formula, semantics=semantics)  # type: ignore[arg-type]
        mine = ProgressionAutomaton(formula, semantics)  # type: ignore[arg-type]
        for _ in range(40):
            trace = [rng.choice(LABELS) for _ in range(rng.randint(1, 6))]
            assert mine.accepts(trace) == spot.accepts(trace), (formula, trace)
            compared += 1
    assert compared > 3000


def test_a_tautology_about_the_next_state_is_discharged_at_once() -> None:
    """``X p | X !p`` holds whatever comes next: after one state, as Spot's automaton says."""
    p = ltl.Prop(Atom("p"))
    formula = ltl.Or((ltl.Next(p), ltl.Next(ltl.Not(p))))
    assert ProgressionAutomaton(formula, "cosafe").accepts([frozenset()])
    assert not ProgressionAutomaton(formula, "ltlf").accepts([frozenset()])  # no next state


TASKS = [
    ("F(At(r3) & F(At(r2) & F At(r4)))", "cosafe"),
    ("F(At(r5) & F(At(r6) & F At(r10))) | F(At(r3) & F At(r10))", "cosafe"),
    ("F(At(r16) | At(r5)) & F At(r16)", "cosafe"),
    ("X X F At(r2)", "cosafe"),
    ("F(At(r3) & X At(r2))", "cosafe"),
    ("F At(r4) & G !At(r5)", "ltlf"),
    ("!At(r4) U (At(r8) & F At(r4))", "ltlf"),
    ("F At(r4) & G(At(r5) -> X At(r9))", "ltlf"),
    ("F At(r2) & G !At(r8)", "ltlf"),
    # conjuncts in the witness fragment get witnesses, the others stages (witness+staged)
    ("(!At(r3) U At(r7)) & F(At(r12) & F At(r5)) & F At(r2)", "cosafe"),
    ("G !At(r5) & F(At(r4) & F At(r2)) & F(At(r8) | At(r9))", "ltlf"),
    ("(!At(r4) U At(r8)) & F(At(r3) & F At(r8))", "cosafe"),
]


@pytest.mark.engines
@pytest.mark.parametrize("text,semantics", TASKS)
def test_optimal_plans_of_the_linear_encoding_are_as_short_as_bfs(
        room_model: LearnedModel, text: str, semantics: str) -> None:
    world = RoomWorld()
    init = world.reset(seed=0)
    formula = parse_formula(text, world.universe, semantics=semantics)
    linear = ProgressionAutomaton(formula, semantics)  # type: ignore[arg-type]
    product = compile_product(room_model, world.universe, init, linear)
    result = solve(product.problem, "fast-downward-opt", timeout=60)
    spot = ltl_to_automaton(formula, semantics=semantics)  # type: ignore[arg-type]
    bfs = shortest_plan(room_model, world.universe, init, spot)
    if bfs.plan is None:
        assert result.status == "unsolvable"
        return
    assert result.solved, result.status
    plan = plan_to_ground_actions(product.exported, result.plan)
    assert len(plan) == len(bfs.plan)
    assert replay(room_model, world.universe, init, spot, plan).accepted


@pytest.mark.engines
def test_replanning_starts_from_the_automaton_state_reached(room_model: LearnedModel) -> None:
    """After r3 was reached, ``F(At(r3) & F At(r2)) | F(At(r5) & F At(r9))`` leaves two
    configurations (go on to r2, or start over with r5): the product offers both."""
    world = RoomWorld()
    init = world.reset(seed=0)
    text = "F(At(r3) & F At(r2)) | F(At(r6) & F At(r9))"
    formula = parse_formula(text, world.universe)
    linear = ProgressionAutomaton(formula)
    state = linear.step(linear.initial, frozenset(init))
    here = frozenset({Atom("At", ("r3",))})
    state = linear.step(state, here)
    assert len(linear.dnf_states[state]) >= 2
    product = compile_product(room_model, world.universe, init, linear, start=state)
    assert product.initial_automaton_state == state
    result = solve(product.problem, "fast-downward-opt", timeout=60)
    assert result.solved
    plan = plan_to_ground_actions(product.exported, result.plan)
    assert replay(room_model, world.universe, init, linear, plan, start=state).accepted
    fresh = compile_product(room_model, world.universe, init, linear)
    unbiased = solve(fresh.problem, "fast-downward-opt", timeout=60)
    assert unbiased.solved  # the run under way needs no more than a fresh one
    assert len(plan) <= len(plan_to_ground_actions(fresh.exported, unbiased.plan))


def test_the_product_grows_linearly_and_spot_is_never_asked(
        room_model: LearnedModel, monkeypatch: pytest.MonkeyPatch) -> None:
    import ltl2pddl.ltl.automaton as automaton_module

    def refuse(*_: object, **__: object) -> None:
        raise AssertionError("Spot was asked")

    monkeypatch.setattr(automaton_module, "translate", refuse)
    world = RoomWorld()
    init = world.reset(seed=0)
    atoms = [Atom("At", (f"r{i}",)) for i in range(1, 17)]
    sizes = {}
    for n in (4, 8, 16, 32):
        chain = [atoms[i % 16] for i in range(n)]
        formula: ltl.Formula = ltl.Eventually(ltl.Prop(chain[-1]))
        for atom in reversed(chain[:-1]):
            formula = ltl.Eventually(ltl.And((ltl.Prop(atom), formula)))
        automaton = instruction_automaton(formula, "cosafe", "linear")
        assert isinstance(automaton, ProgressionAutomaton)
        product = compile_product(room_model, world.universe, init, automaton)
        sizes[n] = (len(product.problem.fluents), len(product.problem.actions))
    added = [tuple(b - a for a, b in zip(sizes[n], sizes[2 * n], strict=True))
             for n in (4, 8, 16)]
    # each doubling of the formula adds twice what the one before added: linear growth
    assert added[1] == tuple(2 * x for x in added[0]) and added[2] == tuple(
        4 * x for x in added[0]), sizes
    assert all(x > 0 for x in added[0])


def test_the_linear_encoding_names_what_it_cannot_read() -> None:
    world = RoomWorld()
    formula = parse_formula("F(At(r1) & G At(r2)) | F At(r2)", world.universe)
    with pytest.raises(InputError, match=r"G At\(r2\).*--encoding single"):
        instruction_automaton(formula, "cosafe", "linear")
    assert not isinstance(instruction_automaton(formula, "cosafe", "auto"),
                          ProgressionAutomaton)  # Spot's automaton reads it


def _sequence(atoms: list[Atom]) -> ltl.Formula:
    formula: ltl.Formula = ltl.Eventually(ltl.Prop(atoms[-1]))
    for atom in reversed(atoms[:-1]):
        formula = ltl.Eventually(ltl.And((ltl.Prop(atom), formula)))
    return formula


def test_auto_takes_the_linear_encoding_for_witnesses_and_past_ten_atoms() -> None:
    atoms = [Atom("At", (f"r{i}",)) for i in range(1, 17)]
    small = ltl.Or((_sequence(atoms[:2]), _sequence(atoms[2:4])))  # 4 atoms: Spot's
    assert not isinstance(instruction_automaton(small, "cosafe", "auto"), ProgressionAutomaton)
    large = ltl.Or((_sequence(atoms[:8]), _sequence(atoms[8:])))  # 16 atoms, no conjunction
    assert isinstance(instruction_automaton(large, "cosafe", "auto"), ProgressionAutomaton)
    side_by_side = ltl.And(tuple(ltl.Eventually(ltl.Prop(a)) for a in atoms))
    assert isinstance(instruction_automaton(side_by_side, "cosafe", "auto"),
                      ProgressionAutomaton)  # F, & and literals: witnesses
    untils = ltl.And(tuple(ltl.Until(ltl.Not(ltl.Prop(a)), ltl.Prop(b))
                           for a, b in zip(atoms[::2], atoms[1::2], strict=True)))
    assert isinstance(instruction_automaton(untils, "cosafe", "auto"),
                      ProgressionAutomaton)  # 16 atoms, conjuncts of two, 2^8 joint states
    mixed = ltl.And((*untils.operands[:2], _sequence(atoms[8:11]), _sequence(atoms[11:13])))
    assert isinstance(instruction_automaton(mixed, "cosafe", "auto"),
                      ProgressionAutomaton)  # 5 atoms under witnesses, the untils staged


def test_a_conjunction_puts_witnesses_beside_the_stages(room_model: LearnedModel) -> None:
    """Only the until is processed step by step: the conjuncts of F, & and | get
    witnesses, and the sync has the stages of the until alone."""
    world = RoomWorld()
    init = world.reset(seed=0)

    def names(text: str) -> tuple[list[str], list[str]]:
        formula = parse_formula(text, world.universe)
        problem = compile_product(room_model, world.universe, init,
                                  ProgressionAutomaton(formula)).problem
        return [a.name for a in problem.actions], [f.name for f in problem.fluents]

    actions, fluents = names("(!At(r3) U At(r7)) & F(At(r12) & F At(r5)) & F At(r2)")
    alone_actions, alone_fluents = names("!At(r3) U At(r7)")
    assert sum(a.startswith("ltl-see") for a in actions) == 3  # r12, then r5; r2
    stages = [f for f in fluents if f.startswith("ltl-stage")]
    assert stages == [f for f in alone_fluents if f.startswith("ltl-stage")]
    assert [a for a in actions if a.startswith("ltl-take")] == [
        a for a in alone_actions if a.startswith("ltl-take")]


@pytest.mark.parametrize("semantics", ["cosafe", "ltlf"])
def test_ordered_visits_get_their_chain_automaton_without_spot(
        semantics: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """The chain is Spot's automaton: the same acceptance on random traces (repeated
    subgoals included), the same number of states; and building it asks Spot nothing."""
    from ltl2pddl.ltl.automaton import Automaton
    from ltl2pddl.ltl.chains import chain_automaton

    rng = random.Random(5)
    for _ in range(40):
        chain = [rng.choice(ATOMS) for _ in range(rng.randint(1, 5))]
        formula: ltl.Formula = ltl.Eventually(ltl.Prop(chain[-1]))
        for atom in reversed(chain[:-1]):
            formula = ltl.Eventually(ltl.And((ltl.Prop(atom), formula)))
        built = chain_automaton(formula, semantics)  # type: ignore[arg-type]
        spot = ltl_to_automaton(formula, semantics=semantics)  # type: ignore[arg-type]
        assert isinstance(built, Automaton) and len(built.states) == len(spot.states), formula
        for _ in range(30):
            trace = [rng.choice(LABELS) for _ in range(rng.randint(1, 7))]
            assert built.accepts(trace) == spot.accepts(trace), (formula, trace)
    assert chain_automaton(ltl.Eventually(ltl.Or((ltl.Prop(ATOMS[0]), ltl.Prop(ATOMS[1])))),
                           "cosafe") is None  # not a sequence of atoms
    import ltl2pddl.ltl.automaton as automaton_module

    monkeypatch.setattr(automaton_module, "translate", lambda *_, **__: 1 / 0)
    sixteen = [Atom("At", (f"r{i}",)) for i in range(1, 17)]
    formula = ltl.Eventually(ltl.Prop(sixteen[-1]))
    for atom in reversed(sixteen[:-1]):
        formula = ltl.Eventually(ltl.And((ltl.Prop(atom), formula)))
    # single builds the chain; auto gives 16 ordered visits to the witnesses
    automaton = instruction_automaton(formula, semantics, "single")  # type: ignore[arg-type]
    assert isinstance(automaton, Automaton) and len(automaton.states) == 17
    four = instruction_automaton(_sequence(sixteen[:4]), semantics,  # type: ignore[arg-type]
                                 "auto")
    assert isinstance(four, Automaton) and len(four.states) == 5


def test_an_until_waits_only_while_its_goal_is_false() -> None:
    """``!a U (b & F c)``: once ``b`` holds, fulfilling is never worse than waiting, so
    waiting requires ``!b``; ``a W (b & F c)`` may wait forever instead of meeting ``F c``,
    so it keeps its plain wait, and so do both on random traces, by acceptance."""
    from ltl2pddl.ltl.progression import choices

    a, b, c = (ltl.Prop(Atom("p", (x,))) for x in ("a", "b", "c"))
    until = ltl.Until(ltl.Not(a), ltl.And((b, ltl.Eventually(c))))
    waits = [ch for ch in choices(until) if ch.later]
    assert [ch.literals for ch in waits] == [((a.atom, False), (b.atom, False))]
    weak = ltl.WeakUntil(a, ltl.And((b, ltl.Eventually(c))))
    assert [ch.literals for ch in choices(weak) if ch.later] == [((a.atom, True),)]
    rng = random.Random(3)
    for formula in (until, weak):
        linear = ProgressionAutomaton(formula, "ltlf")
        spot = ltl_to_automaton(formula, semantics="ltlf")
        for _ in range(300):
            trace = [frozenset(x.atom for x in (a, b, c) if rng.random() < 0.5)
                     for _ in range(rng.randint(1, 6))]
            assert linear.accepts(trace) == spot.accepts(trace), (formula, trace)
