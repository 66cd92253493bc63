"""``--backend ray`` on a local Ray of 2 CPUs: the same files as the local backend, and a
worker killed under a sweep costs a retry, not the sweep."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from ltl2pddl.app.cli import main
from ltl2pddl.backends.ray_backend import RayBackend
from tests.jobs_for_backends import DieOnce, MakeWarm, square_unless_three, where
from tests.processes import processes

pytestmark = pytest.mark.ray

QUICK = ["experiments", "--quick", "--quiet"]
SWEEP_CSVS = ("ours.csv", "baselines.csv")


@pytest.fixture(scope="module")
def ray_backend() -> Iterator[RayBackend]:
    import ray

    os.environ.pop("RAY_ADDRESS", None)
    backend = RayBackend(num_cpus=2)
    yield backend
    ray.shutdown()


@pytest.fixture(scope="module")
def local_quick(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("local-quick")
    assert main([*QUICK, "--out", str(out), "--workers", "2"]) == 0
    return out


def test_jobs_raise_die_and_keep_warm_state_on_ray_as_on_the_local_backend(
        ray_backend: RayBackend, tmp_path: Path) -> None:
    outcomes = sorted(ray_backend.run(square_unless_three, list(range(5))),
                      key=lambda o: o.index)
    assert [o.value for o in outcomes] == [0, 1, 4, None, 16]
    assert "ValueError: three is not allowed here" in (outcomes[3].error or "")
    assert outcomes[3].attempts == 1
    died = sorted(ray_backend.run(DieOnce(tmp_path, 1), list(range(4))), key=lambda o: o.index)
    assert [(o.value, o.attempts) for o in died] == [(100, 1), (101, 2), (102, 1), (103, 1)]
    warm = list(ray_backend.run(where, list(range(8)), setup=MakeWarm(tmp_path)))
    assert sorted(o.value[0] for o in warm if o.value) == list(range(8))
    pids = {o.value[1] for o in warm if o.value}
    setups = {p.name: p.read_text().count("setup") for p in tmp_path.glob("setup-*")}
    # one warm state per actor, built once and kept between jobs
    assert sorted(setups) == sorted(f"setup-{pid}" for pid in pids)
    assert set(setups.values()) == {1}
    # Actors that die under a job are replaced, and the job runs again.
    died = sorted(ray_backend.run(DieOnce(tmp_path, 12), [11, 12, 13],
                                  setup=MakeWarm(tmp_path)), key=lambda o: o.index)
    assert [(o.value, o.attempts) for o in died] == [(111, 1), (112, 2), (113, 1)]


def test_the_quick_sweep_writes_the_same_csvs_on_ray_though_a_worker_is_killed(
        ray_backend: RayBackend, local_quick: Path, tmp_path: Path) -> None:
    """The CSVs are the local backend's, byte for byte, although a thread watches the
    process table for a Ray worker running a job (Ray titles it after the function) and
    kills it with SIGKILL, as the OOM killer would: its job runs again."""
    killed: list[int] = []

    def kill_one() -> None:
        deadline = time.monotonic() + 120
        while not killed and time.monotonic() < deadline:
            for pid, (_, _, command) in processes().items():
                if command.startswith("ray::_run_task"):
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    return
            time.sleep(0.02)

    killer = threading.Thread(target=kill_one, daemon=True)
    killer.start()
    assert main([*QUICK, "--out", str(tmp_path), "--backend", "ray"]) == 0
    killer.join(timeout=5)
    assert len(killed) == 1, "no Ray worker was seen running a job"
    for name in SWEEP_CSVS:
        assert (tmp_path / name).read_bytes() == (local_quick / name).read_bytes(), name


def test_a_room_collection_of_twenty_trajectories_is_the_same_on_ray(
        ray_backend: RayBackend, tmp_path: Path) -> None:
    """``learn --workers 2`` and ``learn --backend ray`` collect trajectory k from its own
    seed, so they write the same data set, and the same model from it."""
    common = ["learn", "--domain", "room", "--trajectories", "20", "--quiet"]
    assert main([*common, "--workers", "2", "--out", str(tmp_path / "local")]) == 0
    assert main([*common, "--backend", "ray", "--out", str(tmp_path / "ray")]) == 0
    for name in ("dataset.jsonl", "domain.pddl", "rules.txt"):
        assert ((tmp_path / "ray" / name).read_bytes()
                == (tmp_path / "local" / name).read_bytes()), name
    models = [json.loads((tmp_path / where / "model.json").read_text())
              for where in ("local", "ray")]
    for model in models:  # how long learning took is the one thing that may differ
        model["metadata"].pop("learning_seconds")
    assert models[0] == models[1]


DETERMINED = ("family", "size", "instance", "engine", "status", "length", "cost", "valid",
              "states")
"""The planner benchmark's columns that do not depend on the machine's load (times,
memory and messages with times in them do)."""


@pytest.mark.engines
def test_the_planner_benchmarks_quick_set_gives_the_same_answers_on_ray(
        ray_backend: RayBackend, tmp_path: Path) -> None:
    """ENHSP is left out: its plans' lengths vary from run to run on one backend too (the
    README's comparison says so)."""
    import csv

    engines = ["--engines", "fast-downward", "ltl2pddl-vi"]
    local, ray = tmp_path / "local", tmp_path / "ray"
    assert main(["bench", "planners", "--quick", *engines, "--out", str(local),
                 "--workers", "2"]) == 0
    assert main(["bench", "planners", "--quick", *engines, "--out", str(ray),
                 "--backend", "ray", "--workers", "2"]) == 0
    tables = [[{k: row[k] for k in DETERMINED}
               for row in csv.DictReader((where / "planners.csv").open())]
              for where in (local, ray)]
    assert len(tables[0]) == 20 and all(r["status"] == "solved" for r in tables[0])
    assert tables[0] == tables[1]


