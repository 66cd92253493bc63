"""SAM learning and macq's Observer as peers of our action-model learner, in a venv of their own.

Both learn a STRIPS domain from fully observed transitions, as our learner does, so the
bench can set their domains beside ours on the same data and judge them with the same
evaluator (plans on the true problems, checked on the true domain):

* ``sam``: SAM learning (Juba, Le and Stern, "Safe Learning of Lifted Action Models"),
  PyPI ``sam-learner`` 2.1.9 (Mordoch's implementation, December 2021). A lifted action's
  preconditions are the atoms over its parameters (and the domain's constants) true in every
  pre-state where it was executed; its effects what changed. The package declares no
  dependencies; its README asks for pyperplan 1.3, which installs top-level modules named
  ``pddl``, ``task`` and ``grounding`` (our ``pddl`` is another package). Its API takes a
  domain file (read by pyperplan: the names, types, constants, predicates and action
  parameters; the actions' bodies are dropped before learning) and trajectories, lists of
  (pre-state, grounded action, post-state) components; 2.1.9 builds these from a problem
  and a plan (pyperplan computes the successors) and has no trajectory-file reader, so the
  venv script builds them from the observed transitions.
* ``macq``: PyPI ``macq`` 0.3.11, its ``Observer`` extraction
  (``Extract(traces, modes.OBSERVER)``) of fully observed traces (``IdentityObservation``):
  per *ground* action, the preconditions are the atoms true in all of its pre-states, the
  effects what changed.

Neither can learn a negative precondition: on ``doors`` (passing a door needs
``(not (locked ?k))``) their plans walk through locked doors, which the bench's comparison
shows as invalid plans. Both read every step as an executed action, so both see only the
successful transitions of a dataset.

The venv. sam-learner's pyperplan would shadow our ``pddl``, so both peers run in one venv
(their pins fit together: :data:`PINS`, verified), built once under the bench's output
folder by :func:`ensure_peer_venv` (``peer_venv``, shared with ``plan4past_peer``), and the
peers run in a subprocess of its python with ``-I``, the texts handed over through files
(``peer_learning_script`` is what runs there).

The fixes. Each entry of :data:`FIXES` was found by running the peers on the test domains
(``tests/pddl``); a result names the ones it applied.

Input:

* ``successful-transitions-only``: failed attempts (next state = state) are left out.
* ``negative-preconditions-removed`` (sam): pyperplan 1.3 refuses ``(not ...)`` in a
  precondition ("Error unknown predicate not used in precondition of action"); SAM reads
  no precondition from the input domain anyway (it empties the actions before learning).
* ``complete-states`` (macq): the Observer looks each fluent of a pre-state up in the
  post-state (``KeyError`` on a state that lists its true atoms only).
* ``one-based-steps`` (macq): ``ObservedTraceList`` reads the transition of the step with
  index i as its observations i-1 and i ("obs.index starts at 1"); with steps numbered from
  0 the first step's window is empty and the Observer stops ("not enough values to unpack").

Output:

* ``empty-sections-removed`` (sam): SAM's exporter prints ``(:types\\n)`` for an untyped
  domain, which unified-planning does not read ("Expected W:(A-Za-z...), found ')'").
* ``distinct-predicate-variables`` (both): a predicate declared with one variable name
  twice (``(above ?floor ?floor)`` in ``lift``, legal PDDL) gets distinct names
  (``?floor-2``): unified-planning 1.3 reads it as a predicate of one argument. The
  project's reader works around that itself; a text handed on should not need it.
* ``grounded-model-lifted`` (macq): the Observer's model is ground: one action per observed
  grounding, and ``Model.to_pddl`` writes it as parameterless actions over 0-ary fluents
  named after the objects (``take-off_object_b2_object_b1``), which no problem file of the
  domain can be read with (the problem's atoms have arguments, and the domain cannot name
  the problem's objects: unified-planning refuses an object declared twice). Each ground
  action is lifted by putting the operator's parameters for its arguments (atoms over other
  objects than the arguments and the domain's constants are dropped), and the groundings
  of one operator are merged as the Observer merges the observations of one ground action:
  preconditions intersected, effects united. The types, constants, predicates and
  parameters are the true domain's (macq keeps no types). ``to_pddl``'s own text is kept
  (``PeerResult.raw_pddl``).
* ``repeated-arguments-skipped`` (macq): a ground action with an object twice among its
  arguments (``walk(cell1, cell1)``) has no single lifting; it is left out, as SAM leaves
  such steps out itself.

Lifted so, on successful, fully observed transitions macq's Observer learns what SAM
learns: the atoms over an action's arguments true before every execution, and what changed.
On the five test domains, with the bench's data (20 walks of 100 steps on each of the first
three problems), the two learned the same preconditions and effects. The learned domain's
actions come in the true domain's order and its conjunctions sorted, so the same data give
the same text (both peers iterate over Python sets, whose order changes from one process to
the next).
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ltl2pddl.app.bench.pddl_sexpr import (
    SExpr,
    parse_define,
    render,
    render_file,
    section,
    typed_pairs,
)
from ltl2pddl.app.bench.peer_venv import ensure_pinned_venv, peers_folder, tail
from ltl2pddl.core.symbols import Atom
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import EngineError, InputError, UnknownName, expect_float, expect_type

__all__ = ["FIXES", "PEERS", "PINS", "PeerFailed", "PeerResult", "PeerTimeout",
           "ensure_peer_venv", "learn_domain", "learn_with_peer", "venv_path"]

PEERS = ("sam", "macq")

PINS: tuple[str, ...] = (
    "sam-learner==2.1.9",
    "pyperplan==1.3",
    "wheel==0.48.0",
    "macq==0.3.11",
    "tarski==0.9.1",
    "antlr4-python3-runtime==4.13.2",
    "multipledispatch==1.0.0",
    "psutil==7.2.2",
    "python-sat==1.9.dev24",
    "six==1.17.0",
    "nnf==0.4.1",
    "bauhaus==1.2.0",
    "clingo==5.8.3",
    "cffi==2.1.1",
    "pycparser==3.12",
    "numpy==2.4.6",
    "networkx==3.6.1",
    "graphviz==0.21",
    "pydot==4.0.1",
    "pyparsing==3.3.4",
    "rich==15.0.0",
    "markdown-it-py==4.4.0",
    "mdurl==0.1.2",
    "pygments==2.21.1",
    "requests==2.34.2",
    "charset-normalizer==3.5.3",
    "idna==3.22",
    "urllib3==2.8.1",
    "certifi==2026.10.19.post1",
    "packaging==26.4",
)
"""sam-learner 2.1.9 (the last release), pyperplan 1.3 (what its README asks for; it needs
``wheel`` at run time), macq 0.3.11 (the last release) and the whole tree pip resolves for
them on Python 3.11, all from PyPI, each version checked with the learning of the test
domains. ``python-sat`` publishes development releases only."""

VENV = "learning"
"""The venv's folder under ``.peers`` (:func:`venv_path`)."""

