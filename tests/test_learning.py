"""Operator learning recovers the world's rules: Room as in the paper, and real IPC domains."""

from __future__ import annotations

from pathlib import Path

import pytest

from learners import learn_model
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom, GroundAction
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.engines.solve import solve, validate_plan
from ltl2pddl.io.pddl_reader import (
    goal_atoms_from_up,
    initial_state_from_up,
    read_pddl_problem,
    universe_from_up,
)
from ltl2pddl.io.pddl_writer import model_to_up_problem
from ltl2pddl.io.plans import plan_to_ground_actions, up_plan_from_ground_actions
from skills.pddl.world import random_walk_dataset
from skills.room import RoomWorld
from tests.worlds import Corridor

IPC = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "ipc"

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


@pytest.mark.parametrize("seed", range(10))
def test_room_rules_match_the_paper_and_predict_held_out_data(seed: int) -> None:
    world = RoomWorld()
    data = collect_dataset(world, trajectories=50, max_steps=100, seed=seed)
    model = learn_model(data, seed=seed, progress=False)
    assert {rule.format() for rule in model.operators} == PAPER_RULES
    held_out = collect_dataset(world, trajectories=10, max_steps=100, seed=10_000 + seed)
    assert len(held_out) == 1000
    assert sum(not t.changed for t in held_out) > 100  # failed operators are part of it
    assert model.accuracy(held_out.transitions, held_out.universe) == 1.0


def test_learning_is_reproducible_and_survives_a_round_trip(tmp_path: Path) -> None:
    world = RoomWorld()
    data = collect_dataset(world, trajectories=20, max_steps=100, seed=4)
    first = learn_model(data, seed=4, progress=False)
    second = learn_model(data, seed=4, progress=False)
    assert first.operators == second.operators
    first.save(tmp_path / "model.json")
    assert LearnedModel.load(tmp_path / "model.json").operators == first.operators


def test_intersect_baseline_keeps_coincidences() -> None:
    """The baseline works behind the same API but cannot drop what always co-occurs."""
    world = RoomWorld()
    data = collect_dataset(world, trajectories=50, max_steps=100, seed=0)
    model = learn_model(data, method="intersect", progress=False)
    assert len(model.operators) == 3
    literals = {str(lit) for rule in model.operators for lit in rule.precondition}
    assert "Visited(X)" in literals  # true whenever At(X): a coincidence, not a cause
    assert not any(lit.exists for rule in model.operators for lit in rule.precondition)


def test_unknown_method_is_named() -> None:
    world = RoomWorld()
    data = collect_dataset(world, trajectories=1, max_steps=5, seed=0)
    with pytest.raises(ValueError, match="unknown learning method 'svm'.*lnn, intersect"):
        learn_model(data, method="svm", progress=False)


def _problems(domain: str) -> list[Path]:
    folder = IPC / domain
    return sorted(p for p in folder.glob("*.pddl") if p.name != "domain.pddl")


@pytest.mark.parametrize("domain", ["blocks", "gripper", "miconic"])
def test_ipc_domain_learned_from_traces_gives_valid_plans(domain: str) -> None:
    """Learned from random walks, the exported domain solves every problem of the folder,
    and each plan is valid on the *original* IPC domain."""
    problems = [read_pddl_problem(IPC / domain / "domain.pddl", p) for p in _problems(domain)]
    assert len(problems) >= 6
    train = [random_walk_dataset(p, 20, 100, seed=i) for i, p in enumerate(problems[:3])]
    model = learn_model(train, progress=False)
    for problem in problems:
        exported = model_to_up_problem(
            model, universe_from_up(problem), initial_state_from_up(problem),
            goal_atoms_from_up(problem),
        )
        result = solve(exported.problem, "fast-downward", timeout=60)
        assert result.solved, f"{problem.name}: {result.status} {result.message}"
        plan = plan_to_ground_actions(exported, result.plan)
        ok, reason = validate_plan(problem, up_plan_from_ground_actions(problem, plan))
        assert ok, f"{problem.name}: plan invalid on the original domain: {reason}"


def test_stochastic_outcome_probability_is_estimated() -> None:
    world = Corridor(move=0.8, seed=1)
    data = collect_dataset(world, trajectories=40, max_steps=100, seed=1)
    model = learn_model(data, progress=False)
    (rule,) = model.operators
    assert {str(lit) for lit in rule.precondition} == {"At(X)", "Adj(X,Y)"}
    assert rule.outcomes[0].probability == pytest.approx(0.8, abs=0.04)
    s = world.reset()
    dist = dict(model.distribution(s, GroundAction("Step", ("c1", "c2")), world.universe))
    moved = (s - {Atom("At", ("c1",))}) | {Atom("At", ("c2",))}
    assert dist[moved] == pytest.approx(0.8, abs=0.04)
    assert dist[s] == pytest.approx(0.2, abs=0.04)
    exported = model_to_up_problem(model, world.universe, s, [Atom("At", ("c3",))])
    assert "most likely outcome (p=0.8" in exported.domain_pddl
