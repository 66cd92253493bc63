"""Learning while acting: a model learned from thin data that misses a negative precondition
fails in the world, relearns the operator from the failed attempt, and satisfies the
instruction; relearning forgets nothing, and a surprise the world reports as a disturbance
is replanned from but not learned from."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pytest

from learners import learn_model
from learners.repair import Relearner, relearn_operator
from ltl2pddl.app.cli import main
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.revision import Revision
from ltl2pddl.core.rules import LiftedAtom, Literal, Rule
from ltl2pddl.core.symbols import Transition, Universe
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError, UnknownName
from ltl2pddl.execution.follow import follow
from ltl2pddl.io.model_file import load_model
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from skills.common.twin import FailingSkills
from skills.pddl.world import UPWorld, random_walk_dataset
from tests.pddl_problems import ProblemFiles, domain_file

UNLOCKED = Literal(LiftedAtom("locked", ("k",)), positive=False)
PROBLEM = 3
"""doors-5-2-3: two locked doors between the robot and cell4, both keys in its cell."""


@pytest.fixture(scope="module")
def doors(tmp_path_factory: pytest.TempPathFactory
          ) -> tuple[ProblemFiles, list[Dataset], LearnedModel]:
    """Two walks of 100 steps on each of seed 0's first three doors problems, learned
    without safety: no walk tried a locked door while carrying its key, so ``pass`` lacks
    ``¬locked(k)`` (measured; the first test checks it)."""
    files = ProblemFiles(tmp_path_factory.mktemp("pddl"), seed=0)
    train = [random_walk_dataset(files.read("doors", i), 2, 100, seed=i) for i in range(3)]
    return files, train, learn_model(train, seed=0, progress=False, safe=False)


def _pass(model: LearnedModel) -> Rule:
    (rule,) = model.rules_for("pass")
    return rule


def _automaton(world: UPWorld, formula: str):  # type: ignore[no-untyped-def]
    return ltl_to_automaton(parse_formula(formula, world.universe))


@pytest.mark.engines
def test_a_missing_negative_precondition_is_learned_from_the_failed_attempt(
    doors: tuple[ProblemFiles, list[Dataset], LearnedModel],
) -> None:
    files, train, model = doors
    assert UNLOCKED not in _pass(model).precondition
    with UPWorld(files.read("doors", PROBLEM)) as world:
        task = _automaton(world, "F at(cell4)")
        # the same wrong rule fails again and again without adaptation
        without = follow(world, model, task, max_replans=3)
        assert not without.accepted and without.failure == "gave up after 3 replans"
        assert [s.action.operator for s in without.steps if not s.success] == ["pass"] * 4
        assert without.model is model and without.revisions == ()

        adapt = Relearner(train)
        run = follow(world, model, task, max_replans=3, adapt=adapt)
        assert run.accepted and run.replans == 1
        (revision,) = run.revisions
        assert revision.operator == "pass" and revision.failures == 1
        assert UNLOCKED in revision.changes[0].added
        assert revision.describe().startswith("pass: + ¬locked(k)")
        assert revision.describe().endswith("from 1 failed attempt")
        assert UNLOCKED in _pass(run.model).precondition  # type: ignore[arg-type]
        assert [s.action.operator for s in run.steps if not s.success] == ["pass"]

        # the next instruction plans with what was learned: no plan fails on pass again
        back = follow(world, run.model, _automaton(world, "F(at(cell4) & F at(cell0))"),  # type: ignore[arg-type]
                      adapt=adapt)
        assert back.accepted and all(s.success for s in back.steps)
        assert back.revisions == ()


@pytest.mark.engines
def test_relearning_forgets_nothing_and_leaves_the_other_operators_alone(
    doors: tuple[ProblemFiles, list[Dataset], LearnedModel],
) -> None:
    files, train, model = doors
    with UPWorld(files.read("doors", PROBLEM)) as world:
        adapt = Relearner(train)
        run = follow(world, model, _automaton(world, "F at(cell4)"), adapt=adapt)
    (revision,) = run.revisions
    new = revision.model
    assert [r for r in new.rules if r.operator != "pass"] == \
        [r for r in model.rules if r.operator != "pass"]
    assert revision.unexplained == 0
    seen = [(t, d.universe) for d in train + adapt.executed for t in d.transitions]
    assert len(seen) == sum(map(len, train)) + len(run.steps)
    for t, universe in seen:  # every transition, old and executed, has its successor
        assert any(s == t.next_state and p > 0
                   for s, p in new.distribution(t.state, t.action, universe)), t
    failed = next(i for i, s in enumerate(run.steps) if not s.success)
    before = [s.action for s in run.steps[:failed + 1]]  # what it was relearned from
    assert revision.transitions == sum(t.action.operator == "pass" for d in train
                                       for t in d.transitions) + \
        sum(a.operator == "pass" for a in before)


class _Counting:
    """A Relearner that counts what ``follow`` asks of it."""

    def __init__(self, data: Sequence[Dataset]) -> None:
        self.inner = Relearner(data)
        self.observed = 0
        self.relearned: list[str] = []

    def observe(self, transition: Transition, universe: Universe) -> None:
        self.observed += 1
        self.inner.observe(transition, universe)

    def relearn(self, model: LearnedModel, operator: str,
                evidence: Sequence[Transition] = ()) -> Revision:
        self.relearned.append(operator)
        return self.inner.relearn(model, operator, evidence)


@pytest.mark.engines
def test_a_reported_skill_failure_is_replanned_from_but_not_learned_from(
    doors: tuple[ProblemFiles, list[Dataset], LearnedModel],
) -> None:
    files, train, _ = doors
    safe = learn_model(train, seed=0, progress=False)  # right about the doors
    assert UNLOCKED in _pass(safe).precondition
    world = FailingSkills(UPWorld(files.read("doors", PROBLEM)), {"walk": 0.5}, seed=3)
    with world:
        adapt = _Counting(train)
        run = follow(world, safe, _automaton(world.world, "F at(cell4)"),  # type: ignore[arg-type]
                     max_replans=20, seed=3, adapt=adapt)
    slipped = [s for s in run.steps if not s.success]
    assert run.accepted and slipped and all(s.disturbed for s in slipped)
    assert run.replans == len(slipped)
    assert adapt.relearned == [] and run.revisions == () and run.model is safe
    assert adapt.observed == len(run.steps)


def test_relearning_refuses_what_it_cannot_use(
    doors: tuple[ProblemFiles, list[Dataset], LearnedModel],
) -> None:
    files, train, model = doors
    with pytest.raises(InputError, match="would forget"):
        Relearner([])
    with pytest.raises(UnknownName, match=r"'open' is not an operator.*walk, pass, take, unlock"):
        relearn_operator(model, train, "open")
    other = random_walk_dataset(files.read("transport", 0), 1, 20, seed=0)
    with pytest.raises(InputError, match="vocabulary differs"):
        relearn_operator(model, [other], "pass")


@pytest.mark.engines
def test_run_pddl_adapts_saves_the_adapted_model_and_keeps_the_old_one(
    doors: tuple[ProblemFiles, list[Dataset], LearnedModel], tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    files, _, _ = doors
    domain = str(domain_file("doors"))
    paths = [str(p) for p in files.paths("doors")]
    out = tmp_path / "learned"
    assert main(["learn", "--pddl", domain, *paths[:3], "--trajectories", "2", "--unsafe",
                 "--seed", "0", "--out", str(out), "--quiet"]) == 0
    model_file = out / "model.json"
    before = model_file.read_bytes()
    capsys.readouterr()
    run = ["run", "--pddl", domain, paths[PROBLEM], "--model", str(model_file),
           "--formula", "F(at(cell4) & F at(cell0))"]

    assert main([*run, "--no-adapt", "--max-replans", "2"]) == 1
    assert "NOT satisfied: gave up after 2 replans" in capsys.readouterr().out

    assert main(run) == 0
    printed = capsys.readouterr().out
    assert "FAILED: the world refused" in printed
    assert "relearned pass: + ¬locked(k)" in printed and "from 1 failed attempt" in printed
    assert "instruction satisfied on the world's labels" in printed
    adapted_file = out / "model.adapted.json"
    assert f"adapted model saved to {adapted_file}" in printed
    assert model_file.read_bytes() == before
    adapted = load_model(adapted_file)
    assert UNLOCKED in _pass(adapted).precondition
    (revision,) = adapted.metadata["adaptation"]["revisions"]
    (evidence,) = revision["evidence"]
    assert evidence["action"].startswith("pass(") and evidence["state"] == \
        evidence["next_state"]

    # an earlier run's adapted model is replaced only with --force, refused before any work
    assert main(run) == 2
    assert "model.adapted.json exists from an earlier run; pass --force" in \
        capsys.readouterr().err
    # starting from the adapted model, nothing fails and nothing is relearned
    assert main([*run[:4], "--model", str(adapted_file), *run[6:]]) == 0
    printed = capsys.readouterr().out
    assert "relearned" not in printed and "FAILED" not in printed


def test_run_pddl_names_what_does_not_go_with_it(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    domain = str(domain_file("doors"))
    base = ["run", "--pddl", domain, domain, "--formula", "F at(cell1)"]
    assert main(base) == 2
    assert "run --pddl needs --model" in capsys.readouterr().err
    assert main([*base, "--model", "m.json", "--gif", str(tmp_path / "x.gif")]) == 2
    assert "--gif films a rendered world" in capsys.readouterr().err
    assert main([*base, "--model", "m.json", "--no-adapt", "--data", "d.jsonl"]) == 2
    assert "--data is the training data adaptation relearns from" in capsys.readouterr().err


def test_room_reports_a_controller_that_slipped_where_the_way_was_open() -> None:
    """A failure where the shortest path would have gone through is the controller's (the
    world reports it, and adaptation leaves the rules alone); into a wall it is the rule's."""
    from ltl2pddl.core.symbols import GroundAction
    from skills.room import RoomWorld
    from skills.room.controllers import SkillResult

    def dithers(env, source: str, target: str) -> SkillResult:  # type: ignore[no-untyped-def]
        return SkillResult(False, 30, (env.pos,), "did not reach the door in time")

    with RoomWorld(controller=dithers) as world:
        start = world.reset(seed=0)
        assert "At(r14)" in map(str, start) and "Connect(r14,r10)" in map(str, start)
        open_way = world.execute(GroundAction("FromTo", ("r14", "r10")))
        assert not open_way.success and open_way.disturbed
        assert open_way.state == start == world.labels()  # the check moved nothing
        wall = world.execute(GroundAction("FromTo", ("r14", "r15")))
        assert not wall.success and not wall.disturbed


