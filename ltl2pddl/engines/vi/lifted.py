"""Grounding by templates: each lifted action compiled once, each grounding a few lookups.

UP's grounder substitutes and simplifies a copy of every action per grounding, which costs
milliseconds each: most of a planner call on a product problem of a few thousand
groundings. Here every condition and effect of a lifted action is compiled once into a
closure over the binding of its parameters (a tuple of object names), which builds the
ground fluent's key, looks its bit up, and folds static fluents (those no action changes)
into constants from the initial state, as UP's grounder does. The result is the same
``GroundTask`` (groundings in the same order: actions in the problem's order, parameters
by ``itertools.product`` over each type's objects in the problem's order).

Expressions outside what is compiled here (numeric conditions, quantified effects, costs
that are not constants or static functions) raise ``Unsupported``, and the caller grounds
that problem with UP's grounder instead.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from typing import Any

from unified_planning.model import (
    FNode,
    InstantaneousAction,
    MinimizeActionCosts,
    MinimizeSequentialPlanLength,
    Problem,
)
from unified_planning.model.fluent import get_all_fluent_exp

from ltl2pddl.engines.vi.ground import (
    Condition,
    Effect,
    GroundAction,
    GroundTask,
    all_of,
    any_of,
    conjunction,
    effect_masks,
    holds,
)
from ltl2pddl.engines.vi.mdp import DeadlineReached
from ltl2pddl.errors import Ltl2pddlError

Binding = tuple[str, ...]
"""Object names, in the order of the action's parameters then of any quantified variables."""
Key = tuple[str, tuple[str, ...]]
"""A ground fluent: its name and its arguments' names."""
Template = Callable[[Binding], "Condition | bool"]

_CHECK_EVERY = 256


class Unsupported(Ltl2pddlError):
    """An expression these templates do not compile; ground with UP's grounder instead
    (the engine catches it: it never reaches a user)."""


class _Literal:
    """A fluent over parameters: static (a constant per binding) or a bit of the state."""

    def __init__(self, grounder: LiftedGrounder, node: FNode, scope: dict[str, int]) -> None:
        self.name = node.fluent().name
        if not node.fluent().type.is_bool_type():
            raise Unsupported(f"non-Boolean fluent {self.name}")
        self.getters = [_argument(a, scope) for a in node.args]
        self.static = self.name in grounder.static
        self.grounder = grounder

    def key(self, binding: Binding) -> Key:
        return self.name, tuple(g(binding) for g in self.getters)

    def value(self, binding: Binding) -> bool | int:
        """True/False for a static fluent, else the state bit (an int that is not a bool)."""
        key = self.key(binding)
        if self.static:
            return key in self.grounder.true
        return 1 << self.grounder.index(key)


def _argument(node: FNode, scope: dict[str, int]) -> Callable[[Binding], str]:
    if node.is_object_exp():
        name = node.object().name
        return lambda binding: name
    if node.is_parameter_exp():
        position = scope[node.parameter().name]
    elif node.is_variable_exp():
        position = scope[node.variable().name]
    else:
        raise Unsupported(f"argument {node}")
    return lambda binding: binding[position]


