"""What the tabular RL baselines share: settings, tables, replay, the training loop.

The paper's two baselines (Xu & Fekri, IJCNN 2022) differ only in what one sampled
experience updates: double Q-learning (``qlearning.py``) updates one of two tables over
the product ``(z, s, op)``, QRM (``qrm.py``) updates one table per automaton state,
counterfactually. Everything around that is here, written once:

* :class:`TabularConfig`, the hyper-parameters, checked at construction;
* :class:`QTable`, a sparse table ``(z, state id) -> {operator: value}`` whose missing
  entries read ``initial_q``;
* :class:`ReplayBuffer`, a ring of compact experiences sampled uniformly with
  replacement: after every environment step, ``updates_per_step`` minibatches of
  ``batch_size`` experiences are replayed (the tabular update applied to each in turn);
* :class:`TabularLearner`, the ε-greedy training loop, greedy evaluation and the JSON
  state of a learner, with the update rule left to the subclasses;
* :class:`Method`, the protocol a caller (the benchmark sweeps) programs against.

Determinism: a learner draws everything (episode seeds, exploration, minibatches,
double-Q's table choice) from its own ``random.Random(config.seed)``, never the global
one, and breaks ties between equal values by the order of the actions the environment
lists, so the same seed in the same (deterministic) world gives the same tables.

Continuation: the episode in progress lives in the :class:`~learners.baselines.task_env.
TaskEnv` (``env.z``, ``env.s``, ``env.t``), not in the learner. ``train`` continues it when
it is still running and starts a new one otherwise, so ``train(env, n); train(env, m)``
is ``train(env, n + m)`` exactly, also across ``state_dict``/``load_state_dict`` into a
new learner (the state holds the random generator, the buffer and the counters). An
evaluation on the same ``TaskEnv`` ends that episode (it resets the world); give
evaluation its own ``TaskEnv`` over its own world to leave training undisturbed.
"""

from __future__ import annotations

import random
import re
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any, ClassVar, NamedTuple, Protocol, Self, runtime_checkable

from learners.baselines.task_env import TaskEnv, Transition, reset_undecided
from ltl2pddl.core.symbols import Atom, GroundAction, State
from ltl2pddl.errors import InputError, expect_float, expect_int

STATE_FORMAT = 1
"""Version of :meth:`TabularLearner.state_dict`'s layout."""


# --------------------------------------------------------------------------------------------
# Settings


@dataclass(frozen=True)
class TabularConfig:
    """Hyper-parameters of both tabular baselines.

    ``gamma`` discounts the task's reward, so a shorter route to acceptance is worth more.
    ``learning_rate`` is the constant step size α of every TD update. Exploration is
    ε-greedy with ε falling linearly from ``epsilon_start`` to ``epsilon_end`` over the
    first ``epsilon_decay_steps`` training steps (0: ``epsilon_end`` from the start).
    ``buffer_size`` experiences are kept; after each environment step ``updates_per_step``
    minibatches of ``batch_size`` are replayed. ``seed`` seeds the learner's own random
    generator.

    Entries never updated read ``initial_q``. The default, 1.0, is the task's default
    goal reward, an upper bound on every value (the reward comes once, at the end), so
    the greedy policy is optimistic about what it has not tried and tries it: with
    ``initial_q=0`` on Room's 48 operators (most fail where the agent is) the greedy
    policy settles on shuttling between two rooms, whose value stays 0 while failures
    go negative, and in 300k steps neither baseline learned a three-subgoal sequence
    that needs a key; with 1.0 both did in 36k-131k steps.
    """

    gamma: float = 0.9
    learning_rate: float = 0.5
    epsilon_start: float = 1.0
    epsilon_end: float = 0.1
    epsilon_decay_steps: int = 10_000
    buffer_size: int = 10_000
    batch_size: int = 32
    updates_per_step: int = 1
    initial_q: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        """Check each field's type and range, naming it; store plain ints and floats (they
        go into a state's JSON)."""
        for name, least in _COUNTS.items():
            object.__setattr__(self, name, expect_int(getattr(self, name),
                                                      f"TabularConfig: {name}", minimum=least))
        for name, (low, above, high) in _REALS.items():
            value = expect_float(getattr(self, name), f"TabularConfig: {name}", low, above)
            if high is not None and value > high:
                raise InputError(f"TabularConfig: {name} must be at most {high:g}, "
                                 f"got {value!r}")
            object.__setattr__(self, name, value)
        if self.epsilon_end > self.epsilon_start:
            raise InputError(f"TabularConfig: epsilon_end ({self.epsilon_end:g}) must not "
                             f"exceed epsilon_start ({self.epsilon_start:g})")

    def epsilon(self, step: int) -> float:
        """ε after ``step`` training steps: the linear schedule."""
        if step >= self.epsilon_decay_steps:
            return self.epsilon_end
        fraction = step / self.epsilon_decay_steps
        return self.epsilon_start + fraction * (self.epsilon_end - self.epsilon_start)

    @classmethod
    def from_json(cls, data: Any) -> TabularConfig:
        """The config a state's ``"config"`` entry holds; unknown keys are refused."""
        if not isinstance(data, dict):
            raise InputError(f"config must be a JSON object, got {type(data).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"unknown hyper-parameter(s) {', '.join(unknown)}; "
                             f"known: {', '.join(sorted(known))}")
        return cls(**data)


