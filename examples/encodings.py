"""Compile and solve long instructions in Room with each encoding; print the figures.

The instructions of issue 27's table: 8, 16 and 32 ordered visits (the 32 interleave
``At`` and ``Visited``), and conjunctions of 8 and 16 eventualities, on Room's learned
model (K = 50, seed 0) from its seed-0 start. For each encoding: the automaton it gave
(``auto`` says which it chose), compile seconds (automaton and product), the product's
lifted actions and fluents, Fast Downward's status and seconds (LAMA, 60 s), and the
plan's length. A first measurement, not ``ltl2pddl bench formulas`` (to come).

    python examples/encodings.py [--encodings single parallel linear auto] [--timeout 60]
"""

from __future__ import annotations

import argparse
import time

from ltl2pddl.app import domains
from ltl2pddl.compile.product import compile_product
from ltl2pddl.engines.solve import solve
from ltl2pddl.errors import Ltl2pddlError
from ltl2pddl.io.plans import plan_to_ground_actions
from ltl2pddl.ltl import parse_formula
from ltl2pddl.ltl.conjunction import ENCODINGS, instruction_automaton
from skills.room import RoomWorld

ROOMS = [f"r{i}" for i in (3, 7, 12, 5, 9, 14, 2, 11, 16, 6, 1, 10, 15, 4, 13, 8)]


def sequence(atoms: list[str]) -> str:
    text = f"F {atoms[-1]}"
    for atom in reversed(atoms[:-1]):
        text = f"F({atom} & {text})"
    return text


CASES = {
    "8 ordered": sequence([f"At({r})" for r in ROOMS[:8]]),
    "16 ordered": sequence([f"At({r})" for r in ROOMS]),
    "32 ordered": sequence([x for r in ROOMS for x in (f"At({r})", f"Visited({r})")]),
    "8 conjuncts": " & ".join(f"F At({r})" for r in ROOMS[:8]),
    "16 conjuncts": " & ".join(f"F At({r})" for r in ROOMS),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--encodings", nargs="+", choices=ENCODINGS,
                        default=["single", "parallel", "linear", "auto"])
    parser.add_argument("--timeout", type=float, default=60.0)
    args = parser.parse_args()
    model = domains.room_model(seed=0)
    world = RoomWorld()
    init = world.reset(seed=0)
    print("| task | encoding | automaton | compile s | actions | fluents | Fast Downward | "
          "s | length |\n|---|---|---|---|---|---|---|---|---|")
    for name, text in CASES.items():
        formula = parse_formula(text, world.universe)
        for encoding in args.encodings:
            started = time.perf_counter()
            try:
                automaton = instruction_automaton(formula, "cosafe", encoding, args.timeout)
                product = compile_product(model, world.universe, init, automaton)
            except Ltl2pddlError as error:
                print(f"| {name} | {encoding} | refused: {str(error)[:70]} | | | | | | |")
                continue
            compiled = time.perf_counter() - started
            started = time.perf_counter()
            result = solve(product.problem, "fast-downward", timeout=args.timeout)
            searched = time.perf_counter() - started
            length = (len(plan_to_ground_actions(product.exported, result.plan))
                      if result.solved else "–")
            print(f"| {name} | {encoding} | {type(automaton).__name__} | {compiled:.3f} | "
                  f"{len(product.problem.actions)} | {len(product.problem.fluents)} | "
                  f"{result.status} | {searched:.2f} | {length} |", flush=True)


if __name__ == "__main__":
    main()
