"""SAM learning and macq as peers of our learner (``ltl2pddl.app.bench.learning_peers``).

What the bench relies on: a peer's domain reads with the true problem files and plans
validly where the peer can learn the domain (blocks); the peers never see the true
domain's preconditions, so on doors and transport their domains lack the negative
preconditions they cannot learn, which keeps the comparison honest; and bad input or a
failing peer is a ``PeerFailed`` with a one-line reason.

The slow tests build the peers' venv from PyPI once (about a minute) in pytest's cache
folder and reuse it while its pins stay the same; the others need no venv.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest
from unified_planning.model import Problem
from unified_planning.plans import ActionInstance, SequentialPlan

from ltl2pddl.app.bench.learning_peers import (
    FIXES,
    PEERS,
    PeerFailed,
    PeerTimeout,
    _macq_output,
    _sam_input,
    _sam_output,
    ensure_peer_venv,
    learn_domain,
    learn_with_peer,
)
from ltl2pddl.app.bench.pddl_sexpr import parse_define
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.engines.solve import solve, validate_plan
from ltl2pddl.errors import InputError, UnknownName
from ltl2pddl.io.pddl_reader import read_pddl_problem
from skills.pddl.world import random_walk_dataset
from tests.pddl_problems import ProblemFiles, domain_file


@pytest.fixture(scope="module")
def peer_python(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
                ) -> Path:
    cache = request.config.cache
    root = cache.mkdir("learning-peers") if cache is not None else tmp_path_factory.mktemp(
        "peers")
    return ensure_peer_venv(Path(root), progress=lambda _: None)


_WALKS: dict[tuple[str, int], list[Dataset]] = {}


def _walks(files: ProblemFiles, domain: str, walks: int = 20) -> list[Dataset]:
    """The bench's data: ``walks`` random walks of 100 steps on each of the first three
    problems, failed attempts included; drawn once per domain and count (both peers learn
    from the same)."""
    if (domain, walks) not in _WALKS:
        _WALKS[domain, walks] = [random_walk_dataset(files.read(domain, i), walks, 100, seed=i)
                                 for i in range(3)]
    return _WALKS[domain, walks]


def _on_true(plan: SequentialPlan, true: Problem) -> SequentialPlan:
    return SequentialPlan([ActionInstance(true.action(step.action.name),
                                          [true.object(p.object().name)
                                           for p in step.actual_parameters])
                           for step in plan.actions])


def _negated(problem: Problem) -> dict[str, list[str]]:
    """Each action's negated preconditions, as UP prints them."""
    return {action.name: sorted(str(c) for c in action.preconditions
                                for c in (c.args if c.is_and() else [c]) if c.is_not())
            for action in problem.actions}


# ------------------------------------------------------------------------------ with the venv


@pytest.mark.slow
@pytest.mark.engines  # Fast Downward
@pytest.mark.parametrize("peer", PEERS)
def test_a_peers_blocks_domain_reads_with_the_true_problems_and_plans_validly(
        peer: str, peer_python: Path, pddl_files: ProblemFiles, tmp_path: Path) -> None:
    result = learn_with_peer(peer, _walks(pddl_files, "blocks"), domain_file("blocks"),
                             tmp_path, python=peer_python)
    assert "successful-transitions-only" in result.fixes
    assert set(result.fixes) <= set(FIXES)
    assert result.failed > 0 and result.transitions > 0 and result.seconds > 0
    learned = tmp_path / "learned.pddl"
    learned.write_text(result.domain_pddl)
    for index, path in enumerate(pddl_files.paths("blocks")[:3]):
        answer = solve(read_pddl_problem(learned, path), "fast-downward", timeout=60)
        assert answer.plan is not None, (path.name, answer.status, answer.message)
        true = pddl_files.read("blocks", index)
        valid, why = validate_plan(true, _on_true(answer.plan, true))
        assert valid, (path.name, why)