@pytest.mark.engines
def test_in_room_a_lock_the_model_forgot_is_learned_back_from_the_refused_door() -> None:
    """The Room model with ``HasKey(C)`` taken out of its rule for locked doors plans
    through the blue lock without the key; the shortest-path controller is refused there
    (not a slip), and the relearned rule asks for the key again."""
    from dataclasses import replace as replaced

    from ltl2pddl.app.domains import room_world
    from ltl2pddl.data.collect import collect_dataset

    has_key = Literal(LiftedAtom("HasKey", ("C",)))
    with room_world(None, controller="bfs") as world:
        data = collect_dataset(world, 5, 100, seed=0)
        learned = learn_model(data, seed=0, progress=False)
        (lock_rule,) = [r for r in learned.rules if has_key in r.precondition]
        broken = replaced(lock_rule, precondition=tuple(
            lit for lit in lock_rule.precondition if lit != has_key), kept_for_safety=())
        model = LearnedModel(learned.signature, tuple(
            broken if r is lock_rule else r for r in learned.rules), learned.metadata)
        task = ltl_to_automaton(parse_formula("F At(r11)", world.universe))
        run = follow(world, model, task, seed=0, adapt=Relearner(data))
    assert run.accepted
    refused = [s for s in run.steps if not s.success]
    assert [str(s.action) for s in refused] == ["FromTo(r10,r11)"]
    assert not refused[0].disturbed
    (revision,) = run.revisions
    assert any(has_key in change.added for change in revision.changes)
    assert revision.unexplained == 0


def test_run_refuses_training_data_of_another_vocabulary(
    doors: tuple[ProblemFiles, list[Dataset], LearnedModel], tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    from ltl2pddl.data.traces import write_traces
    from ltl2pddl.io.model_file import save_model

    files, _, model = doors
    model_file = save_model(model, tmp_path / "model.json")
    other = write_traces(random_walk_dataset(files.read("transport", 0), 1, 10, seed=0),
                         tmp_path / "transport.jsonl")
    domain = str(domain_file("doors"))
    assert main(["run", "--pddl", domain, str(files.paths("doors")[PROBLEM]), "--model",
                 str(model_file), "--formula", "F at(cell4)", "--data", str(other)]) == 2
    err = capsys.readouterr().err
    assert "transport.jsonl: the data's vocabulary differs from the model's" in err
    assert not (tmp_path / "model.adapted.json").exists()
