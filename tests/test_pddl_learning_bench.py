"""The learning sweep's evaluator (``ltl2pddl.app.bench.learned_domain_eval``) and the sweep
(``pddl_learning``) behind ``ltl2pddl bench learning``: one domain, one K, one seed, ours only.

The evaluator must not flatter: a learned domain that lets a truck carry two cargos gives a
plan that is found and invalid, named by its failing step; the true domain itself scores
1.0 and every plan valid, whichever way its text names its actions.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from unified_planning.plans import ActionInstance, SequentialPlan

from ltl2pddl.app.bench import pddl_learning
from ltl2pddl.app.bench.learned_domain_eval import (
    LearnedDomain,
    SuccessorModel,
    TrueProblem,
    _SimulatedSuccessors,
    pair,
    plan_outcome,
    successor_accuracy,
    to_true_plan,
)
from ltl2pddl.app.bench.pddl_learning import Row, by_k, prefix, readings, table_line
from ltl2pddl.app.cli import main
from ltl2pddl.core.symbols import Atom, GroundAction, Transition
from ltl2pddl.errors import InputError
from ltl2pddl.io.pddl_reader import read_pddl_text, universe_from_up
from skills.pddl.world import random_walk_dataset
from tests.pddl_problems import domain_file, suite

TRANSPORT = domain_file("transport").read_text(encoding="utf-8")
FULL = "(stored ?c ?p) (not (full ?v)))"
BROKEN = TRANSPORT.replace(FULL, "(stored ?c ?p))")
"""The true transport domain with ``(not (full ?v))`` deleted from ``load``."""

TWO_CRATES = """(define (problem two-crates) (:domain transport)
  (:objects town1 town2 - place depot1 - depot truck1 - truck crate1 crate2 - cargo)
  (:init (road town1 town2) (road town2 town1) (road town2 depot1) (road depot1 town2)
         (road hub town1) (road town1 hub)
         (parked truck1 town1) (stored crate1 town1) (stored crate2 town1))
  (:goal (and (stored crate1 depot1) (stored crate2 depot1))))
"""
"""One truck, two crates together and far from their depot: loading both at once, which the
broken domain allows, saves the trip back (6 steps against 10)."""


def _true(text: str, name: str) -> TrueProblem:
    return TrueProblem(name, text, read_pddl_text(TRANSPORT, text, name))


@pytest.mark.engines  # Fast Downward
def test_a_plan_the_true_domain_rejects_is_found_but_invalid_at_its_step() -> None:
    assert BROKEN != TRANSPORT
    problem = _true(TWO_CRATES, "two-crates")
    broken = LearnedDomain(BROKEN)
    outcome = plan_outcome(broken, pair(broken, problem), problem)
    assert outcome.found and outcome.status == "invalid"
    assert outcome.failure.startswith("step ") and "(not (full truck1)) false" in outcome.failure
    true = LearnedDomain(TRANSPORT)
    assert plan_outcome(true, pair(true, problem), problem).status == "valid"


@pytest.mark.engines  # Fast Downward on the six problems
def test_the_true_domain_scores_one_and_every_plan_valid() -> None:
    case = pddl_learning.suite_case("transport", 0)
    held = pddl_learning.held_out_data(case, 0)
    evaluation = pddl_learning.evaluate(LearnedDomain(TRANSPORT), case, held)
    assert [o.status for o in evaluation.outcomes] == ["valid"] * 6
    assert evaluation.accuracy == 1.0 and evaluation.held_out == sum(len(d) for d in held)
    assert (evaluation.actions, evaluation.literals) == (3, 7)


def _load_into_a_full_truck(problem: TrueProblem) -> Transition:
    """``load(crate2, truck1, town1)`` with crate1 aboard: it fails, nothing changes."""
    from ltl2pddl.io.pddl_reader import initial_state_from_up

    start = initial_state_from_up(problem.problem)
    state = (start - {Atom("stored", ("crate1", "town1"))}) | {
        Atom("aboard", ("crate1", "truck1")), Atom("full", ("truck1",))}
    return Transition(state, GroundAction("load", ("crate2", "truck1", "town1")), state)


def test_the_broken_domain_mispredicts_a_load_into_a_full_truck() -> None:
    """Held-out accuracy from the text, both ways of computing it agreeing: our rules joined
    against the state, and UP's simulator (the fallback for other PDDL)."""
    problem = _true(TWO_CRATES, "two-crates")
    data = random_walk_dataset(problem.problem, 10, 40, seed=1)
    blocked = _load_into_a_full_truck(problem)
    for text, expected in ((TRANSPORT, 1.0), (BROKEN, 0.0)):
        learned = LearnedDomain(text)
        paired = pair(learned, problem)
        accuracy, total, how = successor_accuracy(learned, [paired], [[blocked]],
                                                  problem.problem)
        assert (accuracy, total, how) == (expected, 1, "rules")
        rules = SuccessorModel(paired, learned, problem.problem)
        simulated = _SimulatedSuccessors(paired, learned, problem.problem)
        universe = universe_from_up(paired)
        for t in [blocked, *data.transitions[:60]]:
            assert rules.successors(t.state, t.action, universe) == simulated.successors(
                t.state, t.action)
    learned = LearnedDomain(TRANSPORT)
    assert successor_accuracy(learned, [pair(learned, problem)], [data.transitions],
                              problem.problem)[:2] == (1.0, len(data))