_COUNTS = {"epsilon_decay_steps": 0, "buffer_size": 1, "batch_size": 1,
           "updates_per_step": 0, "seed": 0}
"""TabularConfig's int fields and the least value of each."""
_REALS: dict[str, tuple[float | None, float | None, float | None]] = {
    "gamma": (0.0, None, 1.0),
    "learning_rate": (None, 0.0, 1.0),
    "epsilon_start": (0.0, None, 1.0),
    "epsilon_end": (0.0, None, 1.0),
    "initial_q": (None, None, None),
}
"""TabularConfig's float fields: (at least, strictly above, at most); all finite."""


# --------------------------------------------------------------------------------------------
# Atoms, operators and states as JSON strings

_TERM = re.compile(r"^([^(),\s]+)\(([^()\s]*)\)$")


def encode_term(name: str, args: Sequence[str]) -> str:
    """``P(a,b)``; refused when a name would make the text ambiguous."""
    for part in (name, *args):
        if not part or any(c in part for c in "(), \t\n"):
            raise InputError(f"cannot encode the name {part!r} in a learner's state: names "
                             "must be non-empty and without parentheses, commas or spaces")
    return f"{name}({','.join(args)})"


def decode_term(text: Any, what: str) -> tuple[str, tuple[str, ...]]:
    """``("P", ("a", "b"))`` from ``P(a,b)``."""
    match = _TERM.match(text) if isinstance(text, str) else None
    if match is None:
        raise InputError(f"malformed {what} {text!r} in a learner's state; expected P(a,b)")
    args = match.group(2)
    return match.group(1), tuple(args.split(",")) if args else ()


def encode_action(action: GroundAction) -> str:
    return encode_term(action.operator, action.args)


def decode_action(text: Any) -> GroundAction:
    return GroundAction(*decode_term(text, "operator"))


def encode_state(state: State) -> list[str]:
    return sorted(encode_term(a.predicate, a.args) for a in state)


def decode_state(data: Any) -> State:
    if not isinstance(data, list):
        raise InputError(f"a state must be a list of atoms, got {type(data).__name__}")
    return frozenset(Atom(*decode_term(text, "atom")) for text in data)


# --------------------------------------------------------------------------------------------
# Interned states and action sets


class StateIndex:
    """Symbolic states numbered in the order first seen: tables and replay hold the
    numbers, so a state's atoms are stored once however often it recurs."""

    def __init__(self, states: Iterable[State] = ()) -> None:
        self.states: list[State] = []
        self._ids: dict[State, int] = {}
        for state in states:
            self.intern(state)

    def intern(self, state: State) -> int:
        sid = self._ids.get(state)
        if sid is None:
            sid = self._ids[state] = len(self.states)
            self.states.append(state)
        return sid

    def find(self, state: State) -> int | None:
        """The state's number, or None for a state never learned about (not added)."""
        return self._ids.get(state)

    def __len__(self) -> int:
        return len(self.states)


class ActionIndex:
    """Operators numbered in the order first seen: the tables are keyed by the numbers,
    whose hashing is a C call, where a ``GroundAction`` hashes in Python on every
    lookup (a dataclass computes its hash anew each time)."""

    def __init__(self) -> None:
        self.actions: list[GroundAction] = []
        self._ids: dict[GroundAction, int] = {}

    def intern(self, action: GroundAction) -> int:
        aid = self._ids.get(action)
        if aid is None:
            aid = self._ids[action] = len(self.actions)
            self.actions.append(action)
        return aid

    def ids(self, actions: Sequence[GroundAction]) -> list[int]:
        return [self.intern(a) for a in actions]


