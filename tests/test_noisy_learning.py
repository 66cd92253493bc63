"""Learning from noisy observations: flipped atoms must not split an effect into spurious
rules a planner could exploit, nor take a condition out of a safe precondition.

``ltl2pddl.data.noise.with_noise`` corrupts clean random walks of ``tests/pddl/porter.pddl``
at known rates (seeded), so the learned rules can be held to the true domain's.
"""

from __future__ import annotations

import math

import pytest

from learners import learn_model
from ltl2pddl.app.reports import noise_line
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.data.noise import with_noise
from ltl2pddl.io.pddl_reader import (
    model_from_up,
)
from skills.pddl.world import random_walk_dataset
from tests.learned_plans import plans_found_valid
from tests.pddl_problems import ProblemFiles

RATE = 0.05


@pytest.fixture(scope="module")
def porter(tmp_path_factory: pytest.TempPathFactory) -> tuple[ProblemFiles, LearnedModel]:
    """Ten walks of 100 steps on each of three porter problems, 5% of every observed
    state's atoms flipped (as many false atoms added as true ones dropped)."""
    files = ProblemFiles(tmp_path_factory.mktemp("pddl"), seed=0)
    clean = [random_walk_dataset(files.read("porter", i), 10, 100, seed=i) for i in range(3)]
    noisy = [with_noise(d, atoms=RATE, seed=100 + i) for i, d in enumerate(clean)]
    changed = sum(t != u for d, e in zip(clean, noisy, strict=True)
                  for t, u in zip(d.transitions, e.transitions, strict=True))
    assert changed > len(clean[0].transitions), "the noise must touch most transitions"
    return files, learn_model(noisy, method="lnn", seed=0, progress=False)


def test_flipped_atoms_do_not_make_effects_of_their_own(
    porter: tuple[ProblemFiles, LearnedModel],
) -> None:
    files, model = porter
    true = model_from_up(files.read("porter", 0))
    learned = {(r.operator, o.effect) for r in model.rules for o in r.outcomes}
    assert learned == {(r.operator, r.outcomes[0].effect) for r in true.rules}
    noisy = sum(c["noisy"] for c in model.metadata["clusters"])
    assert noisy > 0, "the clustering must have judged some transitions noise"
    # what `ltl2pddl learn` tells the user about it
    line = noise_line(model.metadata)
    assert line is not None and line.startswith(f"{noisy} of 3000 transitions (")
    for rule in model.rules:
        # the effect happens whenever the rule fires: noise is not read as failures
        assert sum(o.probability for o in rule.outcomes) > 0.85, rule.format()


@pytest.mark.engines  # Fast Downward on the learned domain
def test_noisy_domain_plans_are_valid_in_the_world(
    porter: tuple[ProblemFiles, LearnedModel],
) -> None:
    files, model = porter
    found, valid = plans_found_valid(model, files, "porter")
    assert valid == found >= 5


def test_noise_allowance_bounds_chance_at_every_scale() -> None:
    """How many events noise may explain where ``expected`` are expected: never fewer than
    expected, within a few standard deviations, growing with it; also past the point
    where exp(-expected) underflows (a fold on 5% noise met expectations in the
    thousands, and the exact Poisson sum never ended)."""
    from learners.effect_noise import noise_allowance

    scales = [0.5, 5.0, 50.0, 99.0, 100.0, 101.0, 1_000.0, 100_000.0]
    allowances = [noise_allowance(e) for e in scales]
    assert allowances == sorted(allowances)
    for expected, allowed in zip(scales, allowances, strict=True):
        assert expected <= allowed <= expected + 4 * math.sqrt(expected) + 5
    assert noise_allowance(0.0) == 0
