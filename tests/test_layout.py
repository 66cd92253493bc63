"""The package layout's promises: the core imports light, never reaches into the learners or
the skills, and no project modules import each other in a circle.

Imports are read from the source with ``ast`` (module level and inside functions alike),
so an import that only runs on some code path counts as much as one at the top.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("ltl2pddl", "learners", "skills")


@dataclass(frozen=True)
class ImportEdge:
    """``importer`` imports project module ``target`` at ``line``."""

    importer: str
    target: str
    line: int
    type_checking: bool  # inside an ``if TYPE_CHECKING:`` block


def module_files(root: Path, packages: tuple[str, ...]) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file of ``packages`` under ``root``
    (a package is named by its ``__init__.py``)."""
    modules: dict[str, Path] = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(nodes: Iterable[ast.AST], type_checking: bool = False
             ) -> Iterator[tuple[ast.Import | ast.ImportFrom, bool]]:
    """Every import statement in ``nodes`` and below, and whether it sits under
    ``if TYPE_CHECKING:`` (its ``else`` branch runs for real)."""
    for node in nodes:
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node, type_checking
        elif isinstance(node, ast.If) and _is_type_checking(node.test):
            yield from _imports(node.body, True)
            yield from _imports(node.orelse, type_checking)
        else:
            yield from _imports(ast.iter_child_nodes(node), type_checking)


