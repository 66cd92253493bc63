"""PDDL3 trajectory constraints as LTLf (``ltl2pddl.compile.constraints``): each kind against
the PDDL3 definition, how UP reads them, what is refused, and the plans of UP's own route
(``TrajectoryConstraintsRemover`` and optimal Fast Downward) checked on their traces by our
evaluator, on the generated problems of ``tests/pddl_constraints.py``."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import pytest

from ltl2pddl import Atom
from ltl2pddl.compile.constraints import (
    UnsupportedConstraint,
    constraint_texts,
    constraints_formula,
    readable_by_up,
)
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import FileFormatError
from ltl2pddl.io.pddl_reader import read_pddl_problem, state_from_up
from ltl2pddl.ltl import parse_formula
from ltl2pddl.ltl.formula import FALSE, TRUE, Formula
from ltl2pddl.ltl.trace import failing_conjuncts, holds_on_trace
from tests.pddl_constraints import (
    DOMAINS,
    KINDS,
    ConstraintProblem,
    constraint_problems,
    up_route,
)
from tests.pddl_problems import domain_file

BLOCKS = """(define (problem p) (:domain tower) (:objects b1 b2)
  (:init (hand-empty) (on-table b1) (on-table b2) (free b1) (free b2))
  (:goal (and (on b1 b2)))
  (:constraints {constraints}))
"""
TRANSPORT = """(define (problem p) (:domain transport)
  (:objects town1 - place depot1 - depot truck1 truck2 - truck cart - vehicle crate1 - cargo)
  (:init (road hub town1) (road town1 hub) (parked truck1 hub) (parked truck2 town1)
         (parked cart hub) (stored crate1 town1))
  (:goal (and (stored crate1 hub)))
  (:constraints {constraints}))
"""


def read(tmp_path: Path, constraints: str, template: str = BLOCKS,
         domain: str = "blocks") -> Any:
    """The problem of ``template`` with ``constraints``, read as a user's file is read."""
    path = tmp_path / "problem.pddl"
    path.write_text(template.format(constraints=constraints), encoding="utf-8")
    return read_pddl_problem(domain_file(domain), path)


def ltlf(text: str) -> Formula:
    return parse_formula(text, semantics="ltlf")


# ------------------------------------------------------------------ each kind, as specified


@pytest.mark.parametrize(("constraint", "expected"), [
    ("(always (hand-empty))", "G hand-empty"),
    ("(sometime (on b1 b2))", "F on(b1,b2)"),
    ("(at end (on-table b2))", "F(on-table(b2) & WX false)"),
    ("(at-most-once (free b2))", "G(free(b2) -> free(b2) W G !free(b2))"),
    ("(sometime-before (on b1 b2) (in-hand b1))", "!on(b1,b2) W (in-hand(b1) & !on(b1,b2))"),
    ("(sometime-after (in-hand b1) (hand-empty))", "G(in-hand(b1) -> F hand-empty)"),
    ("(always (or (not (in-hand b1)) (imply (free b2) (on-table b2))))",
     "G(!in-hand(b1) | (free(b2) -> on-table(b2)))"),
    ("(sometime (and (free b1) (not (= b1 b2))))", "F free(b1)"),
])
def test_each_kind_translates_as_specified(tmp_path: Path, constraint: str,
                                           expected: str) -> None:
    problem = read(tmp_path, constraint)
    assert constraints_formula(problem) == ltlf(expected)


P, Q = Atom("free", ("b1",)), Atom("free", ("b2",))


def _pddl3(kind: str, a: list[bool], b: list[bool]) -> bool:
    """Gerevini & Long's definitions, word for word, over the truth of a (and b) in s0..sn."""
    n = len(a)
    if kind == "always":
        return all(a)
    if kind == "sometime":
        return any(a)
    if kind == "at end":
        return a[-1]
    if kind == "at-most-once":  # each a-state starts the last run of a-states
        return all(not a[i] or any(all(a[i:j + 1]) and not any(a[j + 1:]) for j in range(i, n))
                   for i in range(n))
    if kind == "sometime-before":  # a b-state strictly before each a-state
        return all(not a[i] or any(b[:i]) for i in range(n))
    assert kind == "sometime-after"  # a b-state at or after each a-state
    return all(not a[i] or any(b[i:]) for i in range(n))


