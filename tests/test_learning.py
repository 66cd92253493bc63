"""Operator learning recovers the world's rules: Room as in the paper, and PDDL domains
written by hand (tests/pddl/) from random walks in UP's simulator."""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path

import pytest

from learners import LNNConfig, learn_model
from ltl2pddl.app.cli import build_parser
from ltl2pddl.app.domains import room_model
from ltl2pddl.app.reports import noise_line
from ltl2pddl.core.rules import Rule
from ltl2pddl.core.symbols import Atom, GroundAction
from ltl2pddl.data.collect import collect_dataset, held_out_seed
from ltl2pddl.engines.solve import solve, validate_plan
from ltl2pddl.io.model_file import load_model, save_model
from ltl2pddl.io.pddl_reader import (
    goal_atoms_from_up,
    initial_state_from_up,
    universe_from_up,
)
from ltl2pddl.io.pddl_writer import model_to_up_problem
from ltl2pddl.io.plans import plan_to_ground_actions, up_plan_from_ground_actions
from skills.pddl.world import random_walk_dataset
from skills.room import RoomWorld
from tests.pddl_problems import ProblemFiles
from tests.worlds import Corridor

# The paper's three FromTo rules in our notation. Beyond the paper's text they say
# what the paper leaves implicit: the agent leaves X (¬At(X)), an opened door opens
# both ways (Connect(Y,X), ¬Lock(Y,X,C)), and the plain move excludes key rooms
# (¬∃C RoomHasKey(X,C)) so that the rules of FromTo never overlap.
PAPER_RULES = {
    "FromTo(X,Y): pre At(X), Connect(X,Y), ¬∃C RoomHasKey(X,C); "
    "eff At(Y), Visited(Y), ¬At(X)",
    "FromTo(X,Y): pre At(X), Connect(X,Y), RoomHasKey(X,C); "
    "eff At(Y), HasKey(C), Visited(Y), ¬At(X), ¬RoomHasKey(X,C)",
    "FromTo(X,Y): pre At(X), Lock(X,Y,C), HasKey(C); "
    "eff At(Y), Connect(X,Y), Connect(Y,X), Visited(Y), ¬At(X), ¬Lock(X,Y,C), ¬Lock(Y,X,C)",
}


def _required(rule: Rule) -> Rule:
    """``rule`` without the literals it keeps for safety."""
    return replace(rule, precondition=rule.required_precondition, kept_for_safety=())


# Seed 0 in the fast tier, all ten in the full suite.
@pytest.mark.parametrize(
    "seed", [0, *(pytest.param(s, marks=pytest.mark.slow) for s in range(1, 10))]
)
def test_room_rules_match_the_paper_and_predict_held_out_data(
    seed: int, request: pytest.FixtureRequest
) -> None:
    world = RoomWorld()
    # the session's ``room_model`` is exactly the seed-0 run: learn it once
    model = request.getfixturevalue("room_model") if seed == 0 else room_model(seed)
    # what the data required is the paper's; a seed whose walks never showed, say, a door
    # opened into a room visited another way keeps ¬Visited(Y) for safety on top (the
    # held-out check below would catch a kept literal that a held-out success contradicts)
    assert {_required(rule).format() for rule in model.rules} == PAPER_RULES
    held_out = collect_dataset(world, trajectories=10, max_steps=100, seed=held_out_seed(seed))
    assert len(held_out) == 1000
    assert sum(not t.changed for t in held_out) > 100  # failed operators are part of it
    assert model.accuracy(held_out.transitions, held_out.universe) == 1.0
    # clean data: nothing is read as noise, and `ltl2pddl learn` says nothing of it
    assert all(c["noisy"] == 0 for c in model.metadata["clusters"])
    assert noise_line(model.metadata) is None


def test_learning_is_reproducible_and_survives_a_round_trip(tmp_path: Path) -> None:
    world = RoomWorld()
    data = collect_dataset(world, trajectories=20, max_steps=100, seed=4)
    first = learn_model(data, seed=4, progress=False)
    second = learn_model(data, seed=4, progress=False)
    assert first.rules == second.rules
    save_model(first, tmp_path / "model.json")
    assert load_model(tmp_path / "model.json").rules == first.rules