FIXES: Mapping[str, str] = {
    "successful-transitions-only": "failed attempts (next state = state) left out: SAM and "
    "macq read every step as an executed action, whose pre-state would drop true "
    "preconditions",
    "negative-preconditions-removed": "the input domain's negative preconditions and "
    ":negative-preconditions removed: pyperplan 1.3 refuses (not ...) in a precondition",
    "complete-states": "each state maps every atom of its dataset to true or false: macq's "
    "Observer looks each fluent of a pre-state up in the post-state",
    "one-based-steps": "steps numbered from 1: macq reads the transition of step i as its "
    "observations i-1 and i",
    "empty-sections-removed": "empty (:types) removed: SAM's exporter prints one for an "
    "untyped domain, which unified-planning does not read",
    "grounded-model-lifted": "macq's ground actions lifted (the operator's parameters for "
    "their arguments) and merged per operator (preconditions intersected, effects united): "
    "its to_pddl writes 0-ary fluents no problem file of the domain can use",
    "distinct-predicate-variables": "repeated variable names in a predicate declaration "
    "renamed: unified-planning 1.3 reads (above ?floor ?floor) as a predicate of one "
    "argument",
    "repeated-arguments-skipped": "macq's ground actions with an object twice among their "
    "arguments left out: they have no single lifting (SAM skips such steps itself)",
}
"""Each fix a result can name, with why it is needed (the module docstring says more)."""

