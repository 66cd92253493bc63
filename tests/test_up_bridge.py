"""The UP bridge against UP itself: the true model must predict UP's simulator exactly."""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import pytest
from unified_planning.io import PDDLReader
from unified_planning.model import Problem
from unified_planning.shortcuts import (
    BoolType,
    Exists,
    Fluent,
    InstantaneousAction,
    IntType,
    Not,
    Object,
    Or,
    UserType,
    Variable,
    get_environment,
)

from ltl2pddl.core.rules import StateIndex
from ltl2pddl.core.symbols import Atom, GroundAction
from ltl2pddl.core.world import SymbolicWorld
from ltl2pddl.io.codec import signature_from_json, signature_to_json
from ltl2pddl.io.pddl_reader import (
    UnsupportedPDDLFeature,
    goal_atoms_from_up,
    initial_state_from_up,
    model_from_up,
    read_pddl_problem,
    signature_from_up,
    state_from_up,
    universe_from_up,
)
from skills.pddl.world import UPWorld, random_walk_dataset
from tests.pddl_problems import DOMAINS, ProblemFiles, domain_file

get_environment().credits_stream = None

def _matches(model_rules: list, world: UPWorld, action: GroundAction) -> bool:
    index = StateIndex(world.labels(), world.universe)
    return any(next(rule.bindings(index, action), None) is not None for rule in model_rules)


@pytest.mark.parametrize("domain", DOMAINS)
def test_true_model_predicts_simulator(domain: str, pddl_files: ProblemFiles) -> None:
    problem = pddl_files.read(domain, 1)
    model = model_from_up(problem)
    world = UPWorld(problem)
    universe = world.universe
    rng = random.Random(7)
    world.reset()
    applicable = inapplicable = 0
    for step in range(300):
        local = world.local_actions()
        if step % 25 == 0:
            assert local == world.check_local_actions(), "incremental applicability drifted"
            assert state_from_up(problem, world.up_state) == world.labels()
        action = rng.choice(local) if local and rng.random() < 0.5 else world.sample_action(rng)
        before = world.labels()
        expected = model.predict(before, action, universe)
        matched = _matches(model.rules_for(action.operator), world, action)
        result = world.execute(action)
        assert result.success == matched, f"{action} in {sorted(map(str, before))}"
        assert result.state == expected, f"{action}: model and simulator disagree"
        assert (action in local) == result.success
        if result.success:
            applicable += 1
        else:
            inapplicable += 1
            assert result.state == before
            assert not world.simulator_applicable(action), f"{action}: UP would apply it"
        assert result.cost == 1.0
    assert applicable > 50 and inapplicable > 50
    assert state_from_up(problem, world.up_state) == world.labels()


TWO_CRATES_AT_THE_HUB = """
(define (problem two-crates) (:domain transport)
  (:objects truck1 - truck crate1 crate2 - cargo)
  (:init (parked truck1 hub) (stored crate1 hub) (stored crate2 hub))
  (:goal (and (aboard crate2 truck1))))
"""


def test_negative_precondition_holds_in_the_simulator_and_the_model(tmp_path: Path) -> None:
    """transport: a vehicle carries one cargo at a time, ``(not (full ?v))``."""
    path = tmp_path / "two-crates.pddl"
    path.write_text(TWO_CRATES_AT_THE_HUB)
    problem = read_pddl_problem(domain_file("transport"), path)
    model = model_from_up(problem)
    world = UPWorld(problem)
    state = world.reset()
    steps = [("load", "crate1", True), ("load", "crate2", False), ("unload", "crate1", True),
             ("load", "crate2", True)]
    for operator, crate, succeeds in steps:
        action = GroundAction(operator, (crate, "truck1", "hub"))
        result = world.execute(action)
        assert result.success == succeeds, action
        assert result.state == model.predict(state, action, world.universe), action
        state = result.state
    assert Atom("aboard", ("crate2", "truck1")) in state
    assert Atom("stored", ("crate1", "hub")) in state