class ActionSets:
    """The distinct tuples of choosable operators, numbered (with ``actions="all"`` there
    is one, shared by every experience), each also as the tuple of its operators'
    numbers in ``index``."""

    def __init__(self, sets: Iterable[tuple[GroundAction, ...]] = (),
                 index: ActionIndex | None = None) -> None:
        self.index = index if index is not None else ActionIndex()
        self.sets: list[tuple[GroundAction, ...]] = []
        self.ids: list[tuple[int, ...]] = []
        self._ids: dict[tuple[GroundAction, ...], int] = {}
        self._last: tuple[tuple[GroundAction, ...], int] | None = None
        for actions in sets:
            self.intern(actions)

    def intern(self, actions: tuple[GroundAction, ...]) -> int:
        if self._last is not None and self._last[0] is actions:  # the "all" tuple, again
            return self._last[1]
        aid = self._ids.get(actions)
        if aid is None:
            aid = self._ids[actions] = len(self.sets)
            self.sets.append(actions)
            self.ids.append(tuple(self.index.ids(actions)))
        self._last = (actions, aid)
        return aid


# --------------------------------------------------------------------------------------------
# Tables


class QTable:
    """A sparse table ``(z, state id) -> {operator number: value}`` whose missing entries
    read ``initial``; operators are numbered by ``index`` (shared by a learner's
    tables). The ``*_id`` methods take the numbers, for the learners' inner loops; the
    others take operators. Rows are read in the order of the actions asked about, never
    in the dict's order, so behaviour does not depend on the order entries were made."""

    def __init__(self, initial: float, index: ActionIndex | None = None) -> None:
        self.initial = initial
        self.index = index if index is not None else ActionIndex()
        self.rows: dict[tuple[int, int], dict[int, float]] = {}

    def get(self, z: int, sid: int | None, action: GroundAction) -> float:
        return self.get_id(z, sid, self.index.intern(action))

    def values(self, z: int, sid: int | None, actions: Sequence[GroundAction]) -> list[float]:
        return self.values_id(z, sid, self.index.ids(actions))

    def update(self, z: int, sid: int, action: GroundAction, target: float, rate: float) -> None:
        """Move the entry a fraction ``rate`` of the way to ``target``."""
        self.update_id(z, sid, self.index.intern(action), target, rate)

    def get_id(self, z: int, sid: int | None, aid: int) -> float:
        row = self.rows.get((z, sid)) if sid is not None else None
        return self.initial if row is None else row.get(aid, self.initial)

    def values_id(self, z: int, sid: int | None, aids: Sequence[int]) -> list[float]:
        row = self.rows.get((z, sid)) if sid is not None else None
        if row is None:
            return [self.initial] * len(aids)
        initial = self.initial
        return [row.get(a, initial) for a in aids]

    def update_id(self, z: int, sid: int, aid: int, target: float, rate: float) -> None:
        row = self.rows.setdefault((z, sid), {})
        old = row.get(aid, self.initial)
        row[aid] = old + rate * (target - old)

    def entries(self) -> list[tuple[int, int, GroundAction, float]]:
        """``(z, state id, operator, value)`` of every entry, in the order they were made."""
        actions = self.index.actions
        return [(z, sid, actions[a], v) for (z, sid), row in self.rows.items()
                for a, v in row.items()]

    def to_json(self) -> list[list[Any]]:
        """``[z, state id, operator, value]`` entries, sorted: equal tables, equal JSON."""
        entries = [[z, sid, encode_action(a), v] for z, sid, a, v in self.entries()]
        return sorted(entries, key=lambda e: (e[0], e[1], e[2]))

    @classmethod
    def from_json(cls, data: Any, initial: float, n_states: int,
                  index: ActionIndex | None = None) -> QTable:
        table = cls(initial, index)
        if not isinstance(data, list):
            raise InputError(f"a table must be a list of entries, got {type(data).__name__}")
        for entry in data:
            if not (isinstance(entry, list) and len(entry) == 4):
                raise InputError(f"malformed table entry {entry!r}; expected "
                                 "[z, state id, operator, value]")
            z, sid, action, value = entry
            expect_int(z, "table entry: z", minimum=0)
            expect_int(sid, "table entry: state id", minimum=0, maximum=n_states - 1)
            value = expect_float(value, "table entry: value")
            table.rows.setdefault((z, sid), {})[table.index.intern(decode_action(action))] = value
        return table