@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_means_what_pddl3_defines(tmp_path: Path, kind: str) -> None:
    """On every trace of up to five states over two atoms, the translation holds exactly
    when the PDDL3 definition (``_pddl3``) does."""
    arguments = "(free b1) (free b2)" if kind.startswith("sometime-") else "(free b1)"
    formula = constraints_formula(read(tmp_path, f"({kind} {arguments})"))
    assert formula is not None
    letters = [frozenset(s) for n in range(3) for s in itertools.combinations((P, Q), n)]
    checked = 0
    for length in range(1, 6):
        for labels in itertools.product(letters, repeat=length):
            a, b = [P in x for x in labels], [Q in x for x in labels]
            assert holds_on_trace(formula, list(labels)) == _pddl3(kind, a, b), (kind, labels)
            checked += 1
    assert checked == 4 + 16 + 64 + 256 + 1024


# ------------------------------------------------------------ how UP reads them, and and/forall


def test_several_constraints_and_and_are_one_conjunction(tmp_path: Path) -> None:
    problem = read(tmp_path, "(sometime (in-hand b1)) (and (always (free b2)) "
                             "(and (at end (hand-empty)) (sometime (on b2 b1))))")
    assert constraint_texts(problem) == [
        "(sometime (in-hand b1))", "(always (free b2))", "(at end (hand-empty))",
        "(sometime (on b2 b1))"]
    assert constraints_formula(problem) == ltlf(
        "F in-hand(b1) & G free(b2) & F(hand-empty & WX false) & F on(b2,b1)")


def test_forall_is_grounded_over_the_objects_of_its_type(tmp_path: Path) -> None:
    """Subtypes included (a truck is a vehicle), a sibling type not (the cart is no truck);
    the domain's constant hub is an object like the problem's."""
    problem = read(tmp_path, "(forall (?t - truck) (sometime (full ?t))) "
                             "(forall (?v - vehicle) (at end (parked ?v hub)))",
                   TRANSPORT, "transport")
    assert constraints_formula(problem) == ltlf(
        "(F full(truck1) & F full(truck2)) & (F(parked(truck1,hub) & WX false) & "
        "F(parked(truck2,hub) & WX false) & F(parked(cart,hub) & WX false))")
    assert constraint_texts(problem) == [
        "(forall (?t - truck) (sometime (full ?t)))",
        "(forall (?v - vehicle) (at end (parked ?v hub)))"]


def test_quantifiers_in_conditions_are_grounded(tmp_path: Path) -> None:
    problem = read(tmp_path, "(always (exists (?x - cargo) (stored ?x town1)))"
                             "(sometime (forall (?p - depot) (not (stored crate1 ?p))))",
                   TRANSPORT, "transport")
    assert constraints_formula(problem) == ltlf(
        "G stored(crate1,town1) & F(!stored(crate1,hub) & !stored(crate1,depot1))")


def test_nested_forall_and_forall_over_and_are_flattened(tmp_path: Path) -> None:
    """UP 1.3's ``add_trajectory_constraint`` fails an assertion on these; the rewrite before
    reading keeps the meaning (one quantifier, one constraint per entry)."""
    nested = ("(forall (?a) (forall (?b - object) (and (sometime-before (on ?a ?b) (free ?b))"
              " (at end (not (on ?a ?b))))))")
    text = BLOCKS.format(constraints=nested)
    rewritten = readable_by_up(text)
    assert "(forall (?a - object ?b - object) (sometime-before (on ?a ?b) (free ?b)))" in (
        rewritten)
    assert "(forall (?a - object ?b - object) (sometime-after (and) (not (on ?a ?b))))" in (
        rewritten)
    problem = read(tmp_path, nested)
    formula = constraints_formula(problem)
    pairs = [("b1", "b1"), ("b1", "b2"), ("b2", "b1"), ("b2", "b2")]
    assert formula == ltlf(
        "(" + " & ".join(f"!on({a},{b}) W (free({b}) & !on({a},{b}))" for a, b in pairs)
        + ") & (" + " & ".join(f"F(!on({a},{b}) & WX false)" for a, b in pairs) + ")")


def test_a_problem_without_constraints_has_no_formula(tmp_path: Path) -> None:
    text = BLOCKS.replace("\n  (:constraints {constraints})", "")
    assert readable_by_up(text) == text  # nothing to rewrite: the user's text as it was
    readable = BLOCKS.format(constraints="(always (hand-empty)) ; a comment (at end\n"
                                         "    (forall (?b) (sometime (free ?b)))")
    assert readable_by_up(readable) == readable
    path = tmp_path / "plain.pddl"
    path.write_text(text, encoding="utf-8")
    problem = read_pddl_problem(domain_file("blocks"), path)
    assert constraints_formula(problem) is None and constraint_texts(problem) == []
    # ``(and)`` says nothing either: the block is dropped, as UP's grammar wants
    assert constraints_formula(read(tmp_path, "(and)")) is None