def test_a_domain_outside_our_fragment_is_simulated() -> None:
    equality = TRANSPORT.replace("(and (parked ?t ?from) (road ?from ?to))",
                                 "(and (parked ?t ?from) (road ?from ?to) (not (= ?from ?to)))")
    assert equality != TRANSPORT
    problem = _true(TWO_CRATES, "two-crates")
    learned = LearnedDomain(equality.replace(":negative-preconditions",
                                             ":negative-preconditions :equality"))
    data = random_walk_dataset(problem.problem, 3, 30, seed=2)
    accuracy, total, how = successor_accuracy(learned, [pair(learned, problem)],
                                              [data.transitions], problem.problem)
    assert (accuracy, total, how) == (1.0, len(data), "simulator")


def test_renamed_actions_with_effect_variables_map_back_to_the_true_ones() -> None:
    """Ours: ``walk_1`` stands for ``walk`` and has an extra parameter (an effect variable)
    after walk's own; the action map says so, the extra argument is dropped."""
    doors = domain_file("doors").read_text(encoding="utf-8")
    renamed = doors.replace("(:action walk\n    :parameters (?from ?to - cell)",
                            "(:action walk_1\n    :parameters (?from ?to - cell ?x - key)")
    assert renamed != doors
    made = suite("doors", 0)[2]
    problem = TrueProblem(made.name, made.text, read_pddl_text(doors, made.text, made.name))
    learned = LearnedDomain(renamed, {"walk_1": "walk"})
    paired = pair(learned, problem)
    data = random_walk_dataset(problem.problem, 3, 40, seed=0)
    assert successor_accuracy(learned, [paired], [data.transitions], problem.problem)[0] == 1.0
    step = ActionInstance(paired.action("walk_1"), [paired.object(o) for o in
                                                     ("cell0", "cell1", "key1")])
    plan = to_true_plan(SequentialPlan([step]), learned, problem.problem)
    assert [(a.action.name, [str(p) for p in a.actual_parameters]) for a in plan.actions] == [
        ("walk", ["cell0", "cell1"])]
    same = to_true_plan(SequentialPlan([ActionInstance(
        problem.problem.action("walk"), [problem.problem.object(o) for o in ("cell0", "cell1")])]),
        LearnedDomain(doors), problem.problem)
    assert same.actions[0].action.name == "walk"  # a peer's names are the true ones


def test_a_smaller_k_is_the_first_walks_of_a_larger_one() -> None:
    """Why the sweep draws the walks once, for its largest K; and drawn in two processes,
    they are the same."""
    made = suite("porter", 0)[0]
    problem = read_pddl_text(domain_file("porter").read_text(encoding="utf-8"), made.text)
    small = random_walk_dataset(problem, 2, 30, seed=7)
    large = random_walk_dataset(problem, 5, 30, seed=7)
    assert prefix(large, 2).trajectories == small.trajectories
    jobs = [(problem, 2, 7), (problem, 5, 7), (problem, 1, 8)]
    forked = pddl_learning.collect(jobs, workers=2)
    assert [d.trajectories for d in forked] == [
        d.trajectories for d in pddl_learning.collect(jobs, workers=1)]
    assert forked[0].trajectories == random_walk_dataset(
        problem, 2, pddl_learning.STEPS, seed=7).trajectories


def _row(learner: str, walks: int, seed: int, found: int, valid: int,
         unsafe: tuple[str, ...] = ()) -> Row:
    return Row("doors", walks, seed, learner, 6, found, valid, 0.99, 100, 10 * walks, 1.0,
               4, 11, "ok", unsafe)