def test_local_actions_are_applicable_groundings(pddl_files: ProblemFiles) -> None:
    problem = pddl_files.read("porter")
    world = UPWorld(problem)
    assert isinstance(world, SymbolicWorld)
    world.reset()
    local = world.local_actions()
    everything = world.all_actions()
    assert set(local) <= set(everything)
    assert len(everything) == world.action_count() == len(set(everything))
    assert [world.action_at(i) for i in range(len(everything))] == everything
    assert GroundAction("go", ("rooma", "roomb")) in local
    assert GroundAction("go", ("roomb", "rooma")) not in local


def test_execute_rejects_what_is_not_a_grounding(pddl_files: ProblemFiles) -> None:
    world = UPWorld(pddl_files.read("transport"))
    with pytest.raises(ValueError, match="unknown operator"):
        world.execute(GroundAction("fly", ("truck1",)))
    with pytest.raises(ValueError, match="takes 3 arguments"):
        world.execute(GroundAction("drive", ("truck1", "hub")))
    with pytest.raises(ValueError, match="not an object of type place"):
        world.execute(GroundAction("drive", ("truck1", "hub", "nowhere")))
    # the cart is a vehicle, not a truck: drive's parameter type is checked with subtypes
    with pytest.raises(ValueError, match="not an object of type truck"):
        world.execute(GroundAction("drive", ("cart", "hub", "depot1")))


def test_signature_and_universe(pddl_files: ProblemFiles) -> None:
    porter = pddl_files.read("porter")  # rooms a-b, parcels 1-2
    sig = signature_from_up(porter)
    assert sig.types == ("object",)
    assert sig.predicate("lies-in").types == ("object", "object")
    assert sig.predicate("room").types == ("object",)
    assert str(sig.operator("pick")) == "pick(p,r,h)"
    universe = universe_from_up(porter)
    assert universe.of_type("object") == ("rooma", "roomb", "parcel1", "parcel2", "left", "right")
    assert signature_from_json(signature_to_json(sig)) == sig

    transport = pddl_files.read("transport")
    typed = signature_from_up(transport)
    assert dict(typed.type_parents) == {
        "object": None, "place": "object", "vehicle": "object", "cargo": "object",
        "depot": "place", "truck": "vehicle",
    }
    assert typed.operator("drive").parameters == (("t", "truck"), ("from", "place"),
                                                  ("to", "place"))
    assert typed.operator("unload").parameters[2] == ("d", "depot")
    assert typed.predicate("parked").types == ("vehicle", "place")
    assert signature_from_json(signature_to_json(typed)) == typed
    places = universe_from_up(transport)
    assert set(places.of_type("depot")) == {"hub", "depot1", "depot2"}  # with the constant
    assert set(places.of_type("place")) == {"hub", "depot1", "depot2", "town1", "town2"}
    assert places.of_type("vehicle") == ("truck1", "truck2", "cart")
    assert places.of_type("truck") == ("truck1", "truck2")


def test_initial_state_and_goal(pddl_files: ProblemFiles) -> None:
    porter = pddl_files.read("porter")
    init = initial_state_from_up(porter)
    assert Atom("robot-in", ("rooma",)) in init and Atom("hand-empty", ()) not in init
    # 2 rooms, 2 parcels, 2 hands, 2 empty hands, the robot, where the 2 parcels lie
    assert len(init) == 11
    goal = goal_atoms_from_up(porter)
    assert [a.args[0] for a in goal] == ["parcel1", "parcel2"]
    for atom in goal:
        assert atom.predicate == "lies-in" and atom not in init
    transport = pddl_files.read("transport")
    assert Atom("parked", ("cart", "hub")) in initial_state_from_up(transport)


