"""Runs in the learning peers' venv (``learning_peers``), never in ours: SAM or macq on the
transitions handed over in a folder.

``python -I peer_learning_script.py PEER FOLDER``. ``FOLDER/data.json`` holds the
successful transitions (``learning_peers`` has dropped the failed ones), each dataset with
its objects and their types, an atom table, and per trajectory a list of
``[state, [operator, args], next state]`` with states as indices into the atom table. For
SAM, ``FOLDER/domain.pddl`` is the input domain (the true one less its negative
preconditions, which pyperplan 1.3 does not read). The peer writes ``FOLDER/out.pddl``
(SAM's learned domain as its exporter writes it; macq's ``Model.to_pddl`` text) and
``FOLDER/result.json``: the seconds of its own work (building its trajectories, learning,
writing) and, for macq, the learned ground actions (its Observer model) for
``learning_peers`` to lift. Anything failing prints one line ``<peer> failed <stage>:
<error>`` last on stderr and exits with 1.

This file imports only the peers' packages and the standard library: ``-I`` keeps our
environment (and this folder) off ``sys.path``.
"""

from __future__ import annotations

import json
import sys
import time
import traceback
from pathlib import Path
from typing import Any


def _atoms(table: list[list[Any]], indices: list[int]) -> list[tuple[str, list[str]]]:
    return [(str(table[i][0]), [str(a) for a in table[i][1]]) for i in indices]


def run_sam(folder: Path, data: dict[str, Any]) -> dict[str, Any]:
    """SAM (sam-learner 2.1.9): its trajectory components built from the observed
    transitions, as its own ``TrajectoryGenerator`` builds them from a plan, but with the
    observed successor instead of one pyperplan computes, then ``SAMLearner`` and its
    ``DomainExporter``."""
    from pddl.pddl import Predicate
    from pyperplan import Parser
    from sam_learner import SAMLearner
    from sam_learner.core import DomainExporter
    from sam_learner.core.grounded_action_locator import ground_lifted_action
    from sam_learner.sam_models import State, TrajectoryComponent

    domain_path = folder / "domain.pddl"
    domain = Parser(str(domain_path)).parse_domain(read_from_file=True)
    learner = SAMLearner(working_directory_path=str(folder), domain_file_name="domain.pddl")
    trajectories = []
    for dataset in data["datasets"]:
        # The objects' types: SAM's own StateLiteral looks objects up in a pyperplan
        # problem's objects, which leave out the domain's constants; bound here directly.
        types = {name: domain.types[kind] for name, kind in dataset["objects"].items()}
        table = dataset["atoms"]

        def state(indices: list[int], table: list[list[Any]] = table,
                  types: dict[str, Any] = types) -> Any:
            facts = [Predicate(name, [(o, types[o]) for o in args])
                     for name, args in _atoms(table, indices)]
            return State(facts, domain)

        for steps in dataset["trajectories"]:
            components: list[Any] = []
            for before, (operator, args), after in steps:
                action, bindings = ground_lifted_action(domain.actions[operator], args)
                components.append(TrajectoryComponent(len(components), state(before), action,
                                                      bindings, state(after)))
            trajectories.append(components)
    learned = learner.learn_action_model(trajectories)
    DomainExporter().export_domain(learned, folder / "out.pddl")
    return {"skipped": dict(learner.get_actions_with_duplicated_parameters_histogram())}


def run_macq(folder: Path, data: dict[str, Any]) -> dict[str, Any]:
    """macq 0.3.11's Observer on fully observed traces (``IdentityObservation``).

    Each state maps every atom seen in its dataset to true or false: the Observer compares
    a pre- and a post-state fluent by fluent. Steps are numbered from 1: macq's
    ``ObservedTraceList`` reads the transition of the observation with index i as its
    observations i-1 and i (it notes "obs.index starts at 1").
    """
    from macq.extract import Extract, modes
    from macq.observation import IdentityObservation
    from macq.trace import Action, Fluent, PlanningObject, State, Step, Trace, TraceList

    traces = []
    spelled: dict[str, tuple[str, list[str]]] = {}
    for dataset in data["datasets"]:
        objects = {name: PlanningObject(kind, name) for name, kind in dataset["objects"].items()}
        table = dataset["atoms"]
        fluents = [Fluent(name, [objects[o] for o in args])
                   for name, args in _atoms(table, list(range(len(table))))]
        for fluent, (name, args) in zip(fluents, _atoms(table, list(range(len(table)))),
                                        strict=True):
            spelled[str(fluent)] = (name, args)

        def state(indices: list[int], fluents: list[Any] = fluents) -> Any:
            true = set(indices)
            return State({f: i in true for i, f in enumerate(fluents)})

        for steps in dataset["trajectories"]:
            if not steps:
                continue
            trace = [Step(state(before), Action(operator, [objects[o] for o in args]), i + 1)
                     for i, (before, (operator, args), _) in enumerate(steps)]
            trace.append(Step(state(steps[-1][2]), None, len(steps) + 1))
            traces.append(Trace(trace))
    observed = TraceList(traces).tokenize(IdentityObservation)
    model = Extract(observed, modes.OBSERVER)
    try:  # macq's own PDDL, kept for the record; the lifting works from the model
        model.to_pddl(data["domain"], domain_filename=str(folder / "out.pddl"),
                      problem_filename=str(folder / "out-problem.pddl"))
    except Exception as error:  # noqa: BLE001 - tarski's errors, whatever they are
        message = " ".join(str(error).split())
        (folder / "out.pddl").write_text(f"; macq's to_pddl failed: {type(error).__name__}: "
                                         f"{message}\n")

    def atoms(texts: set[str]) -> list[list[Any]]:
        return sorted([spelled[t][0], spelled[t][1]] for t in texts)

    actions = [{"operator": action.name, "args": [o.name for o in action.obj_params],
                "precondition": atoms(action.precond), "add": atoms(action.add),
                "delete": atoms(action.delete)}
               for action in model.actions]
    actions.sort(key=lambda a: (a["operator"], a["args"]))
    return {"actions": actions}


def main(argv: list[str]) -> int:
    peer, folder = argv[1], Path(argv[2])
    stage = "reading its input"
    try:
        data = json.loads((folder / "data.json").read_text())
        run = {"sam": run_sam, "macq": run_macq}[peer]
        stage = "learning"
        started = time.perf_counter()
        result = run(folder, data)
        result["seconds"] = time.perf_counter() - started
        stage = "writing its result"
        (folder / "result.json").write_text(json.dumps(result))
    except Exception as error:  # noqa: BLE001 - the peer's own errors, whatever they are
        traceback.print_exc()
        message = " ".join(str(error).split()) or "(no message)"
        print(f"{peer} failed {stage}: {type(error).__name__}: {message}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
