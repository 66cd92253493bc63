"""``ltl2pddl learn --traces`` and ``learn --pddl``: learning from data the user brings.

``--traces FILE ...`` learns from trace files (``ltl2pddl.io.trace_format``), the logs of
the user's own simulator or robot. ``--pddl DOMAIN PROBLEM ...`` explores the user's PDDL
problems with random walks through unified-planning's simulator (``--trajectories`` walks
per problem). Both write what ``learn --domain`` writes: ``model.json``, ``rules.txt`` and
``domain.pddl`` (``--pddl`` also the walks, ``dataset.jsonl``); ``problem.pddl`` only with
``--goal``, since the user's own problem files are the problems.

The learned ``domain.pddl`` is meant to replace the user's domain under their own problem
files, unchanged. So it keeps their vocabulary exactly: the domain's name (the one their
``(:domain ...)`` names), its types, predicates and constants (which problem files use
without declaring). unified-planning's writer names the domain ``<problem>-domain`` and
knows no constants the actions do not mention, so both are set in the text here. With
``--pddl`` every given problem file is read back against the learned domain, and a file
that does not read is reported.

``cli.py`` only dispatches here; learners and skills are imported inside the commands,
as everywhere in the app layer.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ltl2pddl.app import arguments
from ltl2pddl.app.reports import noise_line, rule_warnings
from ltl2pddl.core.symbols import Atom, Object, State, Universe
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError
from ltl2pddl.io.files import atomic_write_text, file_set, read_text
from ltl2pddl.io.model_file import save_model

if TYPE_CHECKING:
    from unified_planning.model import Problem

    from ltl2pddl.core.model import LearnedModel
    from ltl2pddl.io.pddl_writer import ExportedProblem

MODEL_OUTPUTS = ("model.json", "rules.txt", "domain.pddl")
TRACES_DATASET = "dataset.jsonl"
PROBLEM_OUTPUT = "problem.pddl"
DEFAULT_WALKS = 20
"""Random walks per problem for ``--pddl`` without ``--trajectories``: the tests' domains
are learned to valid plans from 20 walks of 100 steps in each of three small problems."""

_PDDL_NAME = re.compile(r"[^0-9A-Za-z_-]")


def add_arguments(learn: argparse.ArgumentParser) -> None:
    """``--traces`` and ``--pddl``, the two sources of data beside ``--domain``."""
    learn.add_argument("--traces", nargs="+", default=None, metavar="FILE",
                       help="learn from trace files (JSON Lines of transitions: the README's "
                       "'Your own data: trace files'), instead of exploring --domain")
    learn.add_argument("--pddl", nargs="+", default=None, metavar=("DOMAIN", "PROBLEM"),
                       help="explore these PDDL problems of DOMAIN by random walks through "
                       f"unified-planning's simulator (--trajectories per problem, default "
                       f"{DEFAULT_WALKS}; --max-steps each), instead of --domain")


def learn_from_inputs(args: argparse.Namespace) -> int:
    """``learn --traces`` or ``learn --pddl``: options checked, outputs refused if they
    exist, inputs read and checked, all before any learning."""
    _check_options(args)
    out = arguments.output_dir(args.out, "--out")
    outputs = MODEL_OUTPUTS + ((TRACES_DATASET,) if args.pddl else ())
    outputs += (PROBLEM_OUTPUT,) if args.goal is not None else ()
    arguments.refuse_existing(out, outputs, args.force)
    if args.traces:
        return _learn_traces(args, out)
    return _learn_pddl(args, out)


def _check_options(args: argparse.Namespace) -> None:
    """What does not go with ``--traces``/``--pddl`` is refused, not ignored."""
    source = "--traces" if args.traces else "--pddl"
    if args.traces and args.pddl:
        raise InputError("--traces and --pddl are two sources of data; give one of them")
    if args.domain is not None:
        raise InputError(f"{source} replaces --domain: the data come from "
                         + ("the trace files" if args.traces else "the PDDL problems")
                         + ", not from a built-in world; give one of the two")
    refused = {"--layout": args.layout is not None,
               "--workers": getattr(args, "workers", None) is not None,
               "--controller": getattr(args, "controller", None) is not None,
               "--policy": getattr(args, "policy", None) is not None,
               "--trust-policy": bool(getattr(args, "trust_policy", False)),
               "--backend": getattr(args, "backend", "local") != "local"}
    if args.traces:
        refused["--trajectories"] = args.trajectories is not None
    for option, given in refused.items():
        if given:
            why = ("the trace files hold the trajectories" if option == "--trajectories"
                   else "it applies to the built-in worlds (--domain)")
            raise InputError(f"{option} does not go with {source}: {why}")
    if args.pddl is not None and len(args.pddl) < 2:
        raise InputError("--pddl takes a domain file and at least one problem file: "
                         "--pddl DOMAIN PROBLEM [PROBLEM ...]")
    if args.goal is not None and not args.goal.strip():
        raise InputError("--goal is empty; give atoms such as 'at(car1,port2)', or leave it "
                         "out: without it no problem.pddl is written")


# --------------------------------------------------------------------------------- traces


def _learn_traces(args: argparse.Namespace, out: Path) -> int:
    from ltl2pddl.data.traces import read_traces

    paths = [arguments.input_file(p, "--traces") for p in args.traces]
    datasets = read_traces(paths)
    _print_data(datasets, "read", f" from {_count(len(paths), 'trace file')}")
    first = datasets[0]
    init = next(t for trajectory in first.trajectories for t in trajectory).state
    goal = _goal(args, first.universe)
    model = _learn(datasets, args)
    model.metadata["source"] = {"traces": [str(p) for p in paths]}
    signature = first.universe.signature
    name = first.metadata.get("problem")
    texts = _export(model, first.universe, init, goal, signature.name,
                    name if isinstance(name, str) else f"{signature.name}-task",
                    _constants(first))
    comment = (f"learned by ltl2pddl from {_count(len(datasets), 'problem')} in "
               + ", ".join(str(p) for p in paths))
    _write(out, args, model, texts, comment)
    return 0


def _count(n: int, what: str) -> str:
    return f"{n} {what}{'s' if n != 1 else ''}"


def _print_data(datasets: Sequence[Dataset], verb: str, where: str = "") -> None:
    transitions = sum(len(d) for d in datasets)
    failed = sum(not t.changed for d in datasets for t in d.transitions)
    walks = sum(1 for d in datasets for t in d.trajectories if t)
    print(f"{verb} {_count(transitions, 'transition')} ({failed} of them failed operators) in "
          f"{_count(walks, 'trajectory').replace('trajectorys', 'trajectories')} of "
          f"{_count(len(datasets), 'problem')}{where}")
    signature = datasets[0].universe.signature
    typed = [t for t in signature.types if t != "object"]
    print(f"  domain {signature.name}: types {', '.join(typed) or '(untyped)'}; "
          f"{len(signature.predicates)} predicates; operators "
          + ", ".join(f"{o.name}({', '.join(f'{v} - {t}' for v, t in o.parameters)})"
                      for o in signature.operators))


# ----------------------------------------------------------------------------------- pddl


def _learn_pddl(args: argparse.Namespace, out: Path) -> int:
    from ltl2pddl.data.traces import write_traces
    from ltl2pddl.io.pddl_reader import initial_state_from_up, read_pddl_problem
    from skills.pddl.world import random_walk_dataset

    domain_path = arguments.input_file(args.pddl[0], "--pddl")
    problem_paths = [arguments.input_file(p, "--pddl") for p in args.pddl[1:]]
    domain_text = read_text(domain_path)
    domain_name = _domain_name(domain_text, domain_path)
    problems = [read_pddl_problem(domain_path, p) for p in problem_paths]
    walks = args.trajectories or DEFAULT_WALKS
    goal = _goal(args, _universe_of(problems[0], problem_paths[0]))
    where = (f"the problem {problem_paths[0]} (seed {args.seed})" if len(problems) == 1 else
             f"each of the {len(problems)} problems (seeds {args.seed} to "
             f"{args.seed + len(problems) - 1})")
    print(f"collecting {walks} random walks of at most {args.max_steps} operators in {where} "
          f"of {domain_path}")
    constant_names = _constant_names(domain_text)
    raw = []
    for i, (problem, path) in enumerate(zip(problems, problem_paths, strict=True)):
        try:
            raw.append(random_walk_dataset(problem, walks, args.max_steps, seed=args.seed + i,
                                           local_probability=args.local_probability,
                                           progress=not args.quiet))
        except InputError as error:
            raise type(error)(f"{path}: {error}") from None
    datasets = _one_vocabulary(raw, domain_name, constant_names, problem_paths)
    _print_data(datasets, "collected")
    model = _learn(datasets, args)
    model.metadata["source"] = {
        "pddl": str(domain_path), "problems": [str(p) for p in problem_paths],
        "trajectories": walks, "max_steps": args.max_steps, "seed": args.seed,
        "local_probability": args.local_probability}
    first = datasets[0]
    texts = _export(model, first.universe, initial_state_from_up(problems[0]), goal,
                    domain_name, problems[0].name or f"{domain_name}-task", _constants(first))
    unreadable = _unreadable(texts[0], problem_paths, out / "domain.pddl")
    comment = (f"learned by ltl2pddl from {_count(walks, 'random walk')} in "
               + ("each of " if len(problem_paths) > 1 else "")
               + f"{', '.join(str(p) for p in problem_paths)} (domain file {domain_path})")
    _write(out, args, model, texts, comment,
           extra={TRACES_DATASET: lambda path: write_traces(datasets, path)})
    if unreadable:
        for path, reason in unreadable:
            print(f"warning: {path} does not read against the learned domain: {reason}",
                  file=sys.stderr)
    else:
        print(("the problem file reads" if len(problem_paths) == 1 else
               f"each of the {len(problem_paths)} problem files reads")
              + f" against {out / 'domain.pddl'}, unchanged")
    return 0


def _universe_of(problem: Problem, path: Path) -> Universe:
    from ltl2pddl.io.pddl_reader import universe_from_up

    try:
        return universe_from_up(problem)
    except InputError as error:
        raise type(error)(f"{path}: {error}") from None


def _domain_name(text: str, path: Path) -> str:
    """The name in ``(define (domain NAME)``: problem files name it in ``(:domain ...)``."""
    match = re.search(r"\(\s*domain\s+([^\s()]+)", re.sub(r";[^\n]*", "", text), re.IGNORECASE)
    if match is None:
        raise InputError(f"{path}: no (define (domain NAME) ...) in it; is it a domain file?")
    return match.group(1)


def _constant_names(text: str) -> list[str]:
    """The names in the domain's ``(:constants ...)`` block (their types are the objects')."""
    body = re.sub(r";[^\n]*", "", text)
    match = re.search(r"\(\s*:constants\b([^()]*)\)", body, re.IGNORECASE)
    if match is None:
        return []
    tokens = match.group(1).split()
    names: list[str] = []
    skip = False
    for token in tokens:
        if skip:
            skip = False
        elif token == "-":
            skip = True
        else:
            names.append(token)
    return names


def _one_vocabulary(raw: Sequence[Dataset], domain_name: str, constants: Sequence[str],
                    paths: Sequence[Path]) -> list[Dataset]:
    """The walks of every problem over one signature, named after the domain (the learned
    domain.pddl takes the name), and with the domain's constants in their metadata, so that
    ``dataset.jsonl`` read with ``learn --traces`` gives the same domain file."""
    signature = replace(raw[0].universe.signature, name=domain_name)
    datasets = []
    for data, path in zip(raw, paths, strict=True):
        own = data.universe.signature
        if (set(own.predicates), set(own.operators), set(own.type_parents)) != (
                set(signature.predicates), set(signature.operators),
                set(signature.type_parents)):
            raise InputError(f"{path}: its vocabulary differs from that of {paths[0]}, read "
                             "with the same domain")
        known = {o.name for o in data.universe.objects}
        metadata = dict(data.metadata)
        present = [c for c in constants if c in known]
        if present:
            metadata["constants"] = present
        datasets.append(Dataset(Universe(signature, data.universe.objects), data.trajectories,
                                metadata))
    return datasets


def _unreadable(domain_text: str, problem_paths: Sequence[Path], domain_path: Path
                ) -> list[tuple[Path, str]]:
    """The problem files that do not read against the learned domain, with the reason."""
    from ltl2pddl.io.pddl_reader import read_pddl_text

    failures = []
    for path in problem_paths:
        try:
            read_pddl_text(domain_text, read_text(path), domain_path=domain_path,
                           problem_path=path)
        except InputError as error:
            failures.append((path, str(error)))
    return failures


# ------------------------------------------------------------------------------- learning


def _goal(args: argparse.Namespace, universe: Universe) -> list[Atom] | None:
    """``--goal`` read against the first problem's objects, before any learning."""
    from ltl2pddl.io.atoms import parse_atoms

    return parse_atoms(args.goal, universe) if args.goal is not None else None