def argmax(values: Sequence[float]) -> int:
    """The index of the largest value, the first of equal ones (ties go by action order):
    ``max`` keeps the first of equal values and ``index`` finds the first equal to it."""
    return values.index(max(values))


# --------------------------------------------------------------------------------------------
# Replay


class Experience(NamedTuple):
    """A transition as the buffer keeps it: states and action sets by number."""

    z: int
    sid: int
    action: GroundAction
    r: float
    z2: int
    sid2: int
    done: bool
    success: bool
    actions2: int
    """Number of the operators choosable in ``s2`` (``ActionSets``)."""


class ReplayBuffer:
    """The last ``capacity`` experiences; sampled uniformly with replacement."""

    def __init__(self, capacity: int) -> None:
        self.capacity = capacity
        self.items: list[Experience] = []
        self.position = 0
        """Where the next experience goes once the buffer is full (the oldest one)."""

    def add(self, experience: Experience) -> None:
        if len(self.items) < self.capacity:
            self.items.append(experience)
        else:
            self.items[self.position] = experience
            self.position = (self.position + 1) % self.capacity

    def sample(self, rng: random.Random, n: int) -> list[Experience]:
        items = self.items
        return [items[rng.randrange(len(items))] for _ in range(n)]

    def __len__(self) -> int:
        return len(self.items)


# --------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class Progress:
    """What a training callback is told every ``every`` training steps."""

    training_steps: int
    episodes: int
    """Training episodes finished so far."""
    accepted: int
    """Of those, how many satisfied the task."""
    epsilon: float


@dataclass(frozen=True)
class TrainingReport:
    """What one ``train`` call did."""

    steps: int
    episodes: int
    accepted: int
    stopped: bool
    """The callback asked to stop before ``steps`` were taken."""


@dataclass(frozen=True)
class EvaluationResult:
    """Greedy episodes, exploration off; ``steps`` operators executed (not training)."""

    episodes: int
    successes: int
    steps: int
    outcomes: tuple[bool, ...] = ()
    """Each episode's success, in the order of its starts (``seed + i``): two runs from
    the same starts compare episode by episode, also when one ran fewer."""

    @property
    def success_rate(self) -> float:
        return self.successes / self.episodes if self.episodes else 0.0


Callback = Callable[[Progress], bool | None]
"""Called at checkpoints; returning True stops training there."""


@runtime_checkable
class Method(Protocol):
    """What the sweeps need of a baseline (both tabular learners have it)."""

    training_steps: int

    def train(self, env: TaskEnv, steps: int, callback: Callback | None = None,
              every: int = 1000) -> TrainingReport: ...

    def greedy_action(self, z: int, s: State,
                      actions: Sequence[GroundAction]) -> GroundAction: ...

    def evaluate(self, env: TaskEnv, episodes: int, seed: int = 0) -> EvaluationResult: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, data: dict[str, Any]) -> None: ...


# --------------------------------------------------------------------------------------------
# The shared learner