PEER_TIMEOUT = 600.0
"""Seconds a peer's process may take by default (learning is seconds on the test data)."""


class PeerFailed(EngineError):
    """A peer could not learn a domain: its venv, its process or its result failed.

    ``str()`` is one line (the bench prints it in a table's row); ``details`` holds the
    last lines the peer wrote on stderr, where there are any."""

    def __init__(self, reason: str, details: str = "") -> None:
        super().__init__(" ".join(reason.split()))
        self.reason = str(self)
        self.details = details


class PeerTimeout(PeerFailed):
    """The peer did not finish within the time given; a result of the bench, not a bug."""


@dataclass(frozen=True)
class PeerResult:
    """A peer's learned domain, made readable by unified-planning (module docstring).

    ``seconds`` is the peer's own work as measured inside its process (building its
    trajectories, learning, writing its output), not the start of Python nor its imports;
    ``wall_seconds`` the whole call. ``transitions`` the successful transitions handed
    over, ``failed`` the failed attempts left out. ``fixes`` names the fixes applied (keys
    of :data:`FIXES`), in order; ``raw_pddl`` is the peer's own text (SAM's exporter's,
    macq's ``to_pddl``'s); ``notes`` what the peer left out (SAM's steps with a repeated
    object per operator, macq's unliftable ground actions).
    """

    peer: str
    domain_pddl: str
    seconds: float
    wall_seconds: float
    transitions: int
    failed: int
    fixes: tuple[str, ...]
    raw_pddl: str = field(default="", repr=False)
    notes: tuple[str, ...] = ()


# --------------------------------------------------------------------------------------------
# The venv

_ensured: dict[str, Path] = {}
"""The python of the venv :func:`ensure_peer_venv` last made ready in this process."""


def venv_path(root: Path) -> Path:
    """Where :func:`ensure_peer_venv` puts the venv: ``root/.peers/learning``."""
    return peers_folder(root) / VENV


def ensure_peer_venv(root: Path, progress: Callable[[str], None] = print) -> Path:
    """The python of the peers' venv under ``root`` (the bench's output folder), built on
    first use and reused while it has the current :data:`PINS` (``peer_venv``).

    The import check loads both peers' modules as the venv script does and compares every
    pinned package's installed version. A failure (no network, a pip error) raises
    PeerFailed with the tool's last lines in ``details``. The venv made ready here is the
    one :func:`learn_domain` uses in this process unless it is given another.
    """
    names = [p.split("==")[0] for p in PINS]
    versions = {n: p.split("==")[1] for n, p in zip(names, PINS, strict=True)}
    check = ("import importlib.metadata as m, json, pyperplan, pddl.pddl, sam_learner, "
             "sam_learner.core, macq.extract, macq.observation, macq.trace; "
             f"print(json.dumps({{n: m.version(n) for n in {names!r}}}))")
    why = ("sam-learner 2.1.9 runs on pyperplan 1.3, whose top-level module `pddl` would "
           "shadow ours; it and macq run in a venv of their own")
    try:
        python = ensure_pinned_venv(venv_path(root), PINS, check, versions,
                                    label="SAM and macq", why=why, progress=progress)
    except EngineError as error:
        text = str(error)
        raise PeerFailed(text.splitlines()[0], tail(text)) from None
    _ensured["python"] = python
    return python