def test_predicate_declared_with_a_repeated_variable_is_read(pddl_files: ProblemFiles) -> None:
    """lift declares ``(above ?floor ?floor)``; unified-planning 1.3 alone makes it unary
    and then fails on its uses. Our reader keeps it binary and the rules intact."""
    problem = read_pddl_problem(domain_file("lift"), pddl_files.paths("lift")[0])
    assert problem.fluent("above").arity == 2
    assert signature_from_up(problem).predicate("above").types == ("object", "object")
    (rise,) = model_from_up(problem).rules_for("rise")
    assert "above(from,to)" in rise.format()
    (sink,) = model_from_up(problem).rules_for("sink")
    assert "above(to,from)" in sink.format()


def test_plain_up_reader_agrees_where_it_works(pddl_files: ProblemFiles) -> None:
    """Where no declaration repeats a variable, our reader reads what UP's reader reads."""
    for domain in ("blocks", "porter", "transport"):
        path = pddl_files.paths(domain)[0]
        plain = PDDLReader().parse_problem(str(domain_file(domain)), str(path))
        ours = pddl_files.read(domain)
        assert signature_from_up(plain) == signature_from_up(ours), domain
        assert model_from_up(plain).rules == model_from_up(ours).rules, domain
        assert initial_state_from_up(plain) == initial_state_from_up(ours), domain


def _tiny_problem() -> tuple[Problem, Any, Any]:
    thing = UserType("thing")
    problem = Problem("tiny")
    on = Fluent("on", BoolType(), x=thing)
    problem.add_fluent(on, default_initial_value=False)
    a, b = Object("a", thing), Object("b", thing)
    problem.add_objects([a, b])
    return problem, on, thing


def test_int_fluent_is_refused_by_name() -> None:
    problem, _, thing = _tiny_problem()
    problem.add_fluent(Fluent("level", IntType(0, 5), x=thing), default_initial_value=0)
    with pytest.raises(UnsupportedPDDLFeature, match="'level'.*only boolean fluents"):
        signature_from_up(problem)
    with pytest.raises(UnsupportedPDDLFeature):
        UPWorld(problem)


def test_conditional_effect_is_refused_by_name() -> None:
    problem, on, thing = _tiny_problem()
    act = InstantaneousAction("flip", x=thing, y=thing)
    x, y = act.parameters
    act.add_effect(on(y), True, condition=on(x))
    problem.add_action(act)
    with pytest.raises(UnsupportedPDDLFeature, match="'flip' has a conditional effect"):
        model_from_up(problem)


def test_disjunctive_precondition_and_negative_goal_are_refused() -> None:
    problem, on, thing = _tiny_problem()
    act = InstantaneousAction("either", x=thing, y=thing)
    x, y = act.parameters
    act.add_precondition(Or(on(x), on(y)))
    act.add_effect(on(x), True)
    problem.add_action(act)
    with pytest.raises(UnsupportedPDDLFeature, match="disjunctive precondition"):
        model_from_up(problem)
    goal_problem, on2, _ = _tiny_problem()
    goal_problem.add_goal(Not(on2(goal_problem.object("a"))))
    with pytest.raises(UnsupportedPDDLFeature, match="positive ground atom"):
        goal_atoms_from_up(goal_problem)


def test_existential_precondition_in_true_model() -> None:
    problem, on, thing = _tiny_problem()
    grab = InstantaneousAction("grab", x=thing)
    (x,) = grab.parameters
    z = Variable("z", thing)
    grab.add_precondition(Not(Exists(on(z), z)))  # nothing is on yet
    grab.add_effect(on(x), True)
    problem.add_action(grab)
    model = model_from_up(problem)
    (rule,) = model.rules
    (literal,) = rule.precondition
    assert not literal.positive and literal.exists == (("z", "thing"),)
    world = UPWorld(problem)
    world.reset()
    assert world.local_actions() == [GroundAction("grab", ("a",)), GroundAction("grab", ("b",))]
    first = world.execute(GroundAction("grab", ("a",)))
    assert first.success and first.state == frozenset({Atom("on", ("a",))})
    assert world.local_actions() == [] == world.check_local_actions()
    second = world.execute(GroundAction("grab", ("b",)))
    assert not second.success and second.state == first.state
    assert model.predict(first.state, GroundAction("grab", ("b",)), world.universe) == first.state