class TabularLearner(ABC):
    """ε-greedy training with replay and greedy evaluation; subclasses give the tables,
    their values and the update of one experience."""

    kind: ClassVar[str]
    table_names: ClassVar[tuple[str, ...]]

    def __init__(self, config: TabularConfig | None = None) -> None:
        if config is None:
            config = TabularConfig()
        if not isinstance(config, TabularConfig):
            raise InputError(f"{type(self).__name__}: config must be a TabularConfig, got "
                             f"{type(config).__name__}")
        self.config = config
        self._fresh()

    def _fresh(self) -> None:
        """Empty tables and buffer, counters at 0, the generator seeded from the config."""
        self.rng = random.Random(self.config.seed)
        self.state_index = StateIndex()
        self.action_index = ActionIndex()
        self.action_sets = ActionSets(index=self.action_index)
        self.buffer = ReplayBuffer(self.config.buffer_size)
        self.tables = {name: QTable(self.config.initial_q, self.action_index)
                       for name in self.table_names}
        self.training_steps = 0
        self.episodes = 0
        self.accepted = 0

    def forget_experiences(self) -> None:
        """Empty the replay buffer, keeping the tables, counters and generator.

        For a new task: every experience holds the old automaton's states, rewards and
        terminal flags, which mean nothing under another automaton, so replaying them
        would train the new task on the old one's targets. The tables carry over (the
        warm start); the buffer is refilled from the new task's own steps."""
        self.buffer = ReplayBuffer(self.config.buffer_size)

    # ---------------------------------------------------------------- what subclasses give

    @abstractmethod
    def values(self, z: int, s: State, actions: Sequence[GroundAction]) -> list[float]:
        """The values the greedy policy maximises, one per action."""

    @abstractmethod
    def learn(self, experience: Experience, env: TaskEnv) -> None:
        """Apply the update rule to one replayed experience."""

    def bind(self, env: TaskEnv) -> None:
        """Prepare for updates from ``env`` (QRM reads its automaton); nothing by default."""
        return None

    # ---------------------------------------------------------------- acting

    def greedy_action(self, z: int, s: State, actions: Sequence[GroundAction]) -> GroundAction:
        """The action of largest value, the first of equal ones in ``actions``' order."""
        if not actions:
            raise InputError("greedy_action: no action to choose from")
        return actions[argmax(self.values(z, s, actions))]

    def explore(self, z: int, s: State, actions: Sequence[GroundAction]) -> GroundAction:
        """ε-greedy: a uniformly random action with probability ε, else the greedy one."""
        if self.rng.random() < self.config.epsilon(self.training_steps):
            return actions[self.rng.randrange(len(actions))]
        return self.greedy_action(z, s, actions)

    # ---------------------------------------------------------------- training

    def remember(self, t: Transition) -> Experience:
        """Put a transition into the replay buffer (states and action sets by number)."""
        experience = Experience(
            t.z, self.state_index.intern(t.s), t.a, t.r, t.z2, self.state_index.intern(t.s2),
            t.done, t.success, self.action_sets.intern(t.next_actions))
        self.buffer.add(experience)
        return experience

    def replay(self, env: TaskEnv) -> None:
        """``updates_per_step`` minibatches from the buffer, each experience updated."""
        for _ in range(self.config.updates_per_step):
            for experience in self.buffer.sample(self.rng, self.config.batch_size):
                self.learn(experience, env)

    def train(self, env: TaskEnv, steps: int, callback: Callback | None = None,
              every: int = 1000) -> TrainingReport:
        """Take ``steps`` more ε-greedy operator steps in ``env``, replaying after each.

        Continues the episode ``env`` is in, if any (module docstring). ``callback``
        receives a :class:`Progress` whenever ``training_steps`` reaches a multiple of
        ``every`` (counted over the learner's whole life, so checkpoints stay on one grid
        across calls); it may evaluate, and returning True stops training there.
        """
        if not isinstance(env, TaskEnv):
            raise InputError(f"train: env must be a TaskEnv, got {type(env).__name__}")
        steps = expect_int(steps, "train: steps", minimum=0)
        every = expect_int(every, "train: every", minimum=1)
        self.bind(env)
        taken = episodes = accepted = 0
        while taken < steps:
            if env.over:
                reset_undecided(env, self.rng.randrange(2**31))
            t = env.step(self.explore(env.z, env.s, env.actions()))
            self.remember(t)
            self.training_steps += 1
            taken += 1
            self.replay(env)
            if t.episode_over:
                self.episodes += 1
                self.accepted += t.accepted
                episodes += 1
                accepted += t.accepted
            if callback is not None and self.training_steps % every == 0:
                progress = Progress(self.training_steps, self.episodes, self.accepted,
                                    self.config.epsilon(self.training_steps))
                if callback(progress) is True:
                    return TrainingReport(taken, episodes, accepted, True)
        return TrainingReport(taken, episodes, accepted, False)

    # ---------------------------------------------------------------- evaluation

    def evaluate(self, env: TaskEnv, episodes: int, seed: int = 0) -> EvaluationResult:
        """The greedy policy on ``episodes`` fresh episodes from starts ``seed + i`` (redrawn
        when the start decides the task, see ``reset_undecided``). Learns nothing and
        draws nothing from the learner's generator; its steps are no training steps."""
        if not isinstance(env, TaskEnv):
            raise InputError(f"evaluate: env must be a TaskEnv, got {type(env).__name__}")
        episodes = expect_int(episodes, "evaluate: episodes", minimum=1)
        seed = expect_int(seed, "evaluate: seed")
        steps = 0
        outcomes = []
        for i in range(episodes):
            reset_undecided(env, seed + i)
            accepted = False
            while not env.over:
                t = env.step(self.greedy_action(env.z, env.s, env.actions()))
                steps += 1
                accepted = t.accepted
            outcomes.append(accepted)
        return EvaluationResult(episodes, sum(outcomes), steps, tuple(outcomes))

    # ---------------------------------------------------------------- state

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly: config, counters, the generator, states,
        buffer and tables, as JSON-able data (atoms and operators as ``P(a,b)`` text).

        The tables are indexed by the automaton's state numbers, so they mean something
        only for the task (automaton) they were trained on; the state does not name it.
        """
        version, internal, gauss = self.rng.getstate()
        return {
            "kind": self.kind,
            "format": STATE_FORMAT,
            "config": asdict(self.config),
            "training_steps": self.training_steps,
            "episodes": self.episodes,
            "accepted": self.accepted,
            "rng": [version, list(internal), gauss],
            "states": [encode_state(s) for s in self.state_index.states],
            "action_sets": [[encode_action(a) for a in actions]
                            for actions in self.action_sets.sets],
            "buffer": {
                "position": self.buffer.position,
                "items": [[e.z, e.sid, encode_action(e.action), e.r, e.z2, e.sid2, e.done,
                           e.success, e.actions2] for e in self.buffer.items],
            },
            "tables": {name: table.to_json() for name, table in self.tables.items()},
        }

    def load_state_dict(self, data: dict[str, Any]) -> None:
        """Restore a :meth:`state_dict` (config included), refusing another learner's."""
        if not isinstance(data, dict):
            raise InputError(f"a learner's state must be a JSON object, got "
                             f"{type(data).__name__}")
        try:
            self._load(data)
        except (KeyError, TypeError, ValueError) as error:
            if isinstance(error, InputError):
                raise
            raise InputError(f"malformed {self.kind} state: {error!r}") from None

    def _load(self, data: dict[str, Any]) -> None:
        if data.get("kind") != self.kind:
            raise InputError(f"this state is of a {data.get('kind')!r} learner, not "
                             f"{self.kind!r}")
        if data.get("format") != STATE_FORMAT:
            raise InputError(f"state format {data.get('format')!r} is not {STATE_FORMAT}")
        self.config = TabularConfig.from_json(data["config"])
        self._fresh()
        self.training_steps = expect_int(data["training_steps"], "state: training_steps", 0)
        self.episodes = expect_int(data["episodes"], "state: episodes", 0)
        self.accepted = expect_int(data["accepted"], "state: accepted", 0)
        version, internal, gauss = data["rng"]
        self.rng.setstate((version, tuple(internal), gauss))
        self.state_index = StateIndex(decode_state(s) for s in data["states"])
        self.action_sets = ActionSets((tuple(decode_action(a) for a in actions)
                                       for actions in data["action_sets"]),
                                      index=self.action_index)
        n_states, n_sets = len(self.state_index), len(self.action_sets.sets)
        for item in data["buffer"]["items"]:
            z, sid, action, r, z2, sid2, done, success, actions2 = item
            if not (0 <= sid < n_states and 0 <= sid2 < n_states and 0 <= actions2 < n_sets):
                raise InputError(f"buffer entry {item!r} refers to an unknown state or "
                                 "action set")
            self.buffer.add(Experience(
                expect_int(z, "buffer entry: z", 0), sid, decode_action(action),
                expect_float(r, "buffer entry: reward"), expect_int(z2, "buffer entry: z2", 0),
                sid2, bool(done), bool(success), actions2))
        self.buffer.position = expect_int(data["buffer"]["position"], "state: buffer position",
                                          0, max(0, self.config.buffer_size - 1))
        tables = data["tables"]
        if set(tables) != set(self.table_names):
            raise InputError(f"state has tables {sorted(tables)}, expected "
                             f"{list(self.table_names)}")
        self.tables = {name: QTable.from_json(tables[name], self.config.initial_q, n_states,
                                              self.action_index)
                       for name in self.table_names}

    @classmethod
    def from_state_dict(cls, data: dict[str, Any]) -> Self:
        """A learner restored from ``data``."""
        learner = cls()
        learner.load_state_dict(data)
        return learner


__all__ = [
    "ActionIndex",
    "ActionSets",
    "Callback",
    "EvaluationResult",
    "Experience",
    "Method",
    "Progress",
    "QTable",
    "ReplayBuffer",
    "StateIndex",
    "TabularConfig",
    "TabularLearner",
    "TrainingReport",
    "argmax",
    "decode_action",
    "decode_state",
    "encode_action",
    "encode_state",
]