def _default_root() -> Path:
    """Where the venv goes when no caller made one ready: the user's cache folder."""
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "ltl2pddl"


# --------------------------------------------------------------------------------------------
# The input

_SCRIPT = Path(__file__).with_name("peer_learning_script.py")


def _atom_json(atom: Atom) -> list[object]:
    return [atom.predicate, list(atom.args)]


def _handover(datasets: Sequence[Dataset], domain_name: str) -> tuple[dict[str, Any], int, int]:
    """The JSON of the successful transitions, and how many there are and were left out.

    Per dataset: its objects with their types, a table of the atoms of its states, and the
    trajectories as ``[state, [operator, args], next state]`` with states as indices into
    the table. A failed step leaves the state as it was, so the steps that remain still
    chain."""
    payload: dict[str, Any] = {"domain": domain_name, "datasets": []}
    kept = failed = 0
    for dataset in datasets:
        ids: dict[Atom, int] = {}

        def state(atoms: frozenset[Atom], ids: dict[Atom, int] = ids) -> list[int]:
            return sorted(ids.setdefault(a, len(ids)) for a in sorted(atoms))

        trajectories = []
        for trajectory in dataset.trajectories:
            steps = []
            for t in trajectory:
                if not t.changed:
                    failed += 1
                    continue
                steps.append([state(t.state), [t.action.operator, list(t.action.args)],
                              state(t.next_state)])
            kept += len(steps)
            if steps:
                trajectories.append(steps)
        table = [_atom_json(a) for a in sorted(ids, key=ids.__getitem__)]
        payload["datasets"].append({
            "objects": {o.name: o.type for o in dataset.universe.objects},
            "atoms": table, "trajectories": trajectories})
    return payload, kept, failed


def _actions(tree: list[SExpr]) -> dict[str, list[SExpr]]:
    """The domain's actions by name (lower case)."""
    return {str(part[1]).lower(): part for part in tree[2:]
            if isinstance(part, list) and len(part) > 1 and part[0] == ":action"}


def _action_part(action: list[SExpr], key: str) -> SExpr | None:
    for index in range(2, len(action) - 1):
        if action[index] == key:
            return action[index + 1]
    return None


def _positive(condition: SExpr) -> tuple[SExpr, bool]:
    """``condition`` less its negated conjuncts, and whether it had any."""
    if isinstance(condition, list) and condition[:1] == ["not"]:
        return ["and"], True
    if isinstance(condition, list) and condition[:1] == ["and"]:
        kept = [c for c in condition[1:] if not (isinstance(c, list) and c[:1] == ["not"])]
        return ["and", *kept], len(kept) < len(condition) - 1
    return condition, False


def _sam_input(tree: list[SExpr]) -> tuple[str, bool]:
    """The input domain for SAM, and whether negative preconditions were removed."""
    removed = False
    out: list[SExpr] = list(tree[:2])
    for part in tree[2:]:
        if isinstance(part, list) and part[:1] == [":requirements"]:
            kept = [r for r in part if str(r).lower() != ":negative-preconditions"]
            removed |= len(kept) < len(part)
            part = kept
        elif isinstance(part, list) and part[:1] == [":action"]:
            part = list(part)
            for index in range(2, len(part) - 1):
                if part[index] == ":precondition":
                    part[index + 1], negated = _positive(part[index + 1])
                    removed |= negated
        out.append(part)
    return render_file(out), removed


# --------------------------------------------------------------------------------------------
# The output


def _literal_order(expr: SExpr) -> tuple[bool, str]:
    """Atoms before negated ones, each in text order."""
    return isinstance(expr, list) and expr[:1] == ["not"], render(expr)


def _sorted_conjunction(expr: SExpr) -> SExpr:
    if isinstance(expr, list) and expr[:1] == ["and"]:
        return ["and", *sorted(expr[1:], key=_literal_order)]
    return expr