def _learn(datasets: Sequence[Dataset], args: argparse.Namespace) -> LearnedModel:
    from learners import learn_model

    options: dict[str, Any] = {}
    if hasattr(args, "unsafe"):
        options["safe"] = not args.unsafe
    model = learn_model(list(datasets), method=args.method, seed=args.seed, epochs=args.epochs,
                        conjunctions=args.conjunctions, progress=not args.quiet, **options)
    print(f"\nlearned {len(model.rules)} rules in {model.metadata['learning_seconds']:.1f} s "
          f"({args.method}):")
    print("  " + model.format_rules().replace("\n", "\n  "))
    noise = noise_line(model.metadata)
    if noise:
        print(noise)
    for warning in rule_warnings(model):
        print(warning, file=sys.stderr)
    return model


def _constants(data: Dataset) -> list[Object]:
    names = data.metadata.get("constants", [])
    if not isinstance(names, list):
        return []
    return [data.universe.get(n) for n in names if isinstance(n, str) and data.universe.has(n)]


# -------------------------------------------------------------------------------- writing


def _export(model: LearnedModel, universe: Universe, init: State, goal: list[Atom] | None,
            domain_name: str, problem_name: str, constants: Sequence[Object]
            ) -> tuple[str, str]:
    """The texts of domain.pddl and problem.pddl: unified-planning's, with the user's
    domain name and constants (see the module's doc)."""
    from ltl2pddl.io.pddl_writer import model_to_up_problem

    exported = model_to_up_problem(model, universe, init, goal, name=problem_name)
    name = _pddl_name(domain_name)
    domain_text = re.sub(r"\(domain\s+[^\s()]+\)", f"(domain {name})", exported.domain_pddl,
                         count=1)
    problem_text = re.sub(r"\(:domain\s+[^\s()]+\)", f"(:domain {name})",
                          exported.problem_pddl, count=1)
    if constants:
        pddl = {ours: theirs for theirs, ours in exported.pddl_objects.items()}
        domain_text = _with_constants(domain_text, constants, pddl, exported)
        problem_text = _without_objects(problem_text, {pddl[c.name] for c in constants})
    return domain_text, problem_text


