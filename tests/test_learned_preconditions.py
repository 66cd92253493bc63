"""What learned preconditions say when the data allows several readings, and what that
does to planners: plain literals over negated existentials, Fast Downward's axioms where
a negated existential is needed, and the intersect baseline's blind spot (negative
preconditions), which accuracy hides and plan validity shows."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from learners import learn_model
from ltl2pddl.app.bench.learning import ipc_row
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.engines.registry import ENGINES, LAMA_APPROXIMATE_NEGATIVE_AXIOMS
from ltl2pddl.engines.solve import default_params, solve
from ltl2pddl.io.pddl_reader import (
    goal_atoms_from_up,
    initial_state_from_up,
    read_pddl_problem,
    universe_from_up,
)
from ltl2pddl.io.pddl_writer import ExportedProblem, model_to_up_problem
from skills.pddl.world import random_walk_dataset
from tests.pddl_problems import ProblemFiles, domain_file, porter_problem, suite


def _learn(files: ProblemFiles, domain: str, method: str = "lnn") -> LearnedModel:
    walks = [random_walk_dataset(files.read(domain, i), 20, 100, seed=i) for i in range(3)]
    return learn_model(walks, method=method, progress=False)


def _preconditions(model: LearnedModel, operator: str) -> set[str]:
    (rule,) = model.rules_for(operator)
    return {str(lit) for lit in rule.precondition}


def _export(model: LearnedModel, files: ProblemFiles, domain: str) -> ExportedProblem:
    problem = files.read(domain, 0)
    return model_to_up_problem(model, universe_from_up(problem), initial_state_from_up(problem),
                               goal_atoms_from_up(problem))


@pytest.mark.parametrize(("domain", "operator", "plain", "existential"), [
    ("blocks", "grab", "hand-empty()", "¬∃Z in-hand(Z)"),
    ("transport", "load", "¬full(v)", "¬∃C aboard(C,v)"),
])
def test_a_plain_literal_is_preferred_to_an_equally_consistent_negated_existential(
        domain: str, operator: str, plain: str, existential: str,
        pddl_files: ProblemFiles) -> None:
    """On these walks the network's readout picks the existential (its data cannot tell
    the two apart); the rule keeps the plain literal, so no planner has to ground it."""
    model = _learn(pddl_files, domain)
    pre = _preconditions(model, operator)
    assert plain in pre and existential not in pre, pre
    exported = _export(model, pddl_files, domain)
    assert "exists" not in exported.domain_pddl
    assert default_params(ENGINES["fast-downward"], exported.problem) == {}


def test_a_needed_negated_existential_stays_and_the_export_says_how_to_run_fast_downward(
        room_model: LearnedModel) -> None:
    """Room has no plain literal for "this room holds no key", so the rule keeps
    ¬∃C RoomHasKey(X,C); the domain file then tells a user of Fast Downward the setting,
    and our wrapper uses it."""
    from skills.room import RoomWorld

    assert any(str(lit) == "¬∃C RoomHasKey(X,C)"
               for rule in room_model.rules for lit in rule.precondition)
    world = RoomWorld()
    exported = model_to_up_problem(room_model, world.universe, world.reset(seed=0), [])
    assert "(not (exists" in exported.domain_pddl
    header = [line for line in exported.domain_pddl.splitlines() if line.startswith(";")]
    assert any("axioms=approximate_negative" in line for line in header), header
    assert default_params(ENGINES["fast-downward"], exported.problem) == {
        "fast_downward_search_config": LAMA_APPROXIMATE_NEGATIVE_AXIOMS}
    # optimal FD gets the quantifier remover instead (its heuristics refuse axioms)
    assert default_params(ENGINES["fast-downward-opt"], exported.problem) == {}


@pytest.mark.engines
def test_fast_downward_solves_a_domain_whose_negated_existential_explodes_its_default(
        tmp_path: Path) -> None:
    """Porter without an ``empty`` predicate: picking needs ¬∃Q holds(?h,Q). LAMA with
    Fast Downward's default axiom handling did not solve this problem in 100 s
    (``examples/fd_axioms.py`` measures both settings); the wrapper's setting solves it
    at once, and the plan passes the validator."""
    text = domain_file("porter").read_text()
    variant = text.replace("(robot-in ?r) (empty ?h))",
                           "(robot-in ?r) (not (exists (?q) (holds ?h ?q))))")
    assert variant != text
    (tmp_path / "domain.pddl").write_text(variant)
    (tmp_path / "problem.pddl").write_text(porter_problem(12, 8, 0).text)
    problem = read_pddl_problem(tmp_path / "domain.pddl", tmp_path / "problem.pddl")
    result = solve(problem, "fast-downward", timeout=60)
    assert result.solved, f"{result.status}: {result.message}"


@pytest.mark.engines
def test_the_intersect_baseline_cannot_learn_a_negative_precondition_and_plans_show_it(
        tmp_path: Path, pddl_files: ProblemFiles) -> None:
    """Doors: passing needs ¬locked(k). The baseline keeps positive literals only, so its
    plans walk through locked doors; its held-out accuracy stays at the logic network's,
    and the learning benchmark's headline column (plans valid) tells them apart."""
    lnn, intersect = (_learn(pddl_files, "doors", m) for m in ("lnn", "intersect"))
    assert "¬locked(k)" in _preconditions(lnn, "pass")
    assert not any(str(lit).startswith("¬") for rule in intersect.rules
                   for lit in rule.precondition)
    folder = tmp_path / "doors"
    folder.mkdir()
    shutil.copy(domain_file("doors"), folder / "domain.pddl")
    for generated in suite("doors"):
        (folder / f"{generated.name}.pddl").write_text(generated.text)
    rows = {m: ipc_row(folder, m, problems=4).split(" | ") for m in ("lnn", "intersect")}
    assert rows["lnn"][2] == "**4 of 4**"
    assert rows["intersect"][2] == "**0 of 4**"
    for method in rows:
        assert float(rows[method][3].rstrip("%")) >= 99.0, rows[method]