def test_the_reading_names_the_first_safe_k_and_every_unsafe_plan() -> None:
    rows = [_row("lnn", 5, 0, 6, 6), _row("lnn", 5, 1, 6, 6), _row("lnn", 20, 0, 6, 6),
            _row("lnn", 20, 1, 6, 6),
            _row("intersect", 5, 0, 6, 5, ("doors-4-1: step 3 (pass cell1 cell2 key1): "
                                           "(not (locked key1)) false",)),
            _row("intersect", 5, 1, 6, 6), _row("intersect", 20, 0, 6, 6),
            _row("intersect", 20, 1, 5, 4, ("doors-7-3: step 9 (...)",))]
    (line,) = readings(rows)
    assert "lnn from K=5;" in line and "intersect never" in line
    assert "\n  - intersect, 2 unsafe plans: K=5 seed 0 doors-4-1: step 3 (pass cell1 cell2 " \
           "key1): (not (locked key1)) false; K=20 seed 1 doors-7-3: " in line
    assert table_line(rows[4:6]) == ("| doors | 5 | intersect | **11/12 of 12** (1 invalid) | "
                                     "99.0% | 11 | 1.0 |")
    assert by_k(rows) == ["| domain | learner | K=5 | K=20 |", "|---|---|---|---|",
                          "| doors | lnn | 12/12 of 12 | 12/12 of 12 |",
                          "| doors | intersect | **11/12 of 12** | **10/11 of 12** |"]
    rows[6:] = [_row("intersect", 20, 0, 6, 6), _row("intersect", 20, 1, 6, 6),
                _row("intersect", 50, 0, 6, 5, ("x: y",)), _row("intersect", 50, 1, 6, 6)]
    assert "intersect from K=20 (unsafe again at K=50)" in readings(rows)[0]


@pytest.mark.engines  # Fast Downward
def test_bench_learning_writes_the_sweep_table_and_keeps_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    argv = ["bench", "learning", "--domains", "transport", "--walks", "5", "--seeds", "1",
            "--learners", "intersect", "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "transport K=5 seed 0 intersect: " in printed
    assert not (out / "learning.md").exists()  # no Room rows: room was not asked for
    table = (out / "learning-pddl.md").read_text().splitlines()
    assert pddl_learning.HEADER.splitlines()[0] in table
    (row,) = [line for line in table if line.startswith("| transport | 5 | intersect | ")]
    assert row.split(" | ")[3].endswith(" of 6")
    assert any(line.startswith("- **transport**: safe on every seed: ") for line in table)
    csv_lines = (out / "learning-pddl.csv").read_text().splitlines()
    assert csv_lines[0].startswith("domain,walks,seed,learner,problems,found,valid,accuracy")
    assert len(csv_lines) == 2 and csv_lines[1].startswith("transport,5,0,intersect,6,")
    before = (out / "learning-pddl.md").read_text()
    assert main(argv) == 2  # refused before any work
    assert "--force" in capsys.readouterr().err
    assert (out / "learning-pddl.md").read_text() == before


@pytest.mark.engines  # Fast Downward
def test_a_noisy_sweep_corrupts_the_training_data_only_and_says_so(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    from ltl2pddl.data.noise import with_noise

    made = suite("porter", 0)[0]
    problem = read_pddl_text(domain_file("porter").read_text(encoding="utf-8"), made.text)
    clean = [random_walk_dataset(problem, 3, 30, seed=s) for s in (0, 1)]
    noise = pddl_learning.Noise(atoms=0.05, failures=0.05)
    noisy = noise.apply(clean, seed=4)
    assert noisy[1] == with_noise(clean[1], atoms=0.05, failures=0.05,
                                  seed=pddl_learning.walk_seed(4, 1))
    assert noisy[1].trajectories != clean[1].trajectories

    out = tmp_path / "out"
    argv = ["bench", "learning", "--domains", "transport", "--walks", "5", "--seeds", "1",
            "--learners", "intersect", "--noise", "atoms=0.05", "--out", str(out)]
    assert main(argv) == 0
    assert "transport K=5 seed 0 intersect: " in capsys.readouterr().out
    table = (out / "learning-pddl.md").read_text()
    assert "Training data noisy (atoms=0.05,failures=0; held-out walks clean)." in table
    # flipped atoms are folded back into the effects they are noise of: a domain is learned
    (row,) = (out / "learning-pddl.csv").read_text().splitlines()[1:]
    assert row.startswith("transport,5,0,intersect,6,")
    assert ",ok," in row

    # a learner that refuses the data is a row that says why, and the sweep goes on
    import learners

    def refuse(*args: object, **kwargs: object) -> None:
        raise InputError("drive(truck1,town1,hub) changes 5 objects it does not name")

    monkeypatch.setattr(learners, "learn_model", refuse)
    refused = tmp_path / "refused"
    assert main(argv[:-1] + [str(refused)]) == 0
    (row,) = (refused / "learning-pddl.csv").read_text().splitlines()[1:]
    assert row.startswith("transport,5,0,intersect,6,,,")
    assert '"failed: drive(truck1,town1,hub) changes 5 objects' in row
