"""Exported PDDL must read back (UP and the ``pddl`` package) and plan like the original."""

from __future__ import annotations

from pathlib import Path

import pytest
from pddl import parse_domain, parse_problem
from unified_planning.engines import PlanGenerationResultStatus, ValidationResultStatus
from unified_planning.io import PDDLReader, PDDLWriter
from unified_planning.model import Problem
from unified_planning.shortcuts import OneshotPlanner, PlanValidator, get_environment

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import Effect, LiftedAtom, Literal, Outcome, Rule
from ltl2pddl.core.symbols import (
    Atom,
    GroundAction,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    State,
    Universe,
)
from ltl2pddl.io.files import RefusingToOverwrite
from ltl2pddl.io.pddl_reader import (
    goal_atoms_from_up,
    initial_state_from_up,
    model_from_up,
    signature_from_up,
    universe_from_up,
)
from ltl2pddl.io.pddl_writer import ExportedProblem, model_to_up_problem, write_pddl
from ltl2pddl.io.plans import (
    ground_actions_to_up_plan,
    plan_from_pddl_text,
    plan_to_ground_actions,
    up_plan_from_ground_actions,
)
from tests.pddl_problems import DOMAINS, ProblemFiles

get_environment().credits_stream = None


def export_original(problem: Problem) -> ExportedProblem:
    return model_to_up_problem(
        model_from_up(problem),
        universe_from_up(problem),
        initial_state_from_up(problem),
        goal_atoms_from_up(problem),
    )


def solve(problem: Problem) -> object:
    with OneshotPlanner(name="fast-downward") as planner:
        result = planner.solve(problem)
    assert result.status in (
        PlanGenerationResultStatus.SOLVED_SATISFICING,
        PlanGenerationResultStatus.SOLVED_OPTIMALLY,
    ), result.status
    return result.plan


def assert_valid(problem: Problem, plan: object) -> None:
    with PlanValidator(problem_kind=problem.kind) as validator:
        assert validator.validate(problem, plan).status == ValidationResultStatus.VALID


def read_back(paths: tuple[Path, Path]) -> Problem:
    domain, problem = paths
    parse_domain(domain)
    parse_problem(problem)
    return PDDLReader().parse_problem(str(domain), str(problem))


# The two smallest problems of each domain in the fast tier, all six in the full suite.
@pytest.mark.parametrize("index", [0, 1, *(pytest.param(i, marks=pytest.mark.slow)
                                           for i in range(2, 6))])
@pytest.mark.parametrize("domain", DOMAINS)
def test_every_problem_exports_and_reads_back(
    domain: str, index: int, pddl_files: ProblemFiles, tmp_path: Path
) -> None:
    path = pddl_files.paths(domain)[index]
    source = pddl_files.read(domain, index)
    exported = export_original(source)
    back = read_back(
        write_pddl(exported, tmp_path / f"{path.stem}-d.pddl", tmp_path / path.name)
    )
    # same vocabulary (the names are already PDDL-safe, so nothing was renamed) and
    # the same rules: negative preconditions, subtype parameters and all
    assert signature_from_up(back).operators == signature_from_up(source).operators
    assert dict(signature_from_up(back).type_parents) == dict(
        signature_from_up(source).type_parents
    )
    assert {r.format() for r in model_from_up(back).rules} == {
        r.format() for r in model_from_up(source).rules
    }
    assert {o.name for o in back.all_objects} == {o.name for o in source.all_objects}
    assert initial_state_from_up(back) == initial_state_from_up(source)
    assert set(goal_atoms_from_up(back)) == set(goal_atoms_from_up(source))


@pytest.mark.slow
@pytest.mark.engines
@pytest.mark.parametrize("domain", DOMAINS)
def test_fast_downward_plans_for_the_original(domain: str, pddl_files: ProblemFiles) -> None:
    for index in range(2):
        source = pddl_files.read(domain, index)
        exported = export_original(source)
        plan = solve(exported.problem)
        steps = plan_to_ground_actions(exported, plan)
        assert steps, "no generated problem has its goal true at the start"
        assert_valid(source, up_plan_from_ground_actions(source, steps))
        assert_valid(
            exported.problem,
            ground_actions_to_up_plan(exported, steps, initial_state_from_up(source)),
        )