def test_intersect_baseline_keeps_coincidences() -> None:
    """The baseline works behind the same API but cannot drop what always co-occurs."""
    world = RoomWorld()
    data = collect_dataset(world, trajectories=50, max_steps=100, seed=0)
    model = learn_model(data, method="intersect", progress=False)
    assert len(model.rules) == 3
    literals = {str(lit) for rule in model.rules for lit in rule.precondition}
    assert "Visited(X)" in literals  # true whenever At(X): a coincidence, not a cause
    assert not any(lit.exists for rule in model.rules for lit in rule.precondition)


def test_unknown_method_is_named() -> None:
    world = RoomWorld()
    data = collect_dataset(world, trajectories=1, max_steps=5, seed=0)
    with pytest.raises(ValueError, match="unknown learning method 'svm'.*lnn, intersect"):
        learn_model(data, method="svm", progress=False)


@pytest.mark.slow
def test_hyper_parameters_come_from_one_config_and_single_ones_can_be_overridden() -> None:
    """``learn_model(data, epochs=...)`` and ``learn_model(data, config=...)`` are the same
    run; the model says which hyper-parameters made it, and a misspelt one is refused."""
    world = RoomWorld()
    data = collect_dataset(world, trajectories=20, max_steps=100, seed=4)
    by_keyword = learn_model(data, seed=4, epochs=60, l2=1e-2, progress=False)
    by_config = learn_model(data, seed=4, config=LNNConfig(epochs=60, l2=1e-2), progress=False)
    assert by_keyword.rules == by_config.rules
    recorded = by_keyword.metadata["hyper_parameters"]
    assert recorded == {**asdict(LNNConfig(epochs=60, l2=1e-2)), "seed": 4}
    assert recorded["conjunctions"] == LNNConfig().conjunctions  # the rest: the defaults
    with pytest.raises(ValueError, match="unknown logic-network hyper-parameter.*epoch.*known"):
        learn_model(data, epoch=60, progress=False)
    with pytest.raises(ValueError, match="epochs must be an int >= 1, got 0"):
        learn_model(data, epochs=0, progress=False)
    with pytest.raises(ValueError, match="intersect learner takes no hyper-parameters"):
        learn_model(data, method="intersect", epochs=60, progress=False)


def test_command_line_defaults_are_the_config_defaults() -> None:
    args = build_parser().parse_args(["learn", "--out", "unused"])
    assert (args.epochs, args.conjunctions) == (LNNConfig().epochs, LNNConfig().conjunctions)


@pytest.mark.engines
@pytest.mark.parametrize("domain", ["blocks", "porter", "lift", "transport", "doors"])
def test_pddl_domain_learned_from_traces_gives_valid_plans(
    domain: str, pddl_files: ProblemFiles
) -> None:
    """Learned from random walks in the three smallest problems, the exported domain solves
    the three larger ones, and each plan is valid on the *original* domain: untyped STRIPS
    (blocks, porter, lift) and typed with negative preconditions (transport, doors)."""
    problems = [pddl_files.read(domain, i) for i in range(6)]
    train = [random_walk_dataset(p, 20, 100, seed=i) for i, p in enumerate(problems[:3])]
    model = learn_model(train, progress=False)
    for problem in problems[3:]:
        exported = model_to_up_problem(
            model, universe_from_up(problem), initial_state_from_up(problem),
            goal_atoms_from_up(problem),
        )
        result = solve(exported.problem, "fast-downward", timeout=60)
        assert result.solved, f"{problem.name}: {result.status} {result.message}"
        plan = plan_to_ground_actions(exported, result.plan)
        assert plan, f"{problem.name}: the goal is not true at the start"
        ok, reason = validate_plan(problem, up_plan_from_ground_actions(problem, plan))
        assert ok, f"{problem.name}: plan invalid on the original domain: {reason}"


def test_stochastic_outcome_probability_is_estimated() -> None:
    world = Corridor(move=0.8, seed=1)
    data = collect_dataset(world, trajectories=40, max_steps=100, seed=1)
    model = learn_model(data, progress=False)
    (rule,) = model.rules
    assert {str(lit) for lit in rule.required_precondition} == {"At(X)", "Adj(X,Y)"}
    # what held at every step and no failure tested: the corridor's invariants
    assert {str(lit) for lit in rule.kept_for_safety} <= {
        "Adj(Y,X)", "¬At(Y)", "¬Adj(X,X)", "¬Adj(Y,Y)"}
    assert rule.outcomes[0].probability == pytest.approx(0.8, abs=0.04)
    s = world.reset()
    dist = dict(model.distribution(s, GroundAction("Step", ("c1", "c2")), world.universe))
    moved = (s - {Atom("At", ("c1",))}) | {Atom("At", ("c2",))}
    assert dist[moved] == pytest.approx(0.8, abs=0.04)
    assert dist[s] == pytest.approx(0.2, abs=0.04)
    exported = model_to_up_problem(model, world.universe, s, [Atom("At", ("c3",))])
    assert "most likely outcome (p=0.8" in exported.domain_pddl


