"""Bad input to the Python API's ``learn_model``: each case is refused by name before any
learning, never answered with no rules or with a model that planning cannot use later."""

from __future__ import annotations

from dataclasses import replace

import pytest

import learners.api
from learners import learn_model
from ltl2pddl.core.symbols import (
    Atom,
    GroundAction,
    Object,
    Predicate,
    Transition,
    Universe,
)
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.data.dataset import Dataset
from ltl2pddl.errors import InputError, UnknownName
from tests.worlds import Corridor


@pytest.fixture
def data() -> Dataset:
    return collect_dataset(Corridor(move=1.0, seed=0), trajectories=3, max_steps=6, seed=0)


@pytest.fixture(autouse=True)
def no_learning(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every case here must fail in the input checks: reaching the learner is a failure."""

    def learning_started(*args: object, **kwargs: object) -> None:
        raise AssertionError("bad input reached the learner")

    monkeypatch.setattr(learners.api, "_cluster_effects", learning_started)


def _with_atom(t: Transition, atom: Atom) -> Transition:
    return Transition(t.state | {atom}, t.action, t.next_state)


def _learn(data: object, universe: Universe | None = None) -> None:
    learn_model(data, universe, progress=False)  # type: ignore[arg-type]


def test_unknown_predicate_is_named_with_its_index_and_the_nearest_declared(
    data: Dataset,
) -> None:
    items = data.transitions
    items[2] = _with_atom(items[2], Atom("Att", ("c1",)))
    with pytest.raises(UnknownName) as error:
        _learn(items, data.universe)
    text = str(error.value)
    assert "transitions[2].state" in text and "Att(c1)" in text
    assert "did you mean At" in text and "known: At, Adj" in text


def test_atom_of_the_wrong_arity_names_the_declaration(data: Dataset) -> None:
    items = data.transitions
    items[1] = Transition(items[1].state, items[1].action,
                          items[1].next_state | {Atom("At", ("c1", "c2"))})
    with pytest.raises(InputError, match=r"transitions\[1\]\.next_state: At\(c1,c2\): At takes "
                                         r"1 argument\(s\) \(cell\), got 2"):
        _learn(items, data.universe)


def test_object_outside_the_universe_is_named(data: Dataset) -> None:
    items = data.transitions
    items[0] = _with_atom(items[0], Atom("At", ("c9",)))
    with pytest.raises(UnknownName, match=r"transitions\[0\]\.state: At\(c9\): unknown object "
                                          r"'c9' \(did you mean c\d"):
        _learn(items, data.universe)


def test_object_of_the_wrong_type_is_refused(data: Dataset) -> None:
    universe = Universe(data.universe.signature, data.universe.objects + (Object("lamp"),))
    items = [_with_atom(data.transitions[0], Atom("At", ("lamp",)))]
    with pytest.raises(InputError, match=r"At\(lamp\): 'lamp' is a object, but At expects a "
                                         r"cell there"):
        _learn(items, universe)


def test_unknown_operator_is_named_with_the_nearest_declared(data: Dataset) -> None:
    items = data.transitions
    t = items[3]
    items[3] = Transition(t.state, GroundAction("step", t.action.args), t.next_state)
    with pytest.raises(UnknownName) as error:
        _learn(items, data.universe)
    text = str(error.value)
    assert "transitions[3].action" in text and "'step'" in text and "did you mean Step" in text


def test_action_with_too_few_arguments_is_refused_not_a_zip_error(data: Dataset) -> None:
    """Used to end in ``ValueError: zip() argument 2 is shorter than argument 1``."""
    items = data.transitions
    t = items[0]
    items[0] = Transition(t.state, GroundAction("Step", ("c1",)), t.next_state)
    with pytest.raises(InputError, match=r"transitions\[0\]\.action: Step\(c1\) has 1 "
                                         r"argument\(s\), but the signature declares "
                                         r"Step\(X: cell, Y: cell\)"):
        _learn(items, data.universe)


def test_empty_dataset_is_refused_rather_than_learning_no_rules(data: Dataset) -> None:
    with pytest.raises(InputError, match="no transitions to learn from"):
        _learn(Dataset(data.universe, ()))
    with pytest.raises(InputError, match="all 2 datasets are empty"):
        _learn([Dataset(data.universe, ()), Dataset(data.universe, ((),))])
    with pytest.raises(InputError, match="no transitions to learn from"):
        _learn([], data.universe)


def test_bad_transition_inside_a_dataset_is_named_by_trajectory_and_step(
    data: Dataset,
) -> None:
    trajectories = [list(traj) for traj in data.trajectories]
    trajectories[1][2] = _with_atom(trajectories[1][2], Atom("Adj", ("c1", "c9")))
    bad = Dataset(data.universe, tuple(tuple(traj) for traj in trajectories))
    with pytest.raises(UnknownName, match=r"^datasets\[1\]\.trajectories\[1\]\[2\]\.state: "
                                          r"Adj\(c1,c9\): unknown object 'c9'"):
        _learn([data, bad])


def test_datasets_of_different_signatures_say_what_differs(data: Dataset) -> None:
    sig = data.universe.signature
    other_sig = replace(sig, name="corridor2",
                        predicates=sig.predicates + (Predicate("Lit", ("cell",)),))
    other = Dataset(Universe(other_sig, data.universe.objects), data.trajectories)
    with pytest.raises(InputError, match=r"datasets\[1\]: all datasets must share one "
                                         r"signature.*predicates differ: extra Lit"):
        _learn([data, other])


def test_a_universe_beside_a_dataset_is_not_silently_ignored(data: Dataset) -> None:
    other = Universe(data.universe.signature, data.universe.objects[:2])
    with pytest.raises(InputError, match="differs from the Dataset's own"):
        _learn(data, other)
    with pytest.raises(InputError, match="a universe goes only with plain transitions"):
        _learn([data, data], other)


def test_transitions_read_in_another_universe_are_refused(data: Dataset) -> None:
    """Data over another world's objects: the first transition that leaves them is named."""
    first = data.transitions[0].action
    kept = tuple(o for o in data.universe.objects if o.name != first.args[1])
    other = Universe(data.universe.signature, kept)
    with pytest.raises(UnknownName, match=rf"^transitions\[0\]\.action: {first.operator}"
                                          rf"\({first.args[0]},{first.args[1]}\): "
                                          rf"unknown object '{first.args[1]}'"):
        _learn(data.transitions, other)


def test_mixed_or_nested_inputs_are_named(data: Dataset) -> None:
    with pytest.raises(InputError, match=r"datasets\[1\]: expected a Dataset, got "
                                         r"Transition.*do not mix"):
        _learn([data, data.transitions[0]])
    with pytest.raises(InputError, match=r"transitions\[0\]: expected a Transition, got "
                                         r"tuple; for trajectories, pass a Dataset"):
        _learn(list(data.trajectories), data.universe)
    with pytest.raises(InputError, match=r"transitions\[1\]: expected a Transition, got int 7"):
        _learn([data.transitions[0], 7], data.universe)
    with pytest.raises(InputError, match="cannot learn from a str"):
        _learn("data.json", data.universe)
    with pytest.raises(InputError, match="universe: expected a Universe"):
        _learn(data.transitions, data.universe.signature)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="need the universe"):
        _learn(data.transitions)


