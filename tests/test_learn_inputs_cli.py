"""`ltl2pddl learn --traces` and `learn --pddl`: rules learned from data the user brings,
exported as a domain that the user's own problem files read against unchanged.

The trace files here come from a simulator written in this file (a typed ferry with a
type hierarchy, a 0-ary predicate and a domain constant), not from the project's
collection code, as a user's would. Plans found on the learned domain are checked on the
TRUE domain, which the test also writes.
"""

from __future__ import annotations

import json
import random
from collections.abc import Iterator
from pathlib import Path

import pytest

from ltl2pddl.app.cli import main
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import GroundAction
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.data.traces import read_traces
from ltl2pddl.engines.solve import solve, validate_plan
from ltl2pddl.io.model_file import load_model, save_model
from ltl2pddl.io.pddl_reader import read_pddl_problem
from ltl2pddl.io.plans import up_plan_from_ground_actions
from tests.pddl_problems import DOMAINS, ProblemFiles, domain_file

# ------------------------------------------------------------------ the test's own ferry

FERRY_PDDL = """\
; A ferry carries one vehicle at a time between ports; home is a port every problem has.
(define (domain ferry)
  (:requirements :strips :typing :negative-preconditions)
  (:types car truck - vehicle
          vehicle port - object)
  (:constants home - port)
  (:predicates
    (ferry-at ?p - port)
    (at ?v - vehicle ?p - port)
    (on ?v - vehicle)
    (deck-free)
    (route ?from ?to - port))
  (:action sail
    :parameters (?from ?to - port)
    :precondition (and (ferry-at ?from) (route ?from ?to))
    :effect (and (ferry-at ?to) (not (ferry-at ?from))))
  (:action board
    :parameters (?v - vehicle ?p - port)
    :precondition (and (at ?v ?p) (ferry-at ?p) (deck-free))
    :effect (and (on ?v) (not (at ?v ?p)) (not (deck-free))))
  (:action debark
    :parameters (?v - vehicle ?p - port)
    :precondition (and (on ?v) (ferry-at ?p) (not (deck-free)))
    :effect (and (at ?v ?p) (deck-free) (not (on ?v)))))
"""

Atom = tuple[str, ...]  # ("at", "car1", "port1"): this simulator's own atoms


class Ferry:
    """The ferry, simulated by hand: a state is a set of atoms, an action applies when its
    precondition holds and otherwise changes nothing."""

    def __init__(self, ports: list[str], cars: list[str], trucks: list[str],
                 where: dict[str, str], seed: int) -> None:
        self.ports = ["home", *ports]
        self.vehicles = {**{c: "car" for c in cars}, **{t: "truck" for t in trucks}}
        routes = {("route", a, b) for a in self.ports for b in self.ports if a != b}
        self.start = frozenset({("ferry-at", "home"), ("deck-free",), *routes,
                                *(("at", v, p) for v, p in where.items())})
        self.rng = random.Random(seed)

    def actions(self) -> list[tuple[str, ...]]:
        sails = [("sail", a, b) for a in self.ports for b in self.ports]
        moves = [(op, v, p) for op in ("board", "debark") for v in self.vehicles
                 for p in self.ports]
        return sails + moves

    @staticmethod
    def step(state: frozenset[Atom], action: tuple[str, ...]) -> frozenset[Atom] | None:
        op, *args = action
        if op == "sail":
            a, b = args
            if ("ferry-at", a) in state and ("route", a, b) in state:
                return state - {("ferry-at", a)} | {("ferry-at", b)}
        elif op == "board":
            v, p = args
            if {("at", v, p), ("ferry-at", p), ("deck-free",)} <= state:
                return state - {("at", v, p), ("deck-free",)} | {("on", v)}
        else:
            v, p = args
            if {("on", v), ("ferry-at", p)} <= state and ("deck-free",) not in state:
                return state - {("on", v)} | {("at", v, p), ("deck-free",)}
        return None

    def walks(self, count: int, steps: int) -> Iterator[list[dict[str, object]]]:
        """Random walks: half the time an applicable action, else any (mostly failing)."""
        everything = self.actions()
        for _ in range(count):
            state, walk = self.start, []
            for _ in range(steps):
                doable = [a for a in everything if self.step(state, a) is not None]
                pool = doable if doable and self.rng.random() < 0.5 else everything
                action = pool[self.rng.randrange(len(pool))]
                after = self.step(state, action)
                line: dict[str, object] = {"state": [_text(a) for a in sorted(state)],
                                           "action": _text(action)}
                if after is None:
                    line["failed"] = True
                else:
                    line["next"] = [_text(a) for a in sorted(after)]
                    state = after
                walk.append(line)
            yield walk

    def header(self, name: str) -> dict[str, object]:
        objects = {p: "port" for p in self.ports} | self.vehicles
        return {"domain": "ferry", "problem": name,
                "types": {"car": "vehicle", "truck": "vehicle", "vehicle": "object",
                          "port": "object"},
                "objects": objects, "constants": ["home"],
                "predicates": {"ferry-at": ["port"], "at": ["vehicle", "port"],
                               "on": ["vehicle"], "deck-free": [], "route": ["port", "port"]}}