@pytest.mark.pybullet
def test_the_blocks_skill_trials_give_the_same_reports_on_ray(
        ray_backend: RayBackend, tmp_path: Path) -> None:
    """One job per controller and operator, on actors that keep their simulators: the
    same successes and simulation steps as one process (the seconds are the machine's)."""
    local, ray = tmp_path / "local", tmp_path / "ray"
    assert main(["bench", "skills", "--quick", "--quiet", "--out", str(local)]) == 0
    assert main(["bench", "skills", "--quick", "--quiet", "--out", str(ray),
                 "--backend", "ray", "--workers", "2"]) == 0

    def counts(folder: Path) -> list[list[str]]:
        rows = (folder / "skills.md").read_text().splitlines()[2:]
        return [[cell.split(",")[0].strip() for cell in row.split("|")[1:-1]] for row in rows]

    assert counts(ray) == counts(local)
    assert [row[0] for row in counts(local)] == ["Pick", "Place", "PutOnTable"]


@pytest.mark.pybullet
@pytest.mark.parametrize(("domain", "report"), [("room", "room_skills.md"),
                                                ("reacher", "reacher_skills.md")])
def test_the_room_and_reacher_skill_trials_give_the_same_reports_on_ray(
        ray_backend: RayBackend, tmp_path: Path, domain: str, report: str) -> None:
    """A job per controller; the reports are the same but for the wall time (the last
    column of the first table)."""
    local, ray = tmp_path / "local", tmp_path / "ray"
    common = ["bench", "skills", "--domain", domain, "--quick", "--quiet"]
    assert main([*common, "--out", str(local)]) == 0
    assert main([*common, "--out", str(ray), "--backend", "ray", "--workers", "2"]) == 0

    def rows(folder: Path) -> list[str]:
        lines = (folder / report).read_text().splitlines()
        first = lines.index("") if "" in lines else len(lines)
        assert lines[0].endswith(("| s |", "| ms wall per reach |")), lines[0]
        return [line.rsplit("|", 2)[0] if k < first else line for k, line in enumerate(lines)]

    assert rows(ray) == rows(local)
    assert "learned" in (local / report).read_text()


def test_an_unreachable_cluster_address_is_refused_after_the_wait_not_retried_for_ever(
        tmp_path: Path) -> None:
    """Ray retries an address where nothing listens for ever, a warning every 5 s, also
    with --quiet. After --ray-connect-timeout: one line naming the address, exit 2, and
    nothing written."""
    import subprocess
    import sys

    env = dict(os.environ, RAY_ADDRESS="127.0.0.1:1",
               PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    out = tmp_path / "e"
    run = subprocess.run([sys.executable, "-m", "ltl2pddl.app.cli", *QUICK, "--parts",
                          "baselines", "--backend", "ray", "--ray-connect-timeout", "1",
                          "--out", str(out)], env=env, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip().splitlines() == [
        "ltl2pddl: error: no Ray cluster answers at 127.0.0.1:1 (RAY_ADDRESS), tried for 1 s: "
        "Connection refused; start one there (`ray start --head`), fix the address, or unset "
        "RAY_ADDRESS for a local Ray (--ray-connect-timeout sets the wait)"]
    assert not out.exists()


def test_an_address_that_listens_is_let_through_and_the_wait_is_checked(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import socket

    from ltl2pddl.backends.base import BackendUnavailable
    from ltl2pddl.backends.ray_backend import CONNECT_VARIABLE, connect_timeout, reachable

    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        reachable(f"127.0.0.1:{server.getsockname()[1]}", 0)
        reachable(f"ray://127.0.0.1:{server.getsockname()[1]}", 0)
    reachable("auto", 0)  # Ray's own forms are Ray's to resolve
    monkeypatch.setenv(CONNECT_VARIABLE, "soon")
    with pytest.raises(BackendUnavailable, match="expected a number of seconds"):
        connect_timeout()
    monkeypatch.setenv(CONNECT_VARIABLE, "2.5")
    assert connect_timeout() == 2.5
