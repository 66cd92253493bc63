"""Noisy data: ``with_noise``'s semantics, what a labelling function and a success
detector get wrong, at known rates.

The semantics are checked on a synthetic dataset big enough for the rates to show
(about 10,000 observations), with a type hierarchy so that the atoms noise adds can be
checked against the declared argument types, subtypes included.
"""

from __future__ import annotations

import itertools
import random

import pytest

from ltl2pddl.core.symbols import (
    Atom,
    GroundAction,
    Object,
    OperatorSignature,
    Predicate,
    Signature,
    State,
    Transition,
    Universe,
)
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.data.noise import ground_atoms, with_noise
from ltl2pddl.errors import InputError

SIGNATURE = Signature(
    "yard",
    predicates=(
        Predicate("parked", ("vehicle", "place")),
        Predicate("road", ("place", "place")),
        Predicate("full", ("vehicle",)),
        Predicate("busy", ()),
    ),
    operators=(OperatorSignature("drive", (("v", "vehicle"), ("to", "place"))),),
    type_parents=(("object", None), ("place", "object"), ("depot", "place"),
                  ("vehicle", "object"), ("truck", "vehicle")),
)
UNIVERSE = Universe(SIGNATURE, (
    Object("p1", "place"), Object("p2", "place"), Object("hub", "depot"),
    Object("v1", "vehicle"), Object("t1", "truck"), Object("t2", "truck"),
))
VEHICLES = ("v1", "t1", "t2")
PLACES = ("p1", "p2", "hub")


def _walks(trajectories: int = 200, steps: int = 50, seed: int = 0) -> Dataset:
    """Random drives: each vehicle parked somewhere; a drive succeeds with probability
    0.7 (the vehicle moves), else nothing changes. Roads are static, full flips."""
    rng = random.Random(seed)
    roads = {Atom("road", (a, b)) for a in PLACES for b in PLACES if a != b}
    out = []
    for _ in range(trajectories):
        where = {v: rng.choice(PLACES) for v in VEHICLES}
        full = {v: rng.random() < 0.5 for v in VEHICLES}

        def state(where: dict[str, str] = where, full: dict[str, bool] = full) -> State:
            return frozenset(roads | {Atom("parked", (v, p)) for v, p in where.items()}
                             | {Atom("full", (v,)) for v in VEHICLES if full[v]})

        traj = []
        for _ in range(steps):
            before = state()
            v, to = rng.choice(VEHICLES), rng.choice(PLACES)
            if rng.random() < 0.7 and where[v] != to:
                where[v] = to
                full[v] = not full[v]
            traj.append(Transition(before, GroundAction("drive", (v, to)), state(), 1.0))
        out.append(tuple(traj))
    return Dataset(UNIVERSE, tuple(out))


@pytest.fixture(scope="module")
def clean() -> Dataset:
    return _walks()


def _observations(data: Dataset) -> list[State]:
    """Each trajectory's observed states once: every step's state, then the last next."""
    return [s for traj in data.trajectories
            for s in [t.state for t in traj] + [traj[-1].next_state]]


def test_atom_noise_drops_and_adds_at_the_rate(clean: Dataset) -> None:
    for rate in (0.01, 0.05):
        noisy = with_noise(clean, atoms=rate, seed=3)
        true = dropped = added = 0
        for before, after in zip(_observations(clean), _observations(noisy), strict=True):
            true += len(before)
            dropped += len(before - after)
            added += len(after - before)
        # ~110,000 true atoms: the binomial's standard deviation is under 0.1% of them
        assert dropped / true == pytest.approx(rate, rel=0.1)
        assert added / true == pytest.approx(rate, rel=0.1)


def test_each_observation_is_corrupted_once(clean: Dataset) -> None:
    """A step's next state is the next step's state, noisy or not: one frame, one label."""
    noisy = with_noise(clean, atoms=0.05, seed=4)
    for traj in noisy.trajectories:
        for t, following in itertools.pairwise(traj):
            assert t.next_state == following.state
    # a failure (s, a, s) is two frames, so it shows two different corruptions of s
    failed = [(c, n) for c_traj, n_traj in zip(clean.trajectories, noisy.trajectories,
                                               strict=True)
              for c, n in zip(c_traj, n_traj, strict=True) if not c.changed]
    assert sum(n.state != n.next_state for _, n in failed) > len(failed) / 2


def test_added_atoms_respect_the_declared_types(clean: Dataset) -> None:
    noisy = with_noise(clean, atoms=0.05, seed=5)
    added = {a for before, after in zip(_observations(clean), _observations(noisy),
                                        strict=True) for a in after - before}
    for atom in added:
        types = SIGNATURE.predicate(atom.predicate).types
        assert len(atom.args) == len(types)
        for arg, type_name in zip(atom.args, types, strict=True):
            assert SIGNATURE.is_subtype(UNIVERSE.get(arg).type, type_name), atom
    # subtypes fill their parents' slots: trucks park, the depot is a place
    assert any(a.predicate == "parked" and a.args[0].startswith("t") for a in added)
    assert any("hub" in a.args for a in added)
    assert Atom("busy") in added  # the 0-ary atom is a ground atom too
    assert len(ground_atoms(UNIVERSE)) == 3 * 3 + 3 * 3 + 3 + 1


def test_failure_noise_records_successes_as_failures(clean: Dataset) -> None:
    noisy = with_noise(clean, failures=0.05, seed=6)
    successes = missed = 0
    for c_traj, n_traj in zip(clean.trajectories, noisy.trajectories, strict=True):
        for c, n in zip(c_traj, n_traj, strict=True):
            assert (n.state, n.action, n.cost) == (c.state, c.action, c.cost)
            if not c.changed:
                assert n == c  # a failure stays a failure
                continue
            successes += 1
            if n.next_state != c.next_state:
                missed += 1
                assert n.next_state == n.state  # recorded as failed: nothing changed
        # the world moved on regardless: the next step starts where it really went
        for c, following in zip(c_traj[:-1], n_traj[1:], strict=True):
            assert following.state == c.next_state
    assert missed / successes == pytest.approx(0.05, rel=0.15)


def test_both_noises_at_once(clean: Dataset) -> None:
    noisy = with_noise(clean, atoms=0.01, failures=0.05, seed=7)
    for n_traj in noisy.trajectories:
        for k, n in enumerate(n_traj):
            recorded_failed = n.next_state == n.state
            if k + 1 < len(n_traj) and not recorded_failed:
                assert n.next_state == n_traj[k + 1].state
    assert noisy.metadata["noise"] == {"atoms": 0.01, "failures": 0.05, "seed": 7}


def test_noise_is_reproducible(clean: Dataset) -> None:
    first = with_noise(clean, atoms=0.05, failures=0.05, seed=8)
    assert with_noise(clean, atoms=0.05, failures=0.05, seed=8) == first
    assert with_noise(clean, atoms=0.05, failures=0.05, seed=9) != first
    # the atom noise does not depend on the failure rate: the same frames, the same labels
    only_atoms = with_noise(clean, atoms=0.05, seed=8)
    assert _observations(only_atoms)[:5] == [t.state for t in first.trajectories[0][:5]]


def test_no_noise_is_the_data_itself(clean: Dataset) -> None:
    assert with_noise(clean, seed=0).trajectories == clean.trajectories


@pytest.mark.parametrize("rates", [{"atoms": -0.1}, {"atoms": 1.5}, {"failures": 2.0},
                                   {"failures": float("nan")}])
def test_rates_must_be_probabilities(clean: Dataset, rates: dict[str, float]) -> None:
    with pytest.raises(InputError):
        with_noise(clean, seed=0, **rates)
