"""ltl2pddl: learn a world's operators, export PDDL, and plan for LTL instructions.

This package is the symbolic core. It imports neither torch nor pybullet, so that
planning and PDDL work stays light; learners and skills live in sibling packages.
"""

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import Effect, LiftedAtom, LiftedOperator, Literal, Outcome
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
from ltl2pddl.core.world import ExecutionResult, SymbolicWorld
from ltl2pddl.data.dataset import Dataset

__version__ = "0.1.0"

__all__ = [
    "Atom",
    "Dataset",
    "Effect",
    "ExecutionResult",
    "GroundAction",
    "LearnedModel",
    "LiftedAtom",
    "LiftedOperator",
    "Literal",
    "Object",
    "OperatorSignature",
    "Outcome",
    "Predicate",
    "Signature",
    "State",
    "SymbolicWorld",
    "Transition",
    "Universe",
]
