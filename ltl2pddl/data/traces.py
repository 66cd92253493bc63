"""Trace files as Datasets: the logs users bring, read for the learner, and written back.

The format (JSON Lines: an optional header with the objects, predicates and types, then
one transition per line) is described in :mod:`ltl2pddl.io.trace_format`, which reads
and writes it without knowing ``Dataset``; this module is the public face, in Datasets::

    from ltl2pddl.data.traces import read_traces
    datasets = read_traces(["monday.jsonl", "tuesday.jsonl"])   # one per header
    model = learn_model(datasets)

Several files are read as one body of data: they must share one vocabulary (a predicate,
operator or type declared twice is declared alike), and an operator no header declares
gets its parameter types from its uses in all of them. Nothing is returned unless every
line of every file is right; the error names ``path:line:``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import ArgumentTypeError, InputError, expect_type
from ltl2pddl.io.files import atomic_write_text, read_text
from ltl2pddl.io.trace_format import (
    TRACES_FORMAT,
    TRACES_SCHEMA,
    TRACES_SCHEMA_VERSION,
    TraceFormatError,
    TraceProblem,
    format_traces,
    parse_traces,
)

__all__ = [
    "TRACES_FORMAT",
    "TRACES_SCHEMA",
    "TRACES_SCHEMA_VERSION",
    "TraceFormatError",
    "read_traces",
    "write_traces",
]


def read_traces(paths: str | os.PathLike[str] | Iterable[str | os.PathLike[str]]
                ) -> list[Dataset]:
    """The Datasets of trace files, one per header (one per file without headers), in
    the order of the files and their headers, all over one signature.

    ``paths`` is one path or several. Raises :class:`TraceFormatError` (a
    ``FileFormatError``, an ``InputError``) at the first wrong line, naming ``path:line:``.
    """
    listed = _paths(paths)
    sources = [(path, read_text(path)) for path in listed]
    return [Dataset(p.universe, p.trajectories, p.metadata) for p in parse_traces(sources)]


def write_traces(datasets: Dataset | Sequence[Dataset], path: str | os.PathLike[str], *,
                 overwrite: bool = False) -> Path:
    """Write ``datasets`` to one trace file, each under a full header, atomically; an
    existing file is kept unless ``overwrite`` (``RefusingToOverwrite``)."""
    listed = [datasets] if isinstance(datasets, Dataset) else list(datasets)
    for i, data in enumerate(listed):
        expect_type(data, Dataset, f"write_traces: datasets[{i}]")
    if not listed:
        raise InputError("write_traces: no datasets to write")
    expect_type(path, (str, os.PathLike), "write_traces: path", "a file path")
    problems = [TraceProblem(d.universe, d.trajectories, d.metadata) for d in listed]
    return atomic_write_text(path, format_traces(problems), overwrite=overwrite)


def _paths(paths: str | os.PathLike[str] | Iterable[str | os.PathLike[str]]
           ) -> list[str | os.PathLike[str]]:
    if isinstance(paths, str | os.PathLike):
        return [paths]
    if isinstance(paths, bytes) or not isinstance(paths, Iterable):
        raise ArgumentTypeError(f"read_traces: paths must be a path or a list of paths, got "
                                f"{type(paths).__name__}")
    listed = list(paths)
    for i, path in enumerate(listed):
        expect_type(path, (str, os.PathLike), f"read_traces: paths[{i}]", "a file path")
    if not listed:
        raise InputError("read_traces: no trace files given")
    return listed