class LiftedGrounder:
    """The templates of one problem, and the ground fluents' bit positions."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        changed = {effect.fluent.fluent().name for action in problem.actions
                   for effect in getattr(action, "effects", ())}
        self.static = {f.name for f in problem.fluents} - changed
        self.true: set[Key] = set()
        self.numbers: dict[Key, float] = {}
        self.bits: dict[Key, int] = {}
        self.read = 0
        """The state bits some condition reads (see ``GroundTask.relevant``)."""
        self._objects: dict[Any, list[str]] = {}
        self._object_nodes: dict[str, FNode] = {}
        em = problem.environment.expression_manager
        for obj in problem.all_objects:
            self._object_nodes[obj.name] = em.ObjectExp(obj)
        initial = 0
        for fluent, value in _initial_values(problem).items():
            key = (fluent.fluent().name, tuple(a.object().name for a in fluent.args))
            if fluent.fluent().type.is_bool_type():
                if value.is_true():
                    self.true.add(key)
                    if key[0] not in self.static:
                        initial |= 1 << self.index(key)
            elif value.is_int_constant() or value.is_real_constant():
                self.numbers[key] = float(value.constant_value())
        self.initial = initial

    def index(self, key: Key) -> int:
        bit = self.bits.get(key)
        if bit is None:
            bit = self.bits[key] = len(self.bits)
        return bit

    def objects(self, typename: Any) -> list[str]:
        names = self._objects.get(typename)
        if names is None:
            names = self._objects[typename] = [o.name for o in self.problem.objects(typename)]
        return names

    # ---- conditions ------------------------------------------------------------------

    def condition(self, node: FNode, scope: dict[str, int]) -> Template:
        """A closure: binding -> a ground condition on the state (or a constant)."""
        if node.is_bool_constant():
            constant = node.bool_constant_value()
            return lambda binding: constant
        if node.is_fluent_exp():
            literal = _Literal(self, node, scope)

            def fluent(binding: Binding) -> Condition | bool:
                value = literal.value(binding)
                if isinstance(value, bool):
                    return value
                self.read |= value
                return lambda s: bool(s & value)
            return fluent
        if node.is_not():
            inner = self.condition(node.arg(0), scope)

            def negation(binding: Binding) -> Condition | bool:
                value = inner(binding)
                if isinstance(value, bool):
                    return not value
                return lambda s: not value(s)
            return negation
        if node.is_and():
            masks = self.conjunction(list(node.args), scope)

            def both(binding: Binding) -> Condition | bool:
                found = masks(binding)
                if found is None:
                    return False
                positive, negative, rest = found
                if not positive and not negative and not rest:
                    return True
                return conjunction(positive, negative, rest)
            return both
        if node.is_or():
            parts = [self.condition(a, scope) for a in node.args]
            return lambda binding: any_of([p(binding) for p in parts])
        if node.is_implies():
            em = self.problem.environment.expression_manager
            return self.condition(em.Or(em.Not(node.arg(0)), node.arg(1)), scope)
        if node.is_iff():
            left, right = (self.condition(a, scope) for a in node.args)

            def same(binding: Binding) -> Condition | bool:
                a, b = left(binding), right(binding)
                if isinstance(a, bool) and isinstance(b, bool):
                    return a == b
                return lambda s: holds(a, s) == holds(b, s)
            return same
        if node.is_equals():
            if not all(a.is_object_exp() or a.is_parameter_exp() or a.is_variable_exp()
                       for a in node.args):
                raise Unsupported(f"numeric equality {node}")
            left_name, right_name = (_argument(a, scope) for a in node.args)
            return lambda binding: left_name(binding) == right_name(binding)
        if node.is_exists() or node.is_forall():
            return self._quantified(node, scope)
        raise Unsupported(f"condition {node}")

    def _quantified(self, node: FNode, scope: dict[str, int]) -> Template:
        variables = node.variables()
        if not all(v.type.is_user_type() for v in variables):
            raise Unsupported(f"quantifier over a non-object type in {node}")
        inner_scope = dict(scope)
        for k, variable in enumerate(variables):
            inner_scope[variable.name] = len(scope) + k
        body = self.condition(node.arg(0), inner_scope)
        domains = [self.objects(v.type) for v in variables]
        exists = node.is_exists()
        width = len(scope)

        def quantified(binding: Binding) -> Condition | bool:
            prefix = binding[:width]
            parts = [body(prefix + combo) for combo in itertools.product(*domains)]
            return any_of(parts) if exists else all_of(parts)
        return quantified

    def conjunction(self, parts: Sequence[FNode], scope: dict[str, int]
                    ) -> Callable[[Binding], tuple[int, int, list[Condition]] | None]:
        """Masks of the positive and negative literals and the other parts' tests, or None
        where a static literal or a part is false (the grounding is impossible). Static
        literals are tested first: they reject most groundings at the cost of a lookup."""
        flat: list[FNode] = []
        stack = list(reversed(parts))
        while stack:
            part = stack.pop()
            if part.is_and():
                stack.extend(reversed(part.args))
            else:
                flat.append(part)
        static: list[tuple[_Literal, bool]] = []
        dynamic: list[tuple[_Literal, bool]] = []
        others: list[Template] = []
        for part in flat:
            positive = not part.is_not()
            atom = part if positive else part.arg(0)
            if atom.is_fluent_exp():
                literal = _Literal(self, atom, scope)
                (static if literal.static else dynamic).append((literal, positive))
            else:
                others.append(self.condition(part, scope))
        true = self.true

        def masks(binding: Binding) -> tuple[int, int, list[Condition]] | None:
            for literal, positive in static:
                if (literal.key(binding) in true) != positive:
                    return None
            pos = neg = 0
            for literal, positive in dynamic:
                bit = 1 << self.index(literal.key(binding))
                if positive:
                    pos |= bit
                else:
                    neg |= bit
            if pos & neg:
                return None
            self.read |= pos | neg
            rest: list[Condition] = []
            for other in others:
                value = other(binding)
                if value is False:
                    return None
                if value is not True:
                    assert not isinstance(value, bool)
                    rest.append(value)
            return pos, neg, rest
        return masks

    # ---- actions ---------------------------------------------------------------------

    def ground(self, deadline: float | None, reachable_only: bool = False) -> GroundTask:
        """Every grounding whose static preconditions hold, in UP's order; with
        ``reachable_only``, only those the delete relaxation can reach from the initial
        state, with the effects of no other grounding built. The rest can never apply,
        and in a product over a grid most groundings are moves between rooms no door or
        lock joins: 90,000 of a 10x10 Room's, against 333 reachable."""
        em = self.problem.environment.expression_manager
        goal = self.condition(em.And(self.problem.goals), {})(())
        cost_of = self._costs()
        candidates: list[tuple[InstantaneousAction, Binding, tuple[int, int, list[Condition]],
                               list[Callable[[Binding], Effect]], float]] = []
        count = 0
        for lifted in self.problem.actions:
            if not isinstance(lifted, InstantaneousAction):
                raise Unsupported(f"{lifted.name} is not instantaneous")
            scope = {p.name: i for i, p in enumerate(lifted.parameters)}
            precondition = self.conjunction(lifted.preconditions, scope)
            effects = [self._effect(e, scope) for e in lifted.effects]
            price = cost_of(lifted, scope)
            domains = [self.objects(p.type) for p in lifted.parameters]
            for binding in itertools.product(*domains):
                count += 1
                if deadline is not None and count % _CHECK_EVERY == 0 \
                        and time.monotonic() > deadline:
                    raise DeadlineReached(
                        f"the timeout passed while grounding ({count} groundings)", 0)
                found = precondition(binding)
                if found is not None:
                    candidates.append((lifted, binding, found, effects, price(binding)))
        built: dict[int, GroundAction | None] = {}

        def build(k: int) -> GroundAction | None:
            if k not in built:
                lifted, binding, (positive, negative, rest), effects, cost = candidates[k]
                built[k] = self._action(lifted, binding, positive, negative, rest, effects,
                                        cost)
            return built[k]

        wanted = (_relaxed_reachable(candidates, build, self.initial) if reachable_only
                  else range(len(candidates)))
        actions = [a for a in (build(k) for k in sorted(wanted)) if a is not None]
        return GroundTask(self.initial, goal, tuple(actions), len(self.bits), self.read)

    def _action(self, lifted: InstantaneousAction, binding: Binding, positive: int,
                negative: int, rest: list[Condition],
                effects: list[Callable[[Binding], Effect]], cost: float) -> GroundAction | None:
        add, delete, dynamic = effect_masks(effect(binding) for effect in effects)
        if not add and not delete and not dynamic:
            return None  # no effect: as UP's grounder, which drops it
        parameters = tuple(self._object_nodes[name] for name in binding)
        test = conjunction(0, 0, rest) if rest else None
        return GroundAction(lifted, parameters, positive, negative, test, add, delete,
                            dynamic, cost)

    def _effect(self, effect: Any, scope: dict[str, int]) -> Callable[[Binding], Effect]:
        if effect.is_forall() or not effect.is_assignment():
            raise Unsupported(f"effect {effect}")
        target = _Literal(self, effect.fluent, scope)
        value = self.condition(effect.value, scope)
        condition = (self.condition(effect.condition, scope) if effect.is_conditional()
                     else None)

        def ground(binding: Binding) -> Effect:
            bit = 1 << self.index(target.key(binding))
            return (True if condition is None else condition(binding)), bit, value(binding)
        return ground

    def _costs(self) -> Callable[[InstantaneousAction, dict[str, int]],
                                 Callable[[Binding], float]]:
        """Unit costs, or each action's cost as a constant or a static numeric function of
        its parameters (``compile_product``'s ``cost-Op(?x)``)."""
        metrics = self.problem.quality_metrics
        action_costs = [m for m in metrics if isinstance(m, MinimizeActionCosts)]
        if any(not isinstance(m, MinimizeActionCosts | MinimizeSequentialPlanLength)
               for m in metrics) or len(action_costs) > 1:
            raise Unsupported(f"metrics {metrics}")
        if not action_costs:
            return lambda action, scope: lambda binding: 1.0
        metric = action_costs[0]

        def cost(action: InstantaneousAction, scope: dict[str, int]
                 ) -> Callable[[Binding], float]:
            expr = metric.get_action_cost(action)
            if expr is None:
                return lambda binding: 1.0
            if expr.is_int_constant() or expr.is_real_constant():
                number = _non_negative(float(expr.constant_value()), action.name)
                return lambda binding: number
            if expr.is_fluent_exp() and expr.fluent().name in self.static:
                name = expr.fluent().name
                getters = [_argument(a, scope) for a in expr.args]
                default = self.problem.fluents_defaults.get(expr.fluent())
                fallback = (float(default.constant_value()) if default is not None
                            and (default.is_int_constant() or default.is_real_constant())
                            else None)

                def lookup(binding: Binding) -> float:
                    key = (name, tuple(g(binding) for g in getters))
                    number = self.numbers.get(key, fallback)
                    if number is None:
                        raise Unsupported(f"no value for {key}")
                    return _non_negative(number, action.name)
                return lookup
            raise Unsupported(f"cost {expr}")
        return cost