def test_a_malformed_state_is_named(data: Dataset) -> None:
    t = data.transitions[0]
    bad = Transition(t.state, t.action, ["At(c2)"])  # type: ignore[arg-type]
    with pytest.raises(InputError, match=r"transitions\[0\]\.next_state: expected a "
                                         r"frozenset of Atoms, got list"):
        _learn([bad], data.universe)
    worse = Transition(frozenset({"At(c1)"}), t.action, t.next_state)  # type: ignore[arg-type]
    with pytest.raises(InputError, match=r"transitions\[0\]\.state: expected Atoms, found str"):
        _learn([worse], data.universe)


def test_valid_data_over_several_universes_still_reaches_the_learner(data: Dataset) -> None:
    """The checks let through what is right: datasets of one signature whose objects
    differ (traces of several problems of one domain) pass to the learner."""
    larger = Universe(data.universe.signature,
                      data.universe.objects + (Object("c6", "cell"),))
    with pytest.raises(AssertionError, match="reached the learner"):
        _learn([data, Dataset(larger, data.trajectories)])
    with pytest.raises(AssertionError, match="reached the learner"):
        _learn(data.transitions, data.universe)
    with pytest.raises(AssertionError, match="reached the learner"):
        _learn(data, data.universe)
    with pytest.raises(AssertionError, match="reached the learner"):  # one empty is harmless
        _learn([data, Dataset(data.universe, ())])
