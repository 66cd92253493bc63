"""ltl2pddl: learn a world's operators, export PDDL, and plan for LTL instructions.

This package is the symbolic core. It imports neither torch nor pybullet, so that
planning and PDDL work stays light; learners and skills live in sibling packages.
"""

from ltl2pddl.core.model import LearnedModel
from ltl2pddl.core.rules import Effect, LiftedAtom, Literal, Outcome, Rule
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
from ltl2pddl.errors import Ltl2pddlError
from ltl2pddl.io.model_file import load_model, save_model

__version__ = "0.1.0"

__all__ = [
    "Atom",
    "Dataset",
    "Effect",
    "ExecutionResult",
    "GroundAction",
    "LearnedModel",
    "LiftedAtom",
    "Ltl2pddlError",
    "Literal",
    "Object",
    "OperatorSignature",
    "Outcome",
    "Predicate",
    "Rule",
    "Signature",
    "State",
    "SymbolicWorld",
    "Transition",
    "Universe",
    "load_model",
    "save_model",
]