def _distinct_predicate_variables(tree: list[SExpr]) -> bool:
    """Rename repeated variables in the predicate declarations of ``tree`` (in place);
    True if any. unified-planning 1.3 reads ``(above ?floor ?floor)`` as a predicate of one
    argument (the project's reader works around it; a text handed on should not need
    that). Declaration names carry no meaning, so the renaming is exact."""
    renamed = False
    for declaration in (section(tree, ":predicates") or [])[1:]:
        if not isinstance(declaration, list):
            continue
        seen: set[str] = set()
        for index, item in enumerate(declaration):
            if isinstance(item, str) and item.startswith("?"):
                name, suffix = item, 2
                while name.lower() in seen:
                    name, suffix = f"{item}-{suffix}", suffix + 1
                if name != item:
                    declaration[index] = name
                    renamed = True
                seen.add(name.lower())
    return renamed


def _sam_output(raw: str, order: Sequence[str]) -> tuple[str, list[str]]:
    """SAM's exporter's text made readable by unified-planning, its actions in the true
    domain's ``order``, each precondition and effect a sorted conjunction (as macq's)."""
    tree = parse_define(raw, "SAM's learned domain")
    fixes: list[str] = []
    out: list[SExpr] = list(tree[:2])
    for part in tree[2:]:
        if isinstance(part, list) and len(part) == 1 and part[0] in (
                ":types", ":constants", ":requirements", ":predicates"):
            if "empty-sections-removed" not in fixes:
                fixes.append("empty-sections-removed")
            continue
        if isinstance(part, list) and part[:1] == [":action"]:
            continue
        out.append(part)
    actions = _actions(tree)
    if not actions:
        raise PeerFailed("SAM learned no action (its exporter leaves out an action without "
                         "precondition or effect)")
    ranks = {name: rank for rank, name in enumerate(order)}
    for name in sorted(actions, key=lambda n: (ranks.get(n, len(ranks)), n)):
        action = list(actions[name])
        for index in range(2, len(action) - 1):
            if action[index] in (":precondition", ":effect"):
                body = action[index + 1]
                conjunction = body if isinstance(body, list) and body[:1] == ["and"] else [
                    "and", body]
                action[index + 1] = _sorted_conjunction(conjunction)
        out.append(action)
    if _distinct_predicate_variables(out):
        fixes.append("distinct-predicate-variables")
    return render_file(out), fixes


_Lifted = tuple[str, tuple[str, ...]]


