"""Write a trace file from a simulator of your own: a ferry that carries one car at a time.

    python examples/ferry_traces.py OUT

This is what a user's logging code looks like: plain Python and ``json``, nothing of
ltl2pddl. It writes ``OUT/ferry.jsonl``, random walks in two small ferry problems (one
header each, then a line per step), and ``OUT/ferry-4.pddl``, a larger problem in PDDL
for the domain learned from them. Then (docs/traces.md, "Your own data: trace files")::

    ltl2pddl learn --traces OUT/ferry.jsonl --out runs/ferry
    ltl2pddl solve --pddl runs/ferry/domain.pddl OUT/ferry-4.pddl --formula 'F on(car3)'
"""

from __future__ import annotations

import json
import random
import sys
from pathlib import Path

State = frozenset[tuple[str, ...]]


def successor(state: State, action: tuple[str, ...]) -> State | None:
    """The ferry's physics: the next state, or None when the action cannot be done."""
    name, *args = action
    if name == "sail":
        here, there = args
        if ("ferry-at", here) in state and here != there:
            return state - {("ferry-at", here)} | {("ferry-at", there)}
    elif name == "board":
        car, port = args
        if {("at", car, port), ("ferry-at", port), ("deck-free",)} <= state:
            return state - {("at", car, port), ("deck-free",)} | {("on", car)}
    elif name == "debark":
        car, port = args
        if {("on", car), ("ferry-at", port)} <= state:
            return state - {("on", car)} | {("at", car, port), ("deck-free",)}
    return None


def text(atom: tuple[str, ...]) -> str:
    return f"{atom[0]}({','.join(atom[1:])})"


def walks(ports: list[str], cars: dict[str, str], count: int, steps: int,
          rng: random.Random) -> list[str]:
    """``count`` random walks from the start: half the steps an action that works, half any
    action at all (most fail, which shows the learner what each one needs)."""
    actions = [("sail", a, b) for a in ports for b in ports]
    actions += [(op, c, p) for op in ("board", "debark") for c in cars for p in ports]
    start: State = frozenset({("ferry-at", ports[0]), ("deck-free",),
                              *(("at", c, p) for c, p in cars.items())})
    lines = []
    for k in range(count):
        state = start
        lines.append(json.dumps({"trajectory": k}))
        for _ in range(steps):
            doable = [a for a in actions if successor(state, a) is not None]
            action = rng.choice(doable if rng.random() < 0.5 else actions)
            after = successor(state, action)
            line: dict[str, object] = {"state": sorted(map(text, state)),
                                       "action": text(action)}
            if after is None:
                line["failed"] = True
            else:
                line["next"] = sorted(map(text, after))
                state = after
            lines.append(json.dumps(line))
    return lines


def header(ports: list[str], cars: dict[str, str], name: str) -> str:
    return json.dumps({
        "domain": "ferry", "problem": name,
        "objects": {**{p: "port" for p in ports}, **{c: "car" for c in cars}},
        "predicates": {"ferry-at": ["port"], "at": ["car", "port"], "on": ["car"],
                       "deck-free": []},
    })


PROBLEM = """\
(define (problem ferry-4)
  (:domain ferry)
  (:objects port1 port2 port3 port4 - port car1 car2 car3 - car)
  (:init (ferry-at port4) (deck-free) (at car1 port1) (at car2 port2) (at car3 port3))
  (:goal (and (at car1 port4) (at car2 port1) (at car3 port2))))
"""


def main(out: Path) -> None:
    rng = random.Random(0)
    lines = [header(["port1", "port2"], {"car1": "port1"}, "ferry-2")]
    lines += walks(["port1", "port2"], {"car1": "port1"}, 10, 30, rng)
    cars = {"car1": "port1", "car2": "port3"}
    lines.append(header(["port1", "port2", "port3"], cars, "ferry-3"))
    lines += walks(["port1", "port2", "port3"], cars, 20, 40, rng)
    out.mkdir(parents=True, exist_ok=True)
    (out / "ferry.jsonl").write_text("\n".join(lines) + "\n")
    (out / "ferry-4.pddl").write_text(PROBLEM)
    steps = sum(1 for line in lines if '"state"' in line)
    print(f"wrote {out / 'ferry.jsonl'} ({steps} steps) and {out / 'ferry-4.pddl'}")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(Path(sys.argv[1]))