def test_constants_that_up_folds_keep_their_pddl3_meaning(tmp_path: Path) -> None:
    """UP simplifies ``(always (= b1 b2))`` to the entry ``false`` (and its remover then
    ignores it); PDDL3 says no plan satisfies it, and so does the formula."""
    problem = read(tmp_path, "(always (= b1 b2)) (sometime (free b1))")
    assert constraint_texts(problem) == ["false", "(sometime (free b1))"]
    assert constraints_formula(problem) == FALSE
    assert constraints_formula(read(tmp_path, "(always (not (= b1 b2)))")) == TRUE
    mixed = read(tmp_path, "(always (not (= b1 b2))) (sometime (free b1))")
    assert constraints_formula(mixed) == ltlf("F free(b1)")


def test_messages_name_the_broken_constraint(tmp_path: Path) -> None:
    problem = read(tmp_path, "(always (hand-empty)) (sometime (on b1 b2))")
    formula = constraints_formula(problem)
    assert formula is not None
    init = initial_label(problem)
    failing = failing_conjuncts(formula, [init, init - {Atom("hand-empty")}])
    texts = dict(zip([ltlf("G hand-empty"), ltlf("F on(b1,b2)")], constraint_texts(problem),
                     strict=True))
    assert [texts[f] for f in failing] == ["(always (hand-empty))", "(sometime (on b1 b2))"]


# -------------------------------------------------------------------------------- refused


@pytest.mark.parametrize(("constraint", "named", "reason"), [
    ("(within 3 (hand-empty))", "(within 3 (hand-empty))", "bounds time"),
    ("(always-within 4 (in-hand b1) (hand-empty))", "(always-within 4", "bounds time"),
    ("(hold-during 1 3 (free b1))", "(hold-during 1 3 (free b1))", "bounds time"),
    ("(hold-after 2 (free b1))", "(hold-after 2 (free b1))", "bounds time"),
    ("(and (sometime (free b1)) (forall (?b) (within 2 (free ?b))))",
     "(within 2 (free ?b))", "bounds time"),
    ("(preference p1 (sometime (free b1)))", "(preference p1", "soft constraints"),
    ("(always (at end (free b1)))", "(always (at end (free b1)))", "nest"),
    ("(on b1 b2)", "(on b1 b2)", "not a PDDL3 trajectory constraint"),
    ("(forall (?b) (forall (?b) (sometime (free ?b))))", "(forall (?b)", "reuses"),
])
def test_what_up_cannot_read_is_refused_by_name(tmp_path: Path, constraint: str, named: str,
                                                reason: str) -> None:
    with pytest.raises(UnsupportedConstraint, match=reason) as caught:
        read(tmp_path, constraint)
    assert named in caught.value.constraint
    assert isinstance(caught.value, InputError) and named in str(caught.value)


@pytest.mark.parametrize(("constraint", "named"), [
    ("(always (sometime (hand-empty)))", "(always (sometime (hand-empty)))"),
    ("(sometime-after (free b1) (always (free b2)))",
     "(sometime-after (free b1) (always (free b2)))"),
])
def test_nested_modal_operators_are_refused(tmp_path: Path, constraint: str,
                                            named: str) -> None:
    """UP reads these (PDDL3 forbids them, UP's remover cannot compile them)."""
    problem = read(tmp_path, constraint)
    with pytest.raises(UnsupportedConstraint, match="modal operator inside another") as caught:
        constraints_formula(problem)
    assert caught.value.constraint == named


def test_numeric_conditions_are_refused() -> None:
    from unified_planning.shortcuts import GT, Always, Fluent, IntType, Problem

    problem = Problem("numbers")
    level = Fluent("level", IntType(0, 5))
    problem.add_fluent(level, default_initial_value=0)
    problem.add_trajectory_constraint(Always(GT(level, 0)))
    with pytest.raises(UnsupportedConstraint, match="not a boolean combination of atoms"):
        constraints_formula(problem)
    with pytest.raises(InputError, match="expected a unified_planning Problem"):
        constraints_formula("problem.pddl")


def test_errors_after_the_rewrite_name_the_users_file(tmp_path: Path) -> None:
    """The rewritten text is read from a temporary copy; UP's complaints still name the file
    the user wrote."""
    with pytest.raises(FileFormatError) as caught:
        read(tmp_path, "(at end (no-such-fluent b1))")
    assert str(tmp_path / "problem.pddl") in str(caught.value)
    assert "ltl2pddl-constraints-" not in str(caught.value)


# ------------------------------------------------------------------ the generated problems


CASES = constraint_problems(seed=0)