def _macq_output(actions: Sequence[Mapping[str, Any]], tree: list[SExpr]
                 ) -> tuple[str, list[str], list[str]]:
    """macq's ground actions lifted and merged per operator, written with the true
    domain's declarations: the text, the fixes applied and the notes."""
    fixes = ["grounded-model-lifted"]
    true_actions = _actions(tree)
    constants_section = section(tree, ":constants")
    constants = {name.lower() for name, _ in typed_pairs(constants_section[1:])
                 } if constants_section else set()
    merged: dict[str, tuple[set[_Lifted], set[_Lifted], set[_Lifted]]] = {}
    skipped: dict[str, int] = {}
    for ground in actions:
        operator, args = str(ground["operator"]), [str(a) for a in ground["args"]]
        parameters = _action_part(true_actions[operator], ":parameters")
        variables = [str(p) for p in parameters if str(p).startswith("?")
                     ] if isinstance(parameters, list) else []
        if len(set(args)) < len(args) or len(variables) != len(args):
            skipped[operator] = skipped.get(operator, 0) + 1
            continue
        where = dict(zip(args, variables, strict=True))

        def lift(atoms: Sequence[Sequence[Any]], where: dict[str, str] = where
                 ) -> set[_Lifted]:
            out: set[_Lifted] = set()
            for name, objects in atoms:
                terms = [where.get(o, o if o in constants else "") for o in objects]
                if all(terms):
                    out.add((str(name), tuple(terms)))
            return out

        pre, add, delete = (lift(ground[k]) for k in ("precondition", "add", "delete"))
        if operator in merged:
            old = merged[operator]
            merged[operator] = (old[0] & pre, old[1] | add, old[2] | delete)
        else:
            merged[operator] = (pre, add, delete)
    if skipped:
        fixes.append("repeated-arguments-skipped")
    if not merged:
        raise PeerFailed("macq learned no liftable action")

    def atom(lifted: _Lifted) -> SExpr:
        return [lifted[0], *lifted[1]]

    requirements = section(tree, ":requirements") or []
    out: list[SExpr] = ["define", tree[1],
                        [":requirements", ":strips",
                         *([":typing"] if ":typing" in [str(r).lower() for r in requirements]
                           else [])]]
    for key in (":types", ":constants", ":predicates"):
        declared = section(tree, key)
        if declared is not None:
            out.append(copy.deepcopy(declared))
    for operator in sorted(merged, key=list(true_actions).index):
        pre, add, delete = merged[operator]
        effect: list[SExpr] = [atom(a) for a in sorted(add)]
        effect += [["not", atom(d)] for d in sorted(delete)]
        out.append([":action", true_actions[operator][1],
                    ":parameters", _action_part(true_actions[operator], ":parameters") or [],
                    ":precondition", ["and", *(atom(p) for p in sorted(pre))],
                    ":effect", ["and", *effect]])
    if _distinct_predicate_variables(out):
        fixes.append("distinct-predicate-variables")
    notes = [f"{operator}: {count} ground action(s) with a repeated object left out"
             for operator, count in sorted(skipped.items())]
    return render_file(out), fixes, notes


def _check_readable(text: str, peer: str) -> None:
    """Refuse a learned domain unified-planning cannot read, naming UP's complaint."""
    from unified_planning.io import PDDLReader

    try:
        PDDLReader().parse_problem_string(text)
    except Exception as error:  # noqa: BLE001 - pyparsing's, UP's and Python's errors alike
        reason = " ".join(str(error).split()) or type(error).__name__
        raise PeerFailed(f"{peer}'s domain, after the fixes, is not PDDL that "
                         f"unified-planning reads: {reason}") from None


# --------------------------------------------------------------------------------------------
# The run