def test_untyped_export_has_no_types(pddl_files: ProblemFiles) -> None:
    exported = export_original(pddl_files.read("porter"))
    assert "- object" not in exported.domain_pddl + exported.problem_pddl
    assert ":typing" not in exported.domain_pddl
    typed = export_original(pddl_files.read("transport"))
    assert ":typing" in typed.domain_pddl and ":negative-preconditions" in typed.domain_pddl
    # the hierarchy; the domain's constant becomes an object of the problem
    assert "depot - place" in typed.domain_pddl and "truck - vehicle" in typed.domain_pddl
    assert typed.problem.object("hub").type.name == "depot"


# ---------------------------------------------------------------- a learned model

A = LiftedAtom
SIGNATURE = Signature(
    "Rooms",
    (
        Predicate("At", ("room",)),  # PDDL-insensitive clash with "at" below
        Predicate("at", ("room",)),  # "visited"
        Predicate("Connect", ("room", "room")),
        Predicate("HasKey", ("room", "color")),
        Predicate("Seen", ("object",)),  # an "object" parameter next to custom types
    ),
    (
        OperatorSignature("FromTo", (("X", "room"), ("Y", "room"))),
        OperatorSignature("Pick", (("X", "room"),)),
    ),
    (("object", None), ("room", "object"), ("color", "object")),
)
FROM_TO = Rule(
    "FromTo_1",
    "FromTo",
    (("X", "room"), ("Y", "room")),
    2,
    (
        Literal(A("At", ("X",))),
        Literal(A("Connect", ("X", "Y"))),
        Literal(A("HasKey", ("X", "C")), positive=False, exists=(("C", "color"),)),
    ),
    (Outcome(Effect(frozenset({A("At", ("Y",)), A("at", ("Y",))}), frozenset({A("At", ("X",))}))),),
)
PICK = Rule(
    "Pick_1",
    "Pick",
    (("X", "room"), ("C", "color")),  # C: an effect variable bound by the precondition
    1,
    (Literal(A("At", ("X",))), Literal(A("HasKey", ("X", "C")))),
    (
        Outcome(Effect(delete=frozenset({A("HasKey", ("X", "C"))})), 0.8),
        Outcome(Effect(), 0.2),
    ),
)
MODEL = LearnedModel(SIGNATURE, (FROM_TO, PICK))
UNIVERSE = Universe(
    SIGNATURE,
    (Object("r1", "room"), Object("R1", "room"), Object("and", "room"), Object("red", "color")),
)
INIT: State = frozenset(
    {
        Atom("At", ("r1",)),
        Atom("Connect", ("r1", "R1")),
        Atom("Connect", ("R1", "and")),
        Atom("HasKey", ("R1", "red")),
    }
)
GOAL = [Atom("at", ("and",))]
EXPECTED_PLAN = [
    GroundAction("FromTo", ("r1", "R1")),
    GroundAction("Pick", ("R1",)),
    GroundAction("FromTo", ("R1", "and")),
]


@pytest.mark.engines
def test_case_sensitive_names_round_trip(tmp_path: Path) -> None:
    exported = model_to_up_problem(MODEL, UNIVERSE, INIT, GOAL)
    text = exported.domain_pddl + exported.problem_pddl
    # the writer lowercases, renames on clashes and dodges keywords; we follow its maps
    pddl_predicates = {exported.problem.fluent(p.name).name for p in SIGNATURE.predicates}
    assert pddl_predicates == {p.name for p in SIGNATURE.predicates}  # UP keeps our names
    assert "(at_0 r1)" in text and "(:goal (and \n           (at and_)" in text
    assert set(exported.pddl_objects) == {"r1", "r1_0", "and_", "red"}
    assert exported.pddl_objects["r1_0"] == "R1"
    assert "(not (exists (?c - color)" in exported.domain_pddl

    back = read_back(write_pddl(exported, tmp_path / "d.pddl", tmp_path / "p.pddl"))

    # a UP planner on our UP problem: UP names
    plan = solve(exported.problem)
    steps = plan_to_ground_actions(exported, plan)
    assert steps == EXPECTED_PLAN
    state = INIT
    for step in steps:
        state = MODEL.predict(state, step, UNIVERSE)
    assert set(GOAL) <= state
    assert_valid(exported.problem, ground_actions_to_up_plan(exported, steps, INIT))

    # a planner on the files read back: PDDL names, also as a plan file
    plan_back = solve(back)
    assert plan_to_ground_actions(exported, plan_back) == EXPECTED_PLAN
    plan_text = PDDLWriter(back).get_plan(plan_back)
    assert "r1_0" in plan_text
    assert plan_from_pddl_text(exported, "; a comment\n" + plan_text.upper()) == EXPECTED_PLAN