def test_the_generated_suite() -> None:
    """At least 24 problems over the four domains, with every kind of constraint, some under
    forall and some in an and, one contradictory problem per domain, all readable and
    translatable; and the same list for the same seed."""
    assert len(CASES) >= 24 and {c.domain for c in CASES} == set(DOMAINS)
    written = " ".join(c for case in CASES for c in case.constraints)
    for kind in KINDS:
        assert f"({kind} " in written, kind
    assert "(forall " in written and "(and " in written
    assert sorted(c.domain for c in CASES if c.contradictory) == sorted(DOMAINS)
    assert len({c.name for c in CASES}) == len(CASES)
    assert [c.text for c in constraint_problems(seed=0)] == [c.text for c in CASES]
    assert [c.text for c in constraint_problems(seed=1)] != [c.text for c in CASES]


def _read_case(case: ConstraintProblem, folder: Path) -> Any:
    path = folder / f"{case.name}.pddl"
    path.write_text(case.text, encoding="utf-8")
    return read_pddl_problem(case.domain_file, path)


def test_every_generated_problem_translates(tmp_path: Path) -> None:
    for case in CASES:
        problem = _read_case(case, tmp_path)
        formula = constraints_formula(problem)
        assert formula is not None and formula.atoms(), case.name
        assert len(constraint_texts(problem)) >= len(case.constraints), case.name


def simulate(problem: Any, plan: Any) -> tuple[list[frozenset[Atom]], bool]:
    """The labels of the plan's states in ``problem`` (initial state first), by UP's
    simulator on the problem without its constraints, and whether the last is a goal."""
    from unified_planning.shortcuts import SequentialSimulator

    plain = problem.clone()
    plain.clear_trajectory_constraints()  # no always-constraint may stop the simulation
    with SequentialSimulator(plain) as simulator:
        state = simulator.get_initial_state()
        labels = [state_from_up(problem, state)]
        for step in plan.actions:
            state = simulator.apply(state, step)
            assert state is not None, f"{step} is not applicable"
            labels.append(state_from_up(problem, state))
        return labels, bool(simulator.is_goal(state))


def initial_label(problem: Any) -> frozenset[Atom]:
    """The initial state's label. (``initial_state_from_up`` refuses problems with trajectory
    constraints: our PDDL reader checks a problem fits our operators, and constraints do not.)"""
    from unified_planning.plans import SequentialPlan

    return simulate(problem, SequentialPlan([]))[0][0]


OUTCOMES: dict[str, bool] = {}
"""Problem name -> whether UP's route found a plan, filled by the test below."""


@pytest.fixture
def own_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A working folder of the test's own: UP's Fast Downward writes its ``output.sas`` in the
    current folder, so two runs in one folder (another test process, another checkout's
    tests) read each other's tasks. ``ltl2pddl.engines.forked`` does the same for ``solve``."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.engines
@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_plans_of_ups_route_satisfy_the_formula(case: ConstraintProblem,
                                                own_folder: Path) -> None:
    problem = _read_case(case, own_folder)
    formula = constraints_formula(problem)
    assert formula is not None
    plan = up_route(problem)
    OUTCOMES[case.name] = plan is not None
    if plan is None:
        return
    assert not case.contradictory, f"{case.name} was built to have no plan"
    labels, at_goal = simulate(problem, plan)
    assert at_goal
    broken = failing_conjuncts(formula, labels)
    assert not broken, f"{case.name}: UP's plan {plan} breaks {[str(f) for f in broken]}"
    assert holds_on_trace(formula, labels)


@pytest.mark.engines
def test_ups_route_finds_plans_for_some_and_refutes_others(own_folder: Path) -> None:
    """Both outcomes are well represented (after the test above; alone it solves them all)."""
    for case in CASES:
        if case.name not in OUTCOMES:
            OUTCOMES[case.name] = up_route(_read_case(case, own_folder)) is not None
    solved = sum(OUTCOMES[c.name] for c in CASES)
    assert solved >= 8 and len(CASES) - solved >= 8, (solved, len(CASES))
    assert not any(OUTCOMES[c.name] for c in CASES if c.contradictory)


@pytest.mark.engines
def test_ups_remover_drops_a_constraint_that_folded_to_false(own_folder: Path) -> None:
    """The difference the module docstring notes: PDDL3 (and our formula) say no plan, UP's
    route finds one, which the formula rejects."""
    problem = read(own_folder, "(always (= b1 b2)) (sometime (in-hand b2))")
    assert constraints_formula(problem) == FALSE
    plan = up_route(problem)
    assert plan is not None
    labels, at_goal = simulate(problem, plan)
    assert at_goal and not holds_on_trace(FALSE, labels)
    assert holds_on_trace(ltlf("F in-hand(b2)"), labels)  # the other constraint is kept