def test_random_walk_is_reproducible_and_has_failures(
    pddl_files: ProblemFiles,
) -> None:
    problem = pddl_files.read("porter")
    first = random_walk_dataset(problem, trajectories=3, max_steps=40, seed=11)
    again = random_walk_dataset(UPWorld(problem), trajectories=3, max_steps=40, seed=11)
    other = random_walk_dataset(problem, trajectories=3, max_steps=40, seed=12)
    assert first.trajectories == again.trajectories
    assert first.trajectories != other.trajectories
    assert len(first) == 120 and len(first.trajectories) == 3
    init = initial_state_from_up(problem)
    assert all(traj[0].state == init for traj in first.trajectories)
    for traj in first.trajectories:
        for prev, nxt in zip(traj, traj[1:], strict=False):
            assert prev.next_state == nxt.state
    # every failed step leaves the state as it was (successful no-ops also exist:
    # go(rooma, rooma))
    assert 0 < first.metadata["failed_steps"] <= sum(not t.changed for t in first)
    assert any(t.changed for t in first)
    model = model_from_up(problem)
    assert model.accuracy(first.transitions, first.universe) == 1.0


def test_random_walk_local_only_never_fails(pddl_files: ProblemFiles) -> None:
    data = random_walk_dataset(
        pddl_files.read("blocks"), 2, 30, seed=0, local_probability=1.0, progress=True
    )
    assert data.metadata["failed_steps"] == 0
    with pytest.raises(ValueError, match="local_probability"):
        random_walk_dataset(pddl_files.read("blocks"), 1, 1, seed=0, local_probability=1.5)


def test_world_agrees_with_up_on_degenerate_groundings() -> None:
    """The world evaluates preconditions itself; on groundings UP's grounder treats
    specially it must still give UP's answer. ``move(a,a)`` deletes and adds ``on(a)``
    (the add wins); ``look`` has no effects (a successful no-op, as ``model_from_up``
    says); ``clash`` needs ``on(x)`` and ``¬on(x)`` (never applicable)."""
    problem, on, thing = _tiny_problem()
    move = InstantaneousAction("move", x=thing, y=thing)
    x, y = move.parameters
    move.add_precondition(on(x))
    move.add_effect(on(x), False)
    move.add_effect(on(y), True)
    look = InstantaneousAction("look", x=thing)
    look.add_precondition(on(look.parameters[0]))
    clash = InstantaneousAction("clash", x=thing)
    clash.add_precondition(on(clash.parameters[0]))
    clash.add_precondition(Not(on(clash.parameters[0])))
    clash.add_effect(on(clash.parameters[0]), True)
    problem.add_actions([move, look, clash])
    problem.set_initial_value(on(problem.object("a")), True)
    model = model_from_up(problem)
    world = UPWorld(problem)
    start = world.reset()
    assert world.local_actions() == [GroundAction("move", ("a", "a")),
                                     GroundAction("move", ("a", "b")),
                                     GroundAction("look", ("a",))]
    assert world.local_actions() == world.check_local_actions()
    for action in (GroundAction("clash", ("a",)), GroundAction("look", ("a",)),
                   GroundAction("move", ("a", "a")), GroundAction("move", ("a", "b"))):
        expected = model.predict(world.labels(), action, world.universe)
        assert world.simulator_applicable(action) == (action in world.local_actions())
        result = world.execute(action)
        assert result.state == expected, action
        assert result.success == (action.operator != "clash"), action
        assert state_from_up(problem, world.up_state) == world.labels()
    assert start == frozenset({Atom("on", ("a",))})
    assert world.labels() == frozenset({Atom("on", ("b",))})
    assert world.local_actions() == world.check_local_actions()