def _text(atom: tuple[str, ...]) -> str:
    return f"{atom[0]}({','.join(atom[1:])})"


def write_ferry_traces(path: Path, seed: int = 0) -> Path:
    """Two small problems, 15 walks of 40 steps each, every line written with json."""
    problems = [
        ("ferry-a", Ferry(["p1"], ["car1"], ["truck1"], {"car1": "p1", "truck1": "home"},
                          seed)),
        ("ferry-b", Ferry(["p1", "p2"], ["car1", "car2"], ["truck1"],
                          {"car1": "p2", "car2": "home", "truck1": "p1"}, seed + 1)),
    ]
    lines = []
    for name, ferry in problems:
        lines.append(json.dumps(ferry.header(name)))
        for walk in ferry.walks(15, 40):
            lines += [json.dumps(line) for line in walk]
    path.write_text("\n".join(lines) + "\n")
    return path


FERRY_PROBLEM = """\
(define (problem ferry-big)
  (:domain ferry)
  (:objects p1 p2 p3 - port car1 car2 - car truck1 - truck)
  (:init (ferry-at p3) (deck-free)
         (at car1 home) (at car2 p1) (at truck1 p2)
         (route home p1) (route p1 home) (route p1 p2) (route p2 p1)
         (route p2 p3) (route p3 p2))
  (:goal (and (at car1 p3) (at truck1 home) (at car2 p2))))
"""


# ------------------------------------------------------------------------ --traces


@pytest.fixture(scope="module")
def ferry_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``learn --traces`` on the ferry's traces, once for the module."""
    folder = tmp_path_factory.mktemp("ferry")
    (folder / "ferry.pddl").write_text(FERRY_PDDL)
    (folder / "ferry-big.pddl").write_text(FERRY_PROBLEM)
    traces = write_ferry_traces(folder / "ferry.jsonl")
    code = main(["learn", "--traces", str(traces), "--out", str(folder / "out"), "--quiet",
                 "--seed", "0"])
    assert code == 0
    return folder


def test_learn_traces_writes_the_model_the_rules_and_a_domain_named_like_the_users(
        ferry_run: Path) -> None:
    out = ferry_run / "out"
    assert sorted(p.name for p in out.iterdir()) == ["domain.pddl", "model.json", "rules.txt"]
    model = load_model(out / "model.json")
    assert (out / "rules.txt").read_text().strip() == model.format_rules()
    signature = model.signature
    # the parameter types are inferred from the uses: cars and trucks board, so a vehicle
    assert {o.name: [t for _, t in o.parameters] for o in signature.operators} == {
        "sail": ["port", "port"], "board": ["vehicle", "port"], "debark": ["vehicle", "port"]}
    text = (out / "domain.pddl").read_text()
    assert "(define (domain ferry)" in text
    assert "(:constants\n   home - port\n )" in text
    assert model.metadata["source"] == {"traces": [str(ferry_run / "ferry.jsonl")]}


@pytest.mark.engines
def test_the_users_problem_reads_against_the_learned_domain_and_its_plan_is_valid(
        ferry_run: Path) -> None:
    """The original problem file, unchanged (it uses the constant ``home`` without
    declaring it), read against the learned domain; Fast Downward's plan, mapped back to
    the operators, is valid on the TRUE domain."""
    learned = read_pddl_problem(ferry_run / "out" / "domain.pddl", ferry_run / "ferry-big.pddl")
    true = read_pddl_problem(ferry_run / "ferry.pddl", ferry_run / "ferry-big.pddl")
    result = solve(learned, "fast-downward", timeout=60)
    assert result.solved, f"{result.status}: {result.message}"
    model = load_model(ferry_run / "out" / "model.json")
    rules = {rule.name.lower(): rule for rule in model.rules}
    actions = []
    for step in result.plan.actions:
        rule = rules[step.action.name]
        args = tuple(p.object().name for p in step.actual_parameters)[: rule.arity]
        actions.append(GroundAction(rule.operator, args))
    assert len(actions) >= 9  # three vehicles moved: board, sail, debark each at least
    ok, reason = validate_plan(true, up_plan_from_ground_actions(true, actions))
    assert ok, reason


