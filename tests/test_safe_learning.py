"""Safe by default: a condition that held at every success stays in the learned domain
unless the data show it unnecessary, so plans on the domain are plans in the world.

The case the safety completion exists for, measured on ``tests/pddl/transport.pddl``:
random walks that never try to load a full truck give the logic network no failure that
requires ``¬full(V)``, and a domain without it lets a planner load a full truck.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from learners import learn_model
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import LiftedAtom, Literal, Rule
from ltl2pddl.errors import InputError
from ltl2pddl.io.model_file import load_model, save_model
from ltl2pddl.io.pddl_reader import goal_atoms_from_up, initial_state_from_up, universe_from_up
from ltl2pddl.io.pddl_writer import model_to_up_problem, write_pddl
from skills.pddl.world import random_walk_dataset
from tests.learned_plans import plans_found_valid
from tests.pddl_problems import ProblemFiles

NOT_FULL = Literal(LiftedAtom("full", ("v",)), positive=False)


@pytest.fixture(scope="module")
def transport(tmp_path_factory: pytest.TempPathFactory) -> tuple[ProblemFiles, list]:
    """Seed 2's six transport problems and 20 walks of 100 steps on the first three: the
    walks never load a full truck (measured: the unsafe domain misses ``¬full(v)``)."""
    files = ProblemFiles(tmp_path_factory.mktemp("pddl"), seed=2)
    train = [random_walk_dataset(files.read("transport", i), 20, 100, seed=200 + i)
             for i in range(3)]
    return files, train


def _load(model: LearnedModel) -> Rule:
    (rule,) = model.rules_for("load")
    return rule


@pytest.mark.engines
def test_unsafe_completion_hands_out_a_domain_whose_plans_load_a_full_truck(
    transport: tuple[ProblemFiles, list],
) -> None:
    files, train = transport
    model = learn_model(train, seed=0, progress=False, safe=False)
    assert NOT_FULL not in _load(model).precondition
    found, valid = plans_found_valid(model, files, "transport")
    assert found == 6 and valid < found
    assert model.metadata["safe"] is False


@pytest.mark.engines
def test_safe_completion_keeps_what_held_at_every_success_and_says_so(
    transport: tuple[ProblemFiles, list], tmp_path: Path,
) -> None:
    files, train = transport
    model = learn_model(train, seed=0, progress=False)
    load = _load(model)
    assert NOT_FULL in load.kept_for_safety  # no failure required it: kept, and named
    assert NOT_FULL not in load.required_precondition
    assert plans_found_valid(model, files, "transport") == (6, 6)
    assert model.metadata["safe"] is True
    assert "¬full(v)" in load.format().split("; kept for safety ")[1].split("; eff")[0]
    # at a glance, the kept ones are counted, not listed
    assert load.format(kept=False).startswith(
        f"load(c,v,p): pre parked(v,p), stored(c,p) (+{len(load.kept_for_safety)} kept for "
        "safety); eff ")

    # the model file keeps the distinction; a model written before it keeps nothing apart
    save_model(model, tmp_path / "model.json")
    assert _load(load_model(tmp_path / "model.json")).kept_for_safety == load.kept_for_safety
    document = json.loads((tmp_path / "model.json").read_text())
    for rule in document["rules"]:
        del rule["kept_for_safety"]
    (tmp_path / "old.json").write_text(json.dumps(document))
    old = _load(load_model(tmp_path / "old.json"))
    assert old.kept_for_safety == () and NOT_FULL in old.required_precondition

    # and domain.pddl says which action keeps what, beside the condition itself
    problem = files.read("transport", 0)
    exported = model_to_up_problem(model, universe_from_up(problem),
                                   initial_state_from_up(problem), goal_atoms_from_up(problem))
    write_pddl(exported, tmp_path / "domain.pddl", tmp_path / "problem.pddl")
    text = (tmp_path / "domain.pddl").read_text()
    (note,) = [line for line in text.splitlines()
               if line.strip().startswith("; load_1: kept for safety")]
    assert note.strip().startswith("; load_1: kept for safety, required by no failure in the "
                                   "data: ") and "¬full(v)" in note
    assert "(not (full ?v))" in text


def test_a_kept_literal_must_be_part_of_the_precondition() -> None:
    with pytest.raises(InputError, match="kept_for_safety lists ¬full"):
        Rule("load_1", "load", (("v", "vehicle"),), 1, (), (), kept_for_safety=(NOT_FULL,))
