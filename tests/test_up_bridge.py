"""The UP bridge against UP itself: the true model must predict UP's simulator exactly."""

from __future__ import annotations

import random
from functools import cache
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
    _dedupe_predicate_variables,
    goal_atoms_from_up,
    initial_state_from_up,
    model_from_up,
    read_pddl_problem,
    signature_from_up,
    state_from_up,
    universe_from_up,
)
from skills.pddl.world import UPWorld, random_walk_dataset

get_environment().credits_stream = None

IPC = Path("/work/shared/benchmarks/ipc")
FIRST_PROBLEM = {
    "blocks": "probBLOCKS-4-0.pddl",
    "gripper": "prob01.pddl",
    "miconic": "s2-0.pddl",
    "logistics00": "probLOGISTICS-4-0.pddl",
    "depot": "p01.pddl",
    "visitall-opt11-strips": "problem03-full.pddl",
}

pytestmark = pytest.mark.skipif(not IPC.is_dir(), reason="IPC benchmarks not available")


@cache
def ipc_problem(domain: str, problem: str | None = None) -> Problem:
    folder = IPC / domain
    return read_pddl_problem(folder / "domain.pddl", folder / (problem or FIRST_PROBLEM[domain]))


def _matches(model_rules: list, world: UPWorld, action: GroundAction) -> bool:
    index = StateIndex(world.labels(), world.universe)
    return any(next(rule.bindings(index, action), None) is not None for rule in model_rules)


@pytest.mark.parametrize("domain", sorted(FIRST_PROBLEM))
def test_true_model_predicts_simulator(domain: str) -> None:
    problem = ipc_problem(domain)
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
        assert result.cost == 1.0
    assert applicable > 50 and inapplicable > 50
    assert state_from_up(problem, world.up_state) == world.labels()


def test_local_actions_are_applicable_groundings() -> None:
    problem = ipc_problem("gripper")
    world = UPWorld(problem)
    assert isinstance(world, SymbolicWorld)
    world.reset()
    local = world.local_actions()
    everything = world.all_actions()
    assert set(local) <= set(everything)
    assert len(everything) == world.action_count() == len(set(everything))
    assert [world.action_at(i) for i in range(len(everything))] == everything
    assert GroundAction("move", ("rooma", "roomb")) in local
    assert GroundAction("move", ("roomb", "rooma")) not in local


def test_execute_rejects_what_is_not_a_grounding() -> None:
    world = UPWorld(ipc_problem("visitall-opt11-strips"))
    with pytest.raises(ValueError, match="unknown operator"):
        world.execute(GroundAction("fly", ("loc-x0-y0",)))
    with pytest.raises(ValueError, match="takes 2 arguments"):
        world.execute(GroundAction("move", ("loc-x0-y0",)))
    with pytest.raises(ValueError, match="not an object of type place"):
        world.execute(GroundAction("move", ("loc-x0-y0", "nowhere")))


def test_signature_and_universe() -> None:
    gripper = ipc_problem("gripper")
    sig = signature_from_up(gripper)
    assert sig.types == ("object",)
    assert sig.predicate("at").types == ("object", "object")
    assert str(sig.operator("pick")) == "pick(obj,room,gripper)"
    universe = universe_from_up(gripper)
    assert universe.of_type("object") == (
        "rooma", "roomb", "ball4", "ball3", "ball2", "ball1", "left", "right"
    )
    assert signature_from_json(signature_to_json(sig)) == sig

    visitall = ipc_problem("visitall-opt11-strips")
    typed = signature_from_up(visitall)
    assert dict(typed.type_parents) == {"object": None, "place": "object"}
    assert typed.operator("move").parameters == (("curpos", "place"), ("nextpos", "place"))
    assert typed.predicate("connected").types == ("place", "place")
    assert all(o.type == "place" for o in universe_from_up(visitall))


def test_initial_state_and_goal() -> None:
    gripper = ipc_problem("gripper")
    init = initial_state_from_up(gripper)
    assert Atom("at-robby", ("rooma",)) in init and len(init) == 15
    assert goal_atoms_from_up(gripper) == tuple(
        Atom("at", (b, "roomb")) for b in ("ball4", "ball3", "ball2", "ball1")
    )


def test_logistics_predicate_with_repeated_variable() -> None:
    # UP 1.3's reader turns `(in ?obj ?obj)` into a unary fluent and then fails.
    problem = ipc_problem("logistics00")
    assert problem.fluent("in").arity == 2
    domain_text = (IPC / "logistics00" / "domain.pddl").read_text()
    assert "(in ?obj ?obj_2)" in _dedupe_predicate_variables(domain_text)
    for domain in ("blocks", "gripper", "miconic", "depot"):
        text = (IPC / domain / "domain.pddl").read_text()
        assert _dedupe_predicate_variables(text) == text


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
    (rule,) = model.operators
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


def test_random_walk_is_reproducible_and_has_failures() -> None:
    problem = ipc_problem("gripper")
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
    # move(rooma, rooma))
    assert 0 < first.metadata["failed_steps"] <= sum(not t.changed for t in first)
    assert any(t.changed for t in first)
    model = model_from_up(problem)
    assert model.accuracy(first.transitions, first.universe) == 1.0


def test_random_walk_local_only_never_fails() -> None:
    data = random_walk_dataset(
        ipc_problem("blocks"), 2, 30, seed=0, local_probability=1.0, progress=True
    )
    assert data.metadata["failed_steps"] == 0
    with pytest.raises(ValueError, match="local_probability"):
        random_walk_dataset(ipc_problem("blocks"), 1, 1, seed=0, local_probability=1.5)


def test_plain_up_reader_agrees_where_it_works() -> None:
    folder = IPC / "gripper"
    plain = PDDLReader().parse_problem(str(folder / "domain.pddl"), str(folder / "prob01.pddl"))
    assert signature_from_up(plain) == signature_from_up(ipc_problem("gripper"))