def test_deletes_that_depend_on_where_the_agent_was_make_one_rule() -> None:
    """A pointer that goes to one of three places: going to A deletes AtB() coming from B
    and AtC() coming from C. One rule deleting both is the operator (PDDL deletes a false
    atom to no effect); without merging, the learner gave one rule per place it came
    from, each requiring that place (and from nowhere, a coincidence of the start)."""
    from ltl2pddl.core.symbols import (
        OperatorSignature,
        Predicate,
        Signature,
        Transition,
        Universe,
    )

    places = ("A", "B", "C")
    signature = Signature(
        name="pointer",
        predicates=tuple(Predicate(f"At{x}", ()) for x in places)
        + tuple(Predicate(f"Seen{x}", ()) for x in places),
        operators=tuple(OperatorSignature(f"Go{x}", ()) for x in places),
    )
    universe = Universe(signature, ())
    transitions = []
    for here in (None, *places):
        for seen in ((), ("A",), ("A", "B"), ("A", "B", "C")):
            if here is not None and here not in seen:
                continue
            state = frozenset({Atom(f"Seen{x}", ()) for x in seen}
                              | ({Atom(f"At{here}", ())} if here else set()))
            for target in places:
                after = state if target == here else frozenset(
                    {a for a in state if not a.predicate.startswith("At")}
                    | {Atom(f"At{target}", ()), Atom(f"Seen{target}", ())})
                transitions.append(Transition(state, GroundAction(f"Go{target}", ()), after))
    model = learn_model(transitions, universe, seed=0, progress=False)
    assert sorted(str(r.outcomes[0].effect) for r in model.rules) == [
        f"At{x}(), Seen{x}(), " + ", ".join(f"¬At{y}()" for y in places if y != x)
        for x in places]
    # going anywhere always works: no failure requires a condition; GoX was only ever seen
    # to change a state away from X (at X it changes nothing), so ¬AtX is kept for safety
    assert all(not r.required_precondition for r in model.rules)
    assert sorted(", ".join(map(str, r.kept_for_safety)) for r in model.rules) == [
        f"¬At{x}()" for x in places]
    assert model.accuracy(transitions, universe) == 1.0


def test_one_skill_failure_among_many_successes_is_noise_not_a_precondition() -> None:
    """Measured in the Reacher (layout 4, K=100): one ``GoToRed()`` the controller failed,
    from a state without ``BlueVisited()``, against 83 successes there and 1669 with it.
    The class-balanced training weights let that one failure weigh as much as every
    success, and the network read out ``pre BlueVisited()``. By the errors on the
    transitions, ``(always)`` is right (1 error against 98): the rule must say so, with
    the failure kept as the outcome's small probability of no change."""
    from ltl2pddl.core.symbols import (
        OperatorSignature,
        Predicate,
        Signature,
        Transition,
        Universe,
    )

    signature = Signature(name="noisy", predicates=(Predicate("Seen", ()), Predicate("Done", ())),
                          operators=(OperatorSignature("Go", ()),))
    universe = Universe(signature, ())
    seen, done = Atom("Seen", ()), Atom("Done", ())
    go = GroundAction("Go", ())
    before_seen, before_none = frozenset({seen}), frozenset()
    transitions = ([Transition(before_seen, go, before_seen | {done})] * 1669
                   + [Transition(before_none, go, frozenset({done}))] * 83
                   + [Transition(before_none, go, before_none)])  # the controller failed
    model = learn_model(transitions, universe, seed=0, progress=False)
    (rule,) = model.rules
    assert rule.required_precondition == ()
    # Done never held before a Go: kept, for safety only
    assert [str(lit) for lit in rule.kept_for_safety] == ["¬Done()"]
    assert rule.outcomes[0].probability == pytest.approx(1752 / 1753)
    assert model.accuracy(transitions, universe) == pytest.approx(1752 / 1753)
    exact = [t for t in transitions if t.changed]  # without the failure the rule is exact
    assert learn_model(exact, universe, seed=0, progress=False).rules[0].required_precondition == ()