def test_learn_traces_with_a_goal_writes_a_problem_from_the_first_state(
        ferry_run: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = ferry_run / "with-goal"
    assert main(["learn", "--traces", str(ferry_run / "ferry.jsonl"), "--out", str(out),
                 "--goal", "at(car1,home)", "--quiet", "--method", "intersect"]) == 0
    assert "goal of problem.pddl: at(car1,home)" in capsys.readouterr().out
    problem = read_pddl_problem(out / "domain.pddl", out / "problem.pddl")
    assert {o.name for o in problem.all_objects} == {"home", "p1", "car1", "truck1"}
    assert "home" not in (out / "problem.pddl").read_text().split("(:init")[0].split(
        "(:objects")[1]  # a constant is not declared again


def test_learn_traces_refuses_to_overwrite_and_writes_nothing_on_a_bad_file(
        ferry_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = (ferry_run / "out" / "model.json").read_text()
    assert main(["learn", "--traces", str(ferry_run / "ferry.jsonl"), "--out",
                 str(ferry_run / "out"), "--quiet"]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert (ferry_run / "out" / "model.json").read_text() == before
    bad = tmp_path / "bad.jsonl"
    lines = (ferry_run / "ferry.jsonl").read_text().splitlines()
    line = json.loads(lines[5])
    line["action"] = "sail(home,,p1)"
    lines[5] = json.dumps(line)
    bad.write_text("\n".join(lines) + "\n")
    assert main(["learn", "--traces", str(bad), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ltl2pddl: error: {bad}:6: action: malformed 'sail(home,,p1)'"), err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("argv", "message"), [
    (["--domain", "room"], "--traces replaces --domain"),
    (["--trajectories", "5"], "--trajectories does not go with --traces"),
    (["--layout", "default"], "--layout does not go with --traces"),
    (["--workers", "2"], "--workers does not go with --traces"),
    (["--pddl", "d.pddl", "p.pddl"], "--traces and --pddl are two sources of data"),
    (["--goal", " "], "--goal is empty"),
])
def test_options_that_do_not_go_with_traces_are_refused(
        argv: list[str], message: str, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    traces = write_ferry_traces(tmp_path / "t.jsonl")
    assert main(["learn", "--traces", str(traces), "--out", str(tmp_path / "out"),
                 *argv]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_pddl_needs_a_problem_and_refuses_domain(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    domain = domain_file("blocks")
    assert main(["learn", "--pddl", str(domain), "--out", str(tmp_path / "o")]) == 2
    assert "--pddl takes a domain file and at least one problem file" in capsys.readouterr().err
    assert main(["learn", "--pddl", str(domain), str(domain), "--domain", "room", "--out",
                 str(tmp_path / "o")]) == 2
    assert "--pddl replaces --domain" in capsys.readouterr().err


# --------------------------------------------------------------------------- --pddl


@pytest.mark.slow
@pytest.mark.engines
@pytest.mark.parametrize("domain", DOMAINS)
def test_learn_pddl_on_each_test_domain_gives_a_domain_the_problems_read_against(
        domain: str, pddl_files: ProblemFiles, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    """Random walks in the two smallest problems; the learned domain reads every problem
    file of the suite unchanged, and the planner's plan on the third is valid on the
    original domain (blocks: untyped, 0-ary; transport: a hierarchy and a constant; doors:
    a negative precondition)."""
    paths = pddl_files.paths(domain)
    out = tmp_path / "out"
    assert main(["learn", "--pddl", str(domain_file(domain)), *map(str, paths[:2]),
                 "--trajectories", "8", "--max-steps", "50", "--out", str(out),
                 "--quiet", "--seed", "0"]) == 0
    printed = capsys.readouterr().out
    assert f"each of the 2 problem files reads against {out / 'domain.pddl'}" in printed
    assert sorted(p.name for p in out.iterdir()) == [
        "dataset.jsonl", "domain.pddl", "model.json", "rules.txt"]
    datasets = read_traces(out / "dataset.jsonl")
    assert [len(d.trajectories) for d in datasets] == [8, 8]
    assert datasets[0].universe.signature.name == read_pddl_domain_name(domain)
    model = load_model(out / "model.json")
    rules = {rule.name.lower(): rule for rule in model.rules}
    for path in paths[2:3]:
        learned = read_pddl_problem(out / "domain.pddl", path)
        result = solve(learned, "fast-downward", timeout=60)
        assert result.solved, f"{path.name}: {result.status} {result.message}"
        actions = []
        for step in result.plan.actions:
            rule = rules[step.action.name]
            args = tuple(p.object().name for p in step.actual_parameters)[: rule.arity]
            actions.append(GroundAction(rule.operator, args))
        true = pddl_files.read(domain, 2)
        ok, reason = validate_plan(true, up_plan_from_ground_actions(true, actions))
        assert ok, f"{path.name}: {reason}"


def read_pddl_domain_name(domain: str) -> str:
    text = domain_file(domain).read_text()
    return text.split("(domain", 1)[1].split(")", 1)[0].strip()


@pytest.mark.slow
def test_learn_pddl_dataset_is_what_learn_traces_reads_to_the_same_domain(
        pddl_files: ProblemFiles, tmp_path: Path) -> None:
    """``dataset.jsonl`` of ``learn --pddl`` is a trace file with the domain's name and
    constants: learned again with ``--traces``, it gives the same domain.pddl."""
    paths = pddl_files.paths("transport")
    first, again = tmp_path / "pddl", tmp_path / "traces"
    assert main(["learn", "--pddl", str(domain_file("transport")), str(paths[0]),
                 "--trajectories", "5", "--max-steps", "30", "--out", str(first), "--quiet",
                 "--method", "intersect"]) == 0
    assert main(["learn", "--traces", str(first / "dataset.jsonl"), "--out", str(again),
                 "--quiet", "--method", "intersect"]) == 0
    def body(path: Path) -> str:  # without the first comment line, which names the source
        return path.read_text().split("\n", 1)[1]
    assert body(first / "domain.pddl") == body(again / "domain.pddl")
    assert "(:constants\n   hub - depot\n )" in body(first / "domain.pddl")
    (data,) = read_traces(first / "dataset.jsonl")
    assert data == Dataset.load(first / "dataset.jsonl")
    assert data.metadata["constants"] == ["hub"]


def _only_failures_of(traces: Path, operators: tuple[str, ...]) -> Path:
    """The ferry's traces with every step of ``operators`` turned into a failure."""
    lines = []
    for text in traces.read_text().splitlines():
        line = json.loads(text)
        if str(line.get("action", "")).startswith(operators):
            line.pop("next", None)
            line["failed"] = True
        lines.append(json.dumps(line))
    traces.write_text("\n".join(lines) + "\n")
    return traces


def test_an_operator_that_never_succeeded_is_named_on_screen_not_only_in_the_domain(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    traces = _only_failures_of(write_ferry_traces(tmp_path / "ferry.jsonl"), ("debark",))
    assert main(["learn", "--traces", str(traces), "--out", str(tmp_path / "out"),
                 "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "warning: no rule was learned for debark: no transition in the data applied it " \
           "successfully, so the exported domain leaves it out" in err, err
    assert "debark: no rules, not exported" in (tmp_path / "out" / "domain.pddl").read_text()


def test_a_model_without_rules_is_said_so_by_learn_model_and_learn(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from learners import learn_model
    from ltl2pddl.data.traces import read_traces

    traces = _only_failures_of(write_ferry_traces(tmp_path / "ferry.jsonl"),
                               ("sail", "board", "debark"))
    with pytest.warns(UserWarning, match="learn_model learned no rules from .* transitions: "
                      "none of them changed the state"):
        learn_model(read_traces(traces)[0], progress=False)
    assert main(["learn", "--traces", str(traces), "--out", str(tmp_path / "out"),
                 "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "warning: the model has no rules, so no operator can be planned with" in err
    assert "UserWarning" not in err  # the command line says it once, in its own words


@pytest.mark.engines
def test_solve_on_a_model_without_rules_says_why_no_plan_exists(
        tmp_path: Path, room_model: LearnedModel, capsys: pytest.CaptureFixture[str]) -> None:
    empty = LearnedModel(room_model.signature, (), room_model.metadata)
    path = save_model(empty, tmp_path / "model.json")
    assert main(["solve", "--model", str(path), "--formula", "F At(r3)", "--planner",
                 "ltl2pddl-vi"]) == 1
    captured = capsys.readouterr()
    assert "warning: the model has no rules, so no operator can be planned with" in \
        captured.err and str(path) in captured.err
    assert "no plan exists" in captured.out
