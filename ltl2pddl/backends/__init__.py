"""Where batches of independent jobs run: on this machine, or on a Ray cluster.

Data collection, the planner benchmark, the task checks, the skill trials and the
experiment sweep are all batches of jobs that are pure functions of their items. They go
through one small interface (``base.Backend``) so that a user with a cluster runs the same
command with ``--backend ray`` and gets the same files.
"""

from __future__ import annotations

from ltl2pddl.backends.base import (
    RETRIES,
    Backend,
    BackendUnavailable,
    JobsFailed,
    Outcome,
    Resources,
    stateless,
)
from ltl2pddl.errors import UnknownName

BACKENDS = ("local", "ray")

__all__ = ["BACKENDS", "RETRIES", "Backend", "BackendUnavailable", "JobsFailed", "Outcome",
           "Resources", "backend", "stateless"]


def backend(name: str = "local", workers: int = 2) -> Backend:
    """The backend called ``name``: ``local`` with ``workers`` processes, or ``ray`` on
    the cluster at ``RAY_ADDRESS`` (a local Ray of ``workers`` CPUs when none is set)."""
    if name == "local":
        from ltl2pddl.backends.local import LocalBackend

        return LocalBackend(workers)
    if name == "ray":
        import os

        from ltl2pddl.backends.ray_backend import RayBackend

        return RayBackend(num_cpus=None if os.environ.get("RAY_ADDRESS") else workers)
    raise UnknownName(f"unknown backend {name!r}; choose one of {', '.join(BACKENDS)}")