def _absolute(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    """The module ``from ... import`` reads from, with relative levels resolved."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base.pop()  # a module's siblings live in its package
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_edges(root: Path, packages: tuple[str, ...] = PACKAGES) -> list[ImportEdge]:
    """Imports between project modules. ``import a.b`` and ``from a.b import x`` (x not a
    module) import ``a.b`` (a package: its ``__init__``); ``from a import b`` with ``b`` a
    module imports ``a.b`` only: a package's ``__init__`` re-exporting its submodules would
    otherwise close a circle with every submodule that imports a sibling."""
    modules = module_files(root, packages)
    edges: list[ImportEdge] = []
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node, type_checking in _imports(tree.body):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                source = _absolute(name, is_package, node)
                for alias in node.names:
                    submodule = f"{source}.{alias.name}"
                    targets.append(submodule if submodule in modules else source)
            edges += [ImportEdge(name, t, node.lineno, type_checking)
                      for t in dict.fromkeys(targets) if t in modules and t != name]
    return edges


def find_cycles(edges: list[ImportEdge]) -> list[list[str]]:
    """One circle (``[a, b, ..., a]``) per strongly connected group of modules (Tarjan)."""
    graph: dict[str, list[str]] = {}
    for edge in edges:
        graph.setdefault(edge.importer, []).append(edge.target)
        graph.setdefault(edge.target, [])
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[set[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in graph[node]:
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            group = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                group.add(member)
                if member == node:
                    break
            if len(group) > 1:
                groups.append(group)

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return [_circle_in(group, graph) for group in groups]


def _circle_in(group: set[str], graph: dict[str, list[str]]) -> list[str]:
    """A shortest circle through the group's first module, found breadth first."""
    start = min(group)
    parents: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following = []
        for node in frontier:
            for nxt in sorted(set(graph[node]) & group):
                if nxt == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(parents[path[-1]])
                    return [start] + path[::-1][1:] + [start]
                if nxt not in parents:
                    parents[nxt] = node
                    following.append(nxt)
        frontier = following
    raise AssertionError(f"no circle in the strongly connected group {sorted(group)}")


def describe(cycle: list[str], edges: list[ImportEdge]) -> str:
    """``a -> b (a.py:12) -> ...``: each step with the line that makes it."""
    lines = {(e.importer, e.target): e.line for e in edges}
    steps = [cycle[0]]
    for importer, target in zip(cycle, cycle[1:], strict=False):
        steps.append(f"{target} (line {lines[(importer, target)]} of {importer})")
    return " -> ".join(steps)


def _assert_not_loaded(code: str, modules: set[str]) -> None:
    """After ``code`` runs in a fresh interpreter, none of ``modules`` is imported."""
    check = f"import sys; {code}; loaded = {sorted(modules)!r}; " \
        "loaded = [m for m in loaded if m in sys.modules]; assert not loaded, loaded"
    done = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True,
                          cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr


# ------------------------------------------------------------------------------ the tests


def test_importing_the_core_loads_neither_torch_pybullet_learners_nor_skills() -> None:
    _assert_not_loaded("import ltl2pddl", {"torch", "pybullet", "learners", "skills"})


def test_the_core_never_imports_learners_or_skills() -> None:
    """Outside ltl2pddl/app/, not even lazily or for type checking."""
    bad = [f"{e.importer} imports {e.target} (line {e.line})" for e in import_edges(ROOT)
           if e.importer.split(".")[0] == "ltl2pddl"
           and e.importer.split(".")[:2] != ["ltl2pddl", "app"]
           and e.target.split(".")[0] in ("learners", "skills")]
    assert not bad, "\n".join(bad)


def test_no_import_circles_between_project_modules() -> None:
    edges = [e for e in import_edges(ROOT) if not e.type_checking]
    assert len(edges) > 100, "the reader found suspiciously few imports"
    cycles = find_cycles(edges)
    assert not cycles, "import circles:\n" + "\n".join(describe(c, edges) for c in cycles)


def test_the_circle_finder_names_circles(tmp_path: Path) -> None:
    """Relative, lazy and ``from package import submodule`` imports all count; a
    TYPE_CHECKING import is marked as such; a package re-exporting its submodules is no
    circle."""
    files = {
        "pkg/__init__.py": "from pkg.a import A\n",
        "pkg/a.py": "from . import b\nA = 1\n",
        "pkg/b.py": "def f():\n    from .c import C\n    return C\n",
        "pkg/c.py": "import pkg.a\nC = 2\n",
        "pkg/d.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import c\n",
        "pkg/sub/__init__.py": "from pkg.sub.e import E\n",
        "pkg/sub/e.py": "from pkg.sub import f\nE = 3\n",
        "pkg/sub/f.py": "import os\n",
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    edges = import_edges(tmp_path, ("pkg",))
    assert [e for e in edges if e.type_checking] == [ImportEdge("pkg.d", "pkg.c", 3, True)]
    cycles = find_cycles([e for e in edges if not e.type_checking])
    assert cycles == [["pkg.a", "pkg.b", "pkg.c", "pkg.a"]]
    assert describe(cycles[0], edges) == (
        "pkg.a -> pkg.b (line 1 of pkg.a) -> pkg.c (line 2 of pkg.b) -> pkg.a (line 1 of pkg.c)"
    )


COMMANDS = "ltl2pddl.app.commands"


def test_no_command_module_imports_another() -> None:
    """A command is read in one file: what two commands share lives outside
    ``app/commands/`` (``app/options.py``, ``app/worlds.py``)."""
    bad = [f"{e.importer} imports {e.target} (line {e.line})" for e in import_edges(ROOT)
           if e.importer.startswith(COMMANDS + ".") and e.target.startswith(COMMANDS + ".")]
    assert not bad, "\n".join(bad)


def test_only_the_commands_and_the_cli_build_parsers() -> None:
    """Sub-commands are created in ``app/commands/`` (and the root parser in ``app/cli.py``),
    so ``--help`` is what one module per command says."""
    builders = ("add_subparsers(", ".add_parser(", "ArgumentParser(")
    allowed = {ROOT / "ltl2pddl" / "app" / "cli.py"}
    bad = []
    for path in sorted((ROOT / "ltl2pddl").rglob("*.py")):
        if path in allowed or (ROOT / "ltl2pddl" / "app" / "commands") in path.parents:
            continue
        text = path.read_text(encoding="utf-8")
        bad += [f"{path.relative_to(ROOT)}: {b}" for b in builders if b in text]
    assert not bad, "\n".join(bad)


def test_the_command_line_is_assembled_not_written_in_one_file() -> None:
    lines = (ROOT / "ltl2pddl" / "app" / "cli.py").read_text(encoding="utf-8").count("\n")
    assert lines <= 300, f"ltl2pddl/app/cli.py has {lines} lines; a command belongs in " \
        "ltl2pddl/app/commands/"


def test_building_the_command_line_imports_no_heavy_package() -> None:
    """Every benchmark module is imported to build ``ltl2pddl bench``'s parser (each declares
    its own subcommand), so none may import unified-planning, torch, PyBullet, SB3, Spot or
    Ray at its top: ``ltl2pddl --help`` and a mistyped formula would wait for them."""
    _assert_not_loaded("from ltl2pddl.app.cli import build_parser; build_parser()",
                       {"unified_planning", "torch", "pybullet", "stable_baselines3", "spot",
                        "ray", "matplotlib", "numpy"})


def test_a_command_other_than_bench_builds_no_benchmark_parser() -> None:
    """``ltl2pddl solve`` with a typo answers before the benchmark modules are imported
    (``bench startup`` times it)."""
    _assert_not_loaded("from ltl2pddl.app.cli import build_parser; build_parser('solve')",
                       {"ltl2pddl.app.bench.planners", "ltl2pddl.app.bench.pddl_goals",
                        "ltl2pddl.app.bench.learning"})


def test_each_benchmark_declares_its_own_subcommand() -> None:
    """Adding a benchmark touches one file: ``commands/bench.py`` names none of them."""
    from ltl2pddl.app.commands.bench import benchmark_modules

    text = (ROOT / "ltl2pddl" / "app" / "commands" / "bench.py").read_text(encoding="utf-8")
    modules = benchmark_modules()
    names = [m.__name__.rsplit(".", 1)[1] for m in modules]
    assert {"planners", "learning", "skills", "adapt", "startup"} <= set(names), names
    named = [n for n in names if f"bench import {n}" in text or f"bench.{n}" in text]
    assert not named, f"commands/bench.py names benchmark modules {named}"


STAGES = ("errors", "core", "io", "backends", "data ltl", "compile", "engines", "execution",
          "app up")
"""The pipeline's packages in the order data flows (a stage imports only earlier ones and
its own; ``data`` and ``ltl`` side by side, as the UP plugin ``up`` and the ``app``)."""

def _stage(module: str) -> int | None:
    parts = module.split(".")
    if parts[0] != "ltl2pddl" or len(parts) < 2:
        return None
    return next(i for i, names in enumerate(STAGES) if parts[1] in names.split())


def test_no_package_imports_one_of_a_later_stage() -> None:
    bad = [f"{e.importer} imports {e.target} (line {e.line})" for e in import_edges(ROOT)
           if (a := _stage(e.importer)) is not None and (b := _stage(e.target)) is not None
           and b > a]
    assert not bad, "\n".join(bad)