def _relaxed_reachable(candidates: Sequence[tuple[Any, Binding, tuple[int, int, Any], Any, float]],
                       build: Callable[[int], GroundAction | None], initial: int) -> set[int]:
    """The candidates whose positive precondition the delete relaxation reaches (negative
    preconditions and other tests taken as satisfiable, a conditional effect as firing):
    an over-approximation of the applicable ones, so dropping the rest is exact. Each
    candidate waits on the bits it lacks and is built once they are all reached."""
    missing: list[int] = []
    waiting: dict[int, list[int]] = {}
    ready: list[int] = []
    for k, (_, _, (positive, _, _), _, _) in enumerate(candidates):
        lacking = positive & ~initial
        missing.append(lacking.bit_count())
        if not lacking:
            ready.append(k)
        while lacking:  # keyed by bit position: hashing a 50,000-bit int is not free
            low = lacking & -lacking
            lacking ^= low
            waiting.setdefault(low.bit_length(), []).append(k)
    reached, kept = initial, set()
    while ready:
        k = ready.pop()
        kept.add(k)
        action = build(k)
        if action is None:
            continue
        adds = action.add
        for _, bit, _ in action.dynamic:
            adds |= bit
        new = adds & ~reached
        reached |= new
        while new:
            low = new & -new
            new ^= low
            for j in waiting.pop(low.bit_length(), ()):
                missing[j] -= 1
                if not missing[j]:
                    ready.append(j)
    return kept


def _non_negative(number: float, action: str) -> float:
    if number < 0:
        from unified_planning.exceptions import UPUnsupportedProblemTypeError

        raise UPUnsupportedProblemTypeError(f"negative cost {number} for {action}")
    return number


def _initial_values(problem: Problem) -> dict[FNode, FNode]:
    """The values set explicitly, and the defaults only of Boolean fluents that default to
    true: UP's ``initial_values`` builds an expression for every ground fluent of every
    default, which took half of grounding a 10x10 Room product (50,000 fluents, nearly all
    false). Numeric defaults are read where a cost needs them (``fluents_defaults``)."""
    values = dict(problem.explicit_initial_values)
    for fluent, default in problem.fluents_defaults.items():
        if fluent.type.is_bool_type() and default.is_true():
            for node in get_all_fluent_exp(problem, fluent):
                values.setdefault(node, default)
    return values


def ground_lifted(problem: Problem, deadline: float | None,
                  reachable_only: bool = False) -> GroundTask:
    """The ground task of ``problem`` by templates; raises ``Unsupported`` where UP's
    grounder must do it."""
    return LiftedGrounder(problem).ground(deadline, reachable_only)