def test_stochastic_rule_is_determinised_with_a_comment(tmp_path: Path) -> None:
    exported = model_to_up_problem(MODEL, UNIVERSE, INIT, GOAL)
    domain, _ = write_pddl(
        exported, tmp_path / "d.pddl", tmp_path / "p.pddl", comment="learned from 3 traces"
    )
    head = domain.read_text().splitlines()[:3]
    assert head[0] == "; learned from 3 traces"
    assert head[1] == (
        "; Pick_1: exported most likely outcome (p=0.80) of 2 outcomes (PDDL action pick_1)"
    )
    pick = exported.problem.action("Pick_1")
    assert [str(e) for e in pick.effects] == ["HasKey(X, C) := false"]


def test_overwrite_is_refused_unless_asked(tmp_path: Path) -> None:
    exported = model_to_up_problem(MODEL, UNIVERSE, INIT, GOAL)
    domain, problem = tmp_path / "d.pddl", tmp_path / "p.pddl"
    domain.write_text("keep me")
    with pytest.raises(RefusingToOverwrite):
        write_pddl(exported, domain, problem)
    assert domain.read_text() == "keep me" and not problem.exists()
    write_pddl(exported, domain, problem, overwrite=True)
    assert domain.read_text().startswith("; Pick_1")
    with pytest.raises(RefusingToOverwrite):
        write_pddl(exported, tmp_path / "other.pddl", problem)
    assert not (tmp_path / "other.pddl").exists()


def test_goal_none_and_bad_atoms() -> None:
    exported = model_to_up_problem(MODEL, UNIVERSE, INIT)
    assert exported.problem.goals == []
    with pytest.raises(ValueError, match="unknown objects"):
        model_to_up_problem(MODEL, UNIVERSE, INIT | {Atom("At", ("r9",))})
    with pytest.raises(ValueError, match="unknown predicate"):
        model_to_up_problem(MODEL, UNIVERSE, INIT, [Atom("Open", ("r1",))])


def test_rules_of_one_operator_stay_distinct_and_unapplicable_plans_fail() -> None:
    second = Rule(
        "fromto_1",  # collides with FromTo_1 once lowercased
        "FromTo",
        (("X", "room"), ("Y", "room")),
        2,
        (Literal(A("At", ("X",))), Literal(A("Connect", ("Y", "X")))),
        (Outcome(Effect(frozenset({A("At", ("Y",))}), frozenset({A("At", ("X",))}))),),
    )
    model = LearnedModel(SIGNATURE, (FROM_TO, second, PICK))
    exported = model_to_up_problem(model, UNIVERSE, INIT)
    assert {a.rule for a in exported.actions.values()} == {"FromTo_1", "fromto_1", "Pick_1"}
    assert len(set(exported.pddl_actions)) == 3
    assert any("2 rules exported as separate actions" in n for n in exported.notes)
    with pytest.raises(ValueError, match="not applicable"):
        ground_actions_to_up_plan(exported, [GroundAction("FromTo", ("R1", "and"))], INIT)


def test_ill_typed_rule_is_reported() -> None:
    sloppy = Rule(
        "Pick_2",
        "Pick",
        (("X", "room"), ("C", "room")),  # HasKey wants a colour second
        1,
        (Literal(A("HasKey", ("X", "C"))),),
        (Outcome(Effect(delete=frozenset({A("HasKey", ("X", "C"))}))),),
    )
    with pytest.raises(ValueError, match="Pick_2.*ill-typed"):
        model_to_up_problem(LearnedModel(SIGNATURE, (sloppy,)), UNIVERSE, INIT)
    exported = model_to_up_problem(LearnedModel(SIGNATURE, (PICK,)), UNIVERSE, INIT)
    assert "FromTo: no rules, not exported" in exported.notes