def learn_with_peer(peer: str, datasets: Sequence[Dataset], true_domain: Path,
                    work_dir: Path, *, timeout: float = PEER_TIMEOUT,
                    python: Path | None = None) -> PeerResult:
    """``peer``'s domain learned from the successful transitions of ``datasets``, fixed
    (module docstring) so that unified-planning reads it with the true problem files.

    ``true_domain`` is the domain file the data come from: SAM reads its declarations (its
    preconditions removed where negative), macq's lifted domain takes its types, constants,
    predicates and parameters, and both keep its name. ``work_dir`` receives the files
    handed over (``work_dir/<peer>/``: the data, SAM's input domain, the peer's output), and
    keeps them. ``python`` is :func:`ensure_peer_venv`'s; by default the one made ready in
    this process, else one built under the user's cache folder (``~/.cache/ltl2pddl``).
    The peer's process is killed after ``timeout`` seconds (PeerTimeout).

    Raises PeerFailed with a one-line reason when the datasets hold no successful
    transition, the peer's process fails (the last line it wrote on stderr in the reason,
    more in ``details``), or its output is not a domain unified-planning reads; InputError
    for an unknown peer or data that do not fit the domain.
    """
    started = time.perf_counter()
    expect_type(peer, str, "learn_with_peer: peer")
    if peer not in PEERS:
        raise UnknownName(f"unknown peer {peer!r}; choose from {', '.join(PEERS)}")
    datasets = list(datasets)
    for index, dataset in enumerate(datasets):
        expect_type(dataset, Dataset, f"learn_with_peer: datasets[{index}]")
    timeout = expect_float(timeout, "learn_with_peer: timeout", above=0)
    true_domain, work_dir = Path(true_domain), Path(work_dir)
    try:
        domain_text = true_domain.read_text(encoding="utf-8")
    except OSError as error:
        raise InputError(f"cannot read the true domain {true_domain}: {error}") from None
    tree = parse_define(domain_text, str(true_domain))
    if len(tree) < 2 or not isinstance(tree[1], list) or len(tree[1]) != 2:
        raise InputError(f"{true_domain}: expected (define (domain NAME) ...)")
    name = str(tree[1][1])
    operators = {t.action.operator for d in datasets for t in d.transitions}
    unknown = sorted(operators - set(_actions(tree)))
    if unknown:
        raise InputError(f"the datasets use operator(s) {', '.join(unknown)}, which "
                         f"{true_domain} does not define")

    payload, kept, failed = _handover(datasets, name)
    if kept == 0:
        what = (f"all {failed} transitions are failed attempts (next state = state)"
                if failed else "they hold no transition")
        raise PeerFailed(f"{peer} learns from successful transitions only, and the "
                         f"{len(datasets)} dataset(s) have none: {what}")
    fixes = ["successful-transitions-only"] if failed else []
    folder = work_dir / peer
    folder.mkdir(parents=True, exist_ok=True)
    for stale in ("out.pddl", "out-problem.pddl", "result.json"):
        (folder / stale).unlink(missing_ok=True)
    if peer == "sam":
        sam_domain, removed = _sam_input(tree)
        (folder / "domain.pddl").write_text(sam_domain, encoding="utf-8")
        if removed:
            fixes.append("negative-preconditions-removed")
    else:
        fixes += ["complete-states", "one-based-steps"]
    (folder / "data.json").write_text(json.dumps(payload), encoding="utf-8")

    if python is None:
        python = _ensured.get("python") or ensure_peer_venv(_default_root())
    try:
        done = subprocess.run([str(python), "-I", str(_SCRIPT), peer, str(folder)],
                              capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired as error:
        stderr = error.stderr.decode(errors="replace") if isinstance(error.stderr, bytes) \
            else (error.stderr or "")
        raise PeerTimeout(f"{peer} did not finish within {timeout:g} s", tail(stderr)
                          ) from None
    except OSError as error:
        raise PeerFailed(f"{peer}'s python {python} could not start: {error}; "
                         "ensure_peer_venv builds it") from None
    if done.returncode != 0:
        last = tail(done.stderr, 1) or "(nothing on stderr)"
        reason = (f"{last} (exit code {done.returncode})" if last.startswith(f"{peer} failed")
                  else f"{peer} failed (exit code {done.returncode}): {last}")
        raise PeerFailed(reason, tail(done.stderr, 20))
    raw = (folder / "out.pddl").read_text(encoding="utf-8")
    result = json.loads((folder / "result.json").read_text(encoding="utf-8"))
    notes: list[str] = []
    if peer == "sam":
        text, more = _sam_output(raw, list(_actions(tree)))
        notes = [f"{operator}: {count} step(s) with a repeated object left out by SAM"
                 for operator, count in sorted(result.get("skipped", {}).items())]
    else:
        text, more, notes = _macq_output(result["actions"], tree)
    fixes += more
    _check_readable(text, peer)
    return PeerResult(peer, text, float(result["seconds"]), time.perf_counter() - started,
                      kept, failed, tuple(fixes), raw, tuple(notes))


def learn_domain(peer: str, datasets: Sequence[Dataset], true_domain: Path, work_dir: Path,
                 *, timeout: float = PEER_TIMEOUT) -> str:
    """The learned domain's PDDL text, readable by unified-planning together with the true
    problem files (:func:`learn_with_peer`, which also says what was fixed and how long the
    peer took)."""
    return learn_with_peer(peer, datasets, true_domain, work_dir, timeout=timeout).domain_pddl
