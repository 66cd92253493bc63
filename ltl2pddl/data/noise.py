"""Noisy copies of a dataset: what a labelling function and a success detector get wrong.

A learner that only ever meets clean symbolic transitions is untested on what real
perception hands it: atoms the detector missed or hallucinated, and skills that
worked but were judged to have failed. ``with_noise`` makes that data from clean data
with known rates and a seed, so that robustness can be measured (issue 25 §4) against
the clean model on the same trajectories.

The module is pure data (no numpy, no torch), so it can be used wherever datasets are.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Sequence

from ltl2pddl.core.symbols import Atom, State, Transition, Universe
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError, expect_float, expect_int


def with_noise(
    dataset: Dataset, *, atoms: float = 0.0, failures: float = 0.0, seed: int
) -> Dataset:
    """A copy of ``dataset`` whose observations are corrupted, reproducibly from ``seed``.

    Atom noise (``atoms``, a probability in [0, 1]): each *observed state* of a
    trajectory, s0, s1, ..., sn (where step t's next state is step t+1's state), is
    corrupted once and independently of the others, as a detector labelling each frame
    would be; so a step's recorded next state is the next step's recorded state, and a
    recorded failure (s, a, s) generally shows two different noisy copies of s. In one
    observation, each true atom is dropped with probability ``atoms``, and k false atoms
    are added, k ~ Binomial(#true atoms, ``atoms``), drawn uniformly without replacement
    from the ground atoms that are false in it: the type-consistent groundings of the
    universe's predicates (``universe.signature.predicates``, objects by type, subtypes
    included). Adding as many atoms as are dropped, in expectation, keeps the states'
    sizes unbiased, so noise does not read as "fewer facts" to a learner. Where a
    trajectory is not contiguous (a step's next state is not the next step's state), the
    two are separate observations, each corrupted on its own.

    Failure noise (``failures``, a probability in [0, 1]): a step that succeeded in the
    clean data (its next state differs from its state) is recorded as failed with
    probability ``failures``: its recorded next state is its recorded state. The next
    step still starts from where the world really went (a success detector misjudged the
    outcome; the world did not stay put).

    ``seed`` is required, so that a noisy experiment can always be repeated. Costs and
    metadata are kept; the metadata gains a ``"noise"`` entry with the rates and seed.
    """
    atoms = expect_float(atoms, "with_noise: atoms", 0.0, None)
    failures = expect_float(failures, "with_noise: failures", 0.0, None)
    seed = expect_int(seed, "with_noise: seed", minimum=0)
    for name, rate in (("atoms", atoms), ("failures", failures)):
        if rate > 1.0:
            raise InputError(f"with_noise: {name} is a probability, got {rate}; "
                             "give a value from 0 to 1")
    rng = random.Random(seed)
    ground = ground_atoms(dataset.universe) if atoms > 0 else ()
    trajectories = tuple(
        _noisy_trajectory(traj, atoms, failures, ground, rng) for traj in dataset.trajectories
    )
    metadata = {**dataset.metadata,
                "noise": {"atoms": atoms, "failures": failures, "seed": seed}}
    return Dataset(dataset.universe, trajectories, metadata)


def ground_atoms(universe: Universe) -> tuple[Atom, ...]:
    """Every type-consistent ground atom of ``universe``, in a fixed order (predicates as
    declared, objects as listed), so that the same seed draws the same atoms."""
    out: list[Atom] = []
    for pred in universe.signature.predicates:
        domains = [universe.of_type(t) for t in pred.types]
        out.extend(Atom(pred.name, args) for args in itertools.product(*domains))
    return tuple(out)


def _noisy_trajectory(
    traj: Sequence[Transition],
    atoms: float,
    failures: float,
    ground: Sequence[Atom],
    rng: random.Random,
) -> tuple[Transition, ...]:
    out: list[Transition] = []
    carried: tuple[State, State] | None = None  # (clean, noisy) of the last next state
    for t in traj:
        if carried is not None and carried[0] == t.state:
            state = carried[1]  # the same observation as the previous step's next state
        else:
            state = _noisy_state(t.state, atoms, ground, rng)
        after = _noisy_state(t.next_state, atoms, ground, rng)
        carried = (t.next_state, after)
        # drawn for every step, so that the atom noise does not depend on ``failures``
        missed = rng.random() < failures
        recorded = state if t.changed and missed else after
        out.append(Transition(state, t.action, recorded, t.cost))
    return tuple(out)


def _noisy_state(state: State, rate: float, ground: Sequence[Atom], rng: random.Random) -> State:
    """``state`` with each atom dropped with probability ``rate`` and Binomial(|state|,
    ``rate``) false atoms added, uniformly among those of ``ground`` not in ``state``."""
    if rate == 0.0:
        return state
    ordered = sorted(state)  # set order varies between runs; the draws must not
    kept = [a for a in ordered if rng.random() >= rate]
    extra = sum(rng.random() < rate for _ in ordered)
    if extra:
        false = [a for a in ground if a not in state]
        kept += rng.sample(false, min(extra, len(false)))
    return frozenset(kept)


__all__ = ["ground_atoms", "with_noise"]
