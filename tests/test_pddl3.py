"""UP's PDDL3 route gives the same optimum as our product where it applies, and refuses
what it cannot express exactly."""

from __future__ import annotations

import pytest

from learners import learn_model
from ltl2pddl.compile.pddl3 import (
    NotExpressible,
    constraints_of,
    pddl3_problem,
)
from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.symbols import Atom
from ltl2pddl.data.collect import collect_dataset
from ltl2pddl.engines.bfs import shortest_plan
from ltl2pddl.engines.solve import solve
from ltl2pddl.ltl import ltl_to_automaton, parse_formula
from skills.blocks import BlocksWorld
from skills.room import RoomLayout, RoomWorld


@pytest.mark.engines
def test_sequence_of_visits_becomes_sometime_constraints(room_model: LearnedModel) -> None:
    assert "Visited" in room_model.monotone_predicates()
    assert "At" not in room_model.monotone_predicates()
    world = RoomWorld(RoomLayout.named("counterexample"))
    init = world.reset(seed=0)
    text = "F(Visited(r3) & F(Visited(r2) & F Visited(r4)))"
    formula = parse_formula(text, world.universe)
    route = pddl3_problem(room_model, world.universe, init, formula)
    assert route.sometime == (Atom("Visited", ("r3",)), Atom("Visited", ("r2",)),
                              Atom("Visited", ("r4",)))
    result = solve(route.compiled, "fast-downward-opt", timeout=60)
    assert result.solved
    bfs = shortest_plan(room_model, world.universe, init, ltl_to_automaton(formula))
    assert bfs.plan is not None and len(result.plan.actions) == len(bfs.plan)


def test_order_over_atoms_that_can_become_false_is_refused() -> None:
    world = BlocksWorld(3)
    model = learn_model(collect_dataset(world, 30, 60, seed=0), progress=False)
    formula = parse_formula("F(On(red,blue) & F On(green,red))", world.universe)
    with pytest.raises(NotExpressible, match="On can become false again"):
        constraints_of(formula, model)
    with pytest.raises(NotExpressible, match="no exact PDDL3"):
        constraints_of(parse_formula("F On(red,blue) | F On(blue,red)", world.universe), model)