def _pddl_name(name: str) -> str:
    safe = _PDDL_NAME.sub("_", name)
    return safe if safe[:1].isalpha() else f"d_{safe}"


def _with_constants(text: str, constants: Sequence[Object], pddl: dict[str, str],
                    exported: ExportedProblem) -> str:
    """``text`` with a ``(:constants ...)`` block before its predicates."""
    by_type: dict[str, list[str]] = {}
    for obj in constants:
        up_type = exported.problem.object(exported.object_names[obj.name]).type
        type_name = "" if exported.untyped else str(up_type.name)
        by_type.setdefault(type_name, []).append(pddl[obj.name])
    lines = [f"   {' '.join(names)}" + (f" - {t}" if t else "") for t, names in by_type.items()]
    block = " (:constants\n" + "\n".join(lines) + "\n )\n"
    for anchor in ("\n (:predicates", "\n (:action"):
        at = text.find(anchor)
        if at >= 0:
            return text[: at + 1] + block + text[at + 1:]
    end = text.rstrip().rfind(")")
    return text[:end] + block + text[end:]


def _without_objects(text: str, names: set[str]) -> str:
    """``text`` (a problem) without ``names`` in its ``(:objects ...)``: a problem does
    not declare the domain's constants again."""
    match = re.search(r"\(:objects\b([^()]*)\)", text)
    if match is None:
        return text
    kept = []
    for line in match.group(1).splitlines():
        tokens = line.split()
        if "-" in tokens:
            at = tokens.index("-")
            left = [t for t in tokens[:at] if t not in names]
            if left:
                kept.append("   " + " ".join(left + tokens[at:]))
        else:
            left = [t for t in tokens if t not in names]
            if left:
                kept.append("   " + " ".join(left))
    block = "" if not kept else "(:objects\n" + "\n".join(kept) + "\n )"
    return text[: match.start()] + block + text[match.end():]