@pytest.mark.slow
@pytest.mark.parametrize(("peer", "domain", "action", "negated"), [
    ("sam", "doors", "pass", "(not locked(k))"),
    ("sam", "transport", "load", "(not full(v))"),
    ("macq", "doors", "pass", "(not locked(k))"),
])
def test_a_peer_never_gets_the_negative_preconditions_it_cannot_learn(
        peer: str, domain: str, action: str, negated: str, peer_python: Path,
        pddl_files: ProblemFiles, tmp_path: Path) -> None:
    """SAM reads the true domain's declarations; the comparison is honest only if its
    learned domain lacks what it cannot learn, as macq's does."""
    true = pddl_files.read(domain, 0)
    assert _negated(true)[action] == [negated]
    result = learn_with_peer(peer, _walks(pddl_files, domain, 10), domain_file(domain),
                             tmp_path, python=peer_python)
    if peer == "sam":
        assert "negative-preconditions-removed" in result.fixes
        handed = (tmp_path / "sam" / "domain.pddl").read_text()
        assert ":negative-preconditions" not in handed
    learned = tmp_path / "learned.pddl"
    learned.write_text(result.domain_pddl)
    problem = read_pddl_problem(learned, pddl_files.paths(domain)[0])
    assert problem.has_action(action)
    assert all(not n for n in _negated(problem).values()), _negated(problem)


# ------------------------------------------------------------------------------ without it


def test_data_without_a_successful_transition_is_refused_with_the_reason(
        pddl_files: ProblemFiles, tmp_path: Path) -> None:
    walk = random_walk_dataset(pddl_files.read("blocks", 0), 3, 20, seed=0)
    failed = tuple(t for t in walk.transitions if not t.changed)
    assert failed
    for peer in PEERS:
        with pytest.raises(PeerFailed, match="successful transitions only") as caught:
            learn_domain(peer, [Dataset(walk.universe, (failed,))], domain_file("blocks"),
                         tmp_path)
        assert "\n" not in str(caught.value)
        assert f"all {len(failed)} transitions are failed attempts" in str(caught.value)
    with pytest.raises(PeerFailed, match="hold no transition"):
        learn_domain("sam", [Dataset(walk.universe, ())], domain_file("blocks"), tmp_path)


def test_an_unknown_peer_or_data_of_another_domain_is_an_input_error(
        pddl_files: ProblemFiles, tmp_path: Path) -> None:
    walk = random_walk_dataset(pddl_files.read("blocks", 0), 2, 10, seed=0)
    with pytest.raises(UnknownName, match="unknown peer 'fama'"):
        learn_domain("fama", [walk], domain_file("blocks"), tmp_path)
    with pytest.raises(InputError, match="does not define"):
        learn_domain("sam", [walk], domain_file("doors"), tmp_path)


def test_a_failing_peer_process_is_one_line_with_its_last_words(
        pddl_files: ProblemFiles, tmp_path: Path) -> None:
    """Our own python has neither peer: the script fails on its first import, and the
    reason says so on one line; ``details`` keeps the traceback."""
    walk = random_walk_dataset(pddl_files.read("blocks", 0), 2, 10, seed=0)
    for peer in PEERS:
        with pytest.raises(PeerFailed) as caught:
            learn_with_peer(peer, [walk], domain_file("blocks"), tmp_path,
                            python=Path(sys.executable))
        reason = str(caught.value)
        assert "\n" not in reason
        assert reason.startswith(f"{peer} failed learning: "), reason  # ModuleNotFoundError
        assert reason.endswith("(exit code 1)"), reason
        assert "Traceback" in caught.value.details


def test_a_peer_over_its_time_is_killed(pddl_files: ProblemFiles, tmp_path: Path) -> None:
    walk = random_walk_dataset(pddl_files.read("blocks", 0), 2, 10, seed=0)
    with pytest.raises(PeerTimeout, match="did not finish within 0.001 s"):
        learn_with_peer("sam", [walk], domain_file("blocks"), tmp_path,
                        python=Path(sys.executable), timeout=0.001)


def test_sams_input_domain_keeps_everything_but_the_negative_preconditions() -> None:
    text, removed = _sam_input(parse_define(domain_file("doors").read_text(), "doors"))
    assert removed
    assert "(not (locked ?k))" not in text.split("(:action unlock")[0]
    assert ":effect (not (locked ?k))" in text  # unlock's delete effect stays
    assert ":negative-preconditions" not in text
    blocks = domain_file("blocks").read_text()
    assert _sam_input(parse_define(blocks, "blocks"))[1] is False


def test_sams_output_loses_its_empty_types_and_repeated_declaration_names() -> None:
    """And its actions come in the true domain's order, each precondition and effect a
    sorted conjunction, so that the same data give the same text."""
    raw = """(define (domain lift)
(:requirements :strips :typing)
(:types
)
(:predicates (above ?floor - object ?floor - object) (cabin-at ?f - object))
(:action rise :parameters (?from - object ?to - object)
 :precondition (and (cabin-at ?from) (above ?from ?to))
 :effect (and (not (cabin-at ?from)) (cabin-at ?to)))
(:action sink :parameters (?from - object ?to - object)
 :precondition (cabin-at ?from)
 :effect (and (not (cabin-at ?from)) (cabin-at ?to))))"""
    text, fixes = _sam_output(raw, ["sink", "rise"])
    assert fixes == ["empty-sections-removed", "distinct-predicate-variables"]
    assert "(:types" not in text
    assert "(above ?floor - object ?floor-2 - object)" in text
    assert text.index("(:action sink") < text.index("(:action rise")
    assert ":precondition (and (above ?from ?to) (cabin-at ?from))" in text
    assert ":precondition (and (cabin-at ?from))" in text
    assert text.count(":effect (and (cabin-at ?to) (not (cabin-at ?from)))") == 2
    with pytest.raises(PeerFailed, match="SAM learned no action"):
        _sam_output("(define (domain lift) (:requirements :strips))", [])


def test_macqs_ground_actions_are_lifted_and_merged_per_operator() -> None:
    """Preconditions intersected, effects united, atoms over other objects dropped, a
    ground action with a repeated object left out and named."""
    tree = parse_define(domain_file("blocks").read_text(), "blocks")
    put_on: list[dict[str, Any]] = [
        {"operator": "put-on", "args": ["b1", "b2"],
         "precondition": [["free", ["b2"]], ["in-hand", ["b1"]], ["on-table", ["b3"]]],
         "add": [["on", ["b1", "b2"]], ["hand-empty", []]],
         "delete": [["free", ["b2"]], ["in-hand", ["b1"]]]},
        {"operator": "put-on", "args": ["b3", "b1"],
         "precondition": [["free", ["b1"]], ["in-hand", ["b3"]], ["on", ["b1", "b2"]]],
         "add": [["on", ["b3", "b1"]], ["free", ["b3"]]],
         "delete": [["free", ["b1"]], ["in-hand", ["b3"]]]},
        {"operator": "put-on", "args": ["b2", "b2"], "precondition": [], "add": [],
         "delete": []},
    ]
    text, fixes, notes = _macq_output(put_on, tree)
    assert fixes == ["grounded-model-lifted", "repeated-arguments-skipped"]
    assert notes == ["put-on: 1 ground action(s) with a repeated object left out"]
    action = text.split("(:action put-on")[1]
    assert ":parameters (?b ?target)" in action
    assert ":precondition (and (free ?target) (in-hand ?b))" in action
    assert (":effect (and (free ?b) (hand-empty) (on ?b ?target) (not (free ?target)) "
            "(not (in-hand ?b)))") in action
    assert "(:action grab" not in text  # never observed: not learned