def _write(out: Path, args: argparse.Namespace, model: LearnedModel, texts: tuple[str, str],
           comment: str, extra: Mapping[str, Callable[[Path], object]] | None = None) -> None:
    """The outputs, as one set (``file_set``): an interruption or a full disk leaves the
    folder as it was."""
    domain_text, problem_text = texts
    header = f"; {comment}\n"
    written = [*(extra or {}), "model.json", "rules.txt", "domain.pddl"]
    if args.goal is not None:
        written.append(PROBLEM_OUTPUT)
    with file_set(out, written, overwrite=args.force) as stage:
        for extra_name, write in (extra or {}).items():
            write(stage / extra_name)
        save_model(model, stage / "model.json")
        atomic_write_text(stage / "rules.txt", model.format_rules() + "\n")
        atomic_write_text(stage / "domain.pddl", header + domain_text)
        if args.goal is not None:
            atomic_write_text(stage / PROBLEM_OUTPUT, header + problem_text)
    if args.goal is not None:
        print(f"\ngoal of problem.pddl: {args.goal}")
    name = re.search(r"\(domain\s+([^\s()]+)\)", domain_text)
    print(f"\nwrote {', '.join(written)} to {out}/"
          + (f" (domain {name.group(1)}, for your own problem files)" if name else ""))
