"""The six plugin interfaces and the data that crosses them.

=================  ===========================================================================
kind               what it does
=================  ===========================================================================
parametriser       names a family's parameters, their valid ranges and physical meaning, and
                   turns a :class:`~acg_core.task.Task` into the full set of constants
                   (``physics``) a simulator needs
simulator          builds a ``gymnasium.Env`` for a task's physics on one backend
learner            trains a policy on a task, from scratch or from a prior policy file, within a
                   budget, and says whether and when the threshold was reached
cost               scores a solved attempt; Algorithm 1 picks the minimum
strategy           decides what an iteration attempts and what its attempts mean (a
                   :class:`Decision`); ``algorithm1`` (the paper's, exact) is the default
curriculum         chooses the task of every training episode while one agent trains, and
                   hears each episode's result (``docs/curricula.md``): a method of a study
=================  ===========================================================================

Components are constructed by the plugin manager from the config's options
(``Factory(**options)``) and must be **picklable**: an attempt runs in a worker process, which
receives the learner and an :class:`EnvFactory` (simulator + physics) by pickling. Policies cross
processes as files, never as objects.

The engine imports none of the libraries behind these interfaces (gymnasium, SB3, MuJoCo...).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, runtime_checkable

from acg_core.errors import OptionError
from acg_core.files import FileDigest
from acg_core.task import Task, TaskSpace, format_value
from acg_core.validate import is_finite_number

if TYPE_CHECKING:  # pragma: no cover
    import gymnasium

__all__ = [
    "Attempt",
    "AttemptContext",
    "AttemptOutcome",
    "AttemptSpec",
    "CostFunction",
    "CurriculumSetup",
    "Decision",
    "EnvFactory",
    "Episode",
    "EpisodeCurriculum",
    "Evaluation",
    "Learner",
    "NullContext",
    "Outcome",
    "ParameterSpec",
    "Parametriser",
    "Policy",
    "Simulator",
    "Strategy",
    "ValueFunction",
    "ValueReceiver",
]


# --------------------------------------------------------------------------------------------
# parametriser
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ParameterSpec:
    """A physical parameter a task dimension may vary.

    A task holds every value as a float. An ``int`` parameter's task values are integer-valued
    floats; a ``choice`` parameter's are the *indices* of its :attr:`choices` (``0.0``,
    ``1.0``, ...), so distances and labels stay numeric (the distance between two choices is
    the distance between their indices). :meth:`native` is the value the environment receives.

    :param name: the parameter's name, used as a task dimension and in labels' order.
    :param default: its value when it is not a task dimension (a choice's: its index).
    :param low: smallest valid value (inclusive; a choice's: 0).
    :param high: largest valid value (inclusive; a choice's: the last index).
    :param unit: SI unit, for documentation (``"m"``, ``"kg"``).
    :param doc: one sentence on its physical meaning.
    :param kind: ``"float"`` (default), ``"int"`` or ``"choice"`` (:attr:`KINDS`).
    :param choices: a choice parameter's values (strings or numbers), in index order.
    """

    #: the kinds of value a parameter takes
    KINDS: ClassVar[tuple[str, ...]] = ("float", "int", "choice")

    name: str
    default: float
    low: float
    high: float
    unit: str = ""
    doc: str = ""
    kind: str = "float"
    choices: tuple[str | int | float, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in self.KINDS:
            raise ValueError(f"parameter {self.name!r}: kind must be one of {self.KINDS}")
        if (self.kind == "choice") != bool(self.choices):
            raise ValueError(f"parameter {self.name!r}: choices go with kind 'choice' only")

    @classmethod
    def choice(
        cls,
        name: str,
        choices: Sequence[str | int | float],
        default: str | int | float,
        unit: str = "",
        doc: str = "",
    ) -> ParameterSpec:
        """A choice parameter of ``choices``, ``default`` being one of them."""
        values = tuple(choices)
        spec = cls(name, 0.0, 0.0, float(len(values) - 1), unit, doc, "choice", values)
        return replace(spec, default=spec.index_of(default))

    def check(self, value: float) -> None:
        """Raise :class:`OptionError` when ``value`` is outside ``[low, high]`` or, for an
        ``int`` or a ``choice`` parameter, not an integer."""
        if not is_finite_number(value):
            accepted = (
                self.accepted
                if self.kind != "float"
                else f"a number in [{format_value(self.low)}, {format_value(self.high)}]"
            )
            raise OptionError("not a finite number", key=self.name, value=value, accepted=accepted)
        if self.kind != "float" and float(value) != round(float(value)):
            detail = "must be an integer" if self.kind == "int" else "must be a choice's index"
            raise OptionError(detail, key=self.name, value=value, accepted=self.accepted)
        if not (self.low <= value <= self.high):
            raise OptionError(
                "outside the parameter's valid range",
                key=self.name,
                value=value,
                accepted=self.accepted,
            )

    @property
    def accepted(self) -> str:
        """What :meth:`check` accepts, in words (``0.5 to 1.6 kg``, ``an integer 2 to 9``)."""
        if self.kind == "choice":
            return "an index " + ", ".join(f"{i} ({c!r})" for i, c in enumerate(self.choices))
        unit = f" {self.unit}" if self.unit else ""
        span = f"{format_value(self.low)} to {format_value(self.high)}{unit}"
        return f"an integer {span}" if self.kind == "int" else span

    def native(self, value: float) -> str | int | float:
        """The task value as the environment receives it: a ``float``, an ``int`` for an
        ``int`` parameter, the choice itself (not its index) for a ``choice``."""
        if self.kind == "int":
            return round(value)
        if self.kind == "choice":
            return self.choices[round(value)]
        return float(value)

    def index_of(self, given: Any) -> float:
        """A choice parameter's index of ``given``, one of its :attr:`choices` (a string or a
        number, matched as declared: ``3`` and ``"3"`` are different choices); else an
        :class:`OptionError` listing them."""
        for i, c in enumerate(self.choices):
            if self._names(given, c):
                return float(i)
        raise OptionError(
            "not one of the parameter's choices",
            key=self.name,
            value=given,
            accepted=", ".join(repr(c) for c in self.choices),
        )

    @staticmethod
    def _names(given: Any, choice: str | int | float) -> bool:
        """``given`` names ``choice``: an equal string, or an equal number (``2`` is ``2.0``)."""
        if isinstance(choice, str) or isinstance(given, str):
            return bool(given == choice)
        return is_finite_number(given) and float(given) == float(choice)


class Parametriser(ABC):
    """Defines a task family's parameters and their physical meaning.

    Subclasses implement :meth:`parameters` and :meth:`physics`; :meth:`validate` has a default
    that checks every task value against its :class:`ParameterSpec`.
    """

    @abstractmethod
    def parameters(self) -> Mapping[str, ParameterSpec]:
        """Every parameter a task dimension may vary, by name."""

    def default_dimensions(self) -> tuple[str, ...]:
        """The dimensions a config gets when it names none (the family's usual space)."""
        return tuple(self.parameters())

    def validate(self, task: Task) -> None:
        """Raise :class:`OptionError` naming the first parameter that is unknown or out of
        range."""
        params = self.parameters()
        for name, value in task.items:
            if name not in params:
                raise OptionError(
                    "not a parameter of this family",
                    key=name,
                    value=value,
                    accepted=", ".join(params),
                )
            params[name].check(value)

    @abstractmethod
    def physics(self, task: Task) -> dict[str, Any]:
        """The full, JSON-serialisable set of constants a simulator needs for ``task``: the
        parametriser's options with the task's values put in."""


# --------------------------------------------------------------------------------------------
# simulator
# --------------------------------------------------------------------------------------------
class Simulator(ABC):
    """Builds a ``gymnasium.Env`` on one physics backend.

    ``renders``: the environments it builds with ``render_mode="rgb_array"`` return RGB frames
    from ``render()`` (what ``acg render`` and the HTML report's GIFs need). Optional; a
    simulator that does not declare it is refused by ``acg render`` with exit code 2.

    ``functional``: the environments it builds offer their dynamics as pure functions,
    ``env.unwrapped.functional()`` (:mod:`acg_core.functional`), which a learner may compile
    and batch (``batched-ddpg``'s on-device path). Optional; a learner asks the flag before it
    builds any environment, and the simulator contract checks the promise.
    """

    renders: bool = False
    functional: bool = False

    @abstractmethod
    def make_env(
        self, physics: Mapping[str, Any], *, render_mode: str | None = None
    ) -> gymnasium.Env:
        """A new environment for the constants ``physics`` (from
        :meth:`Parametriser.physics`). Each call returns an independent environment; the caller
        closes it."""

    def default_physics(self) -> Mapping[str, Any] | None:
        """Constants of a representative task, used by ``acg plugins check`` when no config is
        given; ``None`` (the default) when the simulator cannot build one by itself."""
        return None


@dataclass(frozen=True)
class EnvFactory:
    """A picklable recipe for a task's environment: call it to get a new ``gymnasium.Env``.

    This is what a learner receives; it builds as many environments as it needs (training,
    evaluation) and closes them.
    """

    simulator: Simulator
    task: Task
    physics: Mapping[str, Any]
    simulator_name: str = ""

    def __call__(self, render_mode: str | None = None) -> gymnasium.Env:
        """A new environment, wrapped so that a non-finite observation or reward raises
        :class:`~acg_core.outcomes.NonFiniteObservation` naming the simulator and the task."""
        from acg_core.finite_env import FiniteEnv

        env = self.simulator.make_env(self.physics, render_mode=render_mode)
        return FiniteEnv(env, self.name, self.task.label)

    @property
    def name(self) -> str:
        """The simulator's name, for messages."""
        return self.simulator_name or type(self.simulator).__name__

    @property
    def functional(self) -> bool:
        """Its environments offer a functional form (:attr:`Simulator.functional`). A subclass
        whose call builds something else has none unless it says so."""
        plain = type(self).__call__ is EnvFactory.__call__
        return plain and bool(self.simulator.functional)


# --------------------------------------------------------------------------------------------
# attempts
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AttemptSpec:
    """What one attempt is asked to do (the learner's input).

    :param task: the task to learn.
    :param budget: the most training timesteps the attempt may use (B).
    :param seed: the attempt's seed, derived from (run seed, iteration, task); the
        learner seeds every random source from it.
    :param threshold: the evaluation return at which the task counts as solved.
    :param policy_path: where to save the final policy; the learner may add its suffix and
        returns the path it wrote in :attr:`AttemptOutcome.policy`.
    :param prior_policy: the policy file to start from (the prior π), or ``None`` to learn from
        scratch.
    :param prior_task: the task the prior policy was trained on, or ``None``.
    :param log_dir: a directory of this attempt's own, inside the run directory and not yet
        created, where the learner may write training logs (TensorBoard); ``None``: no logs.
    :param eval_env: evaluate on environments from this factory instead of ``make_env`` (the
        training environment's): an episode-level curriculum trains on an environment that
        switches tasks and is evaluated on the target. Only given to a learner whose
        :attr:`Learner.separate_evaluation` is true.
    :param checkpoint_every: ``> 0``: also save the policy every this many training
        timesteps, as checkpoints (:attr:`Learner.checkpoints`); ``0`` (the default): no
        checkpoints. Only given to a learner that declares :attr:`Learner.checkpoints`; one
        that does not ignores it.
    """

    task: Task
    budget: int
    seed: int
    threshold: float
    policy_path: str
    prior_policy: str | None = None
    prior_task: Task | None = None
    log_dir: str | None = None
    eval_env: EnvFactory | None = None
    checkpoint_every: int = 0


@dataclass(frozen=True)
class AttemptOutcome:
    """What a learner reports back.

    :param solved: the evaluation return reached the threshold within the budget.
    :param timesteps: training timesteps used: at the evaluation that solved the task, else all
        that were spent (never more than the budget). Evaluation steps are not counted here.
    :param curve: the learning curve, ``(training timesteps, mean evaluation return)`` per
        evaluation, in order.
    :param policy: the policy file written, or ``None``.
    :param eval_timesteps: environment steps spent on evaluation (reported, not counted).
    :param info: anything else worth keeping (JSON-serialisable). Under ``"checkpoints"``,
        a learner that was asked for them (:attr:`AttemptSpec.checkpoint_every`) lists its
        checkpoints, ``[[timesteps, path], ...]`` (:attr:`Learner.checkpoints`), and only then.
    :param files: other files the policy needs later (a replay buffer, the checkpoints), as
        written. Every file named here or in ``policy`` must lie inside the run directory; the
        engine records each one's SHA-256 and checks it before a later attempt starts from this
        policy.

    The engine checks every field (``acg_core.outcomes.check_outcome``); a violation is the
    attempt's error.
    """

    solved: bool
    timesteps: int
    curve: tuple[tuple[int, float], ...] = ()
    policy: str | None = None
    eval_timesteps: int = 0
    info: Mapping[str, Any] = field(default_factory=dict)
    files: tuple[str, ...] = ()


@dataclass(frozen=True)
class Attempt:
    """One finished training run as the engine and the store see it.

    The fields of :class:`AttemptSpec` and :class:`AttemptOutcome`, plus where it belongs
    (``method``, ``iteration``), its wall time and, when the learner raised, the error.
    ``policy`` and ``prior_policy`` are relative to the run directory; ``files`` holds the
    SHA-256 of the policy file and of every other file the learner named.
    """

    method: str
    iteration: int
    task: Task
    prior: Task | None
    budget: int
    seed: int
    solved: bool
    timesteps: int
    curve: tuple[tuple[int, float], ...] = ()
    policy: str | None = None
    prior_policy: str | None = None
    eval_timesteps: int = 0
    wall_seconds: float = 0.0
    error: str | None = None
    cancelled: bool = False
    info: Mapping[str, Any] = field(default_factory=dict)
    files: tuple[FileDigest, ...] = ()

    @property
    def label(self) -> str:
        return self.task.label

    @property
    def difficult(self) -> bool:
        """Attempted and not solved within the budget (black in the paper's figures)."""
        return not self.solved and self.error is None and not self.cancelled

    def with_(self, **changes: Any) -> Attempt:
        return replace(self, **changes)


@runtime_checkable
class AttemptContext(Protocol):
    """The learner's line back to the engine while an attempt runs."""

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        """Say how many training timesteps are done (and, after an evaluation, its mean
        return). Cheap; call it as often as convenient."""

    def cancelled(self) -> bool:
        """True when the engine no longer needs this attempt (the target was solved in
        parallel): stop training soon and return whatever outcome you have."""


class NullContext:
    """An :class:`AttemptContext` that records reports and is never cancelled."""

    def __init__(self) -> None:
        self.reports: list[tuple[int, float | None]] = []

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        self.reports.append((int(timesteps), mean_return))

    def cancelled(self) -> bool:
        return False


@runtime_checkable
class Policy(Protocol):
    """A stored policy ready to act (what :meth:`Learner.policy` returns)."""

    def act(self, observation: Any) -> Any:
        """The policy's deterministic action for ``observation``, in the environment's action
        space."""


@dataclass(frozen=True)
class Evaluation:
    """What :meth:`Learner.evaluate` reports: a policy's return on a task with no training.

    :param mean_return: the mean evaluation return.
    :param eval_timesteps: environment steps the evaluation took (> 0; reported apart from
        training timesteps).
    :param episodes: evaluation episodes run.
    :param info: anything else worth keeping (JSON-serialisable).
    """

    mean_return: float
    eval_timesteps: int
    episodes: int = 1
    info: Mapping[str, Any] = field(default_factory=dict)


# --------------------------------------------------------------------------------------------
# learner
# --------------------------------------------------------------------------------------------
class Learner(ABC):
    """Trains a policy on a task within a budget.

    Contract (checked by :func:`acg_core.testing.check_learner`):

    * never trains more than ``spec.budget`` timesteps;
    * from ``spec.prior_policy`` when given (transfer), else from scratch;
    * evaluates as it goes and stops as soon as the threshold is reached;
    * saves the final policy to a file and returns its path;
    * seeds every random source from ``spec.seed``, so the same spec gives the same outcome;
    * calls ``context.report`` with its progress and returns early when
      ``context.cancelled()``.

    Optional, for episode-level curricula (``docs/curricula.md``): a learner whose
    :attr:`separate_evaluation` is true trains on ``make_env`` and evaluates on
    ``spec.eval_env`` when it is given; and, after building its model, hands a value function to
    a training environment that is a :class:`ValueReceiver` (``accepts_values``).

    Optionally it also trains several attempts as one computation (:meth:`learn_batch`), and
    saves checkpoints of its policy over training (:attr:`checkpoints`).
    """

    #: Whether this learner honours :attr:`AttemptSpec.eval_env` (trains on ``make_env``,
    #: evaluates on ``spec.eval_env``). Curriculum methods refuse a learner without it.
    separate_evaluation: bool = False

    #: Whether this learner saves checkpoints when :attr:`AttemptSpec.checkpoint_every` is
    #: ``k > 0`` (the held-out test set's curve over training): its policy at the first training
    #: step at or past each multiple of ``k`` (at most one per multiple, never at timestep 0, none
    #: after the attempt ends), each a file next to ``spec.policy_path`` named
    #: ``<policy_path>.ckpt-<timesteps><the policy's suffix>``, loadable as ``spec.prior_policy``
    #: exactly like the final policy; listed in ``outcome.files`` and as
    #: ``outcome.info["checkpoints"] = [[timesteps, path], ...]`` (increasing,
    #: ``0 < timesteps <= outcome.timesteps``). Checked by
    #: :func:`acg_core.testing.learner_checks.check_learner_checkpoints`. A learner without it
    #: ignores ``checkpoint_every``; the engine refuses to ask it.
    checkpoints: bool = False

    @abstractmethod
    def learn(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        """Run one attempt and return its outcome."""

    def check_spaces(self, observation_space: Any, action_space: Any, task: str) -> None:
        """Optional: refuse a task whose environment the learner cannot train on (an action
        space its algorithm cannot act in), before any training. Called by ``acg config check``
        and before ``acg plan/baseline/study/train`` run, with the spaces of the initial and the
        target task (``task`` is its label).

        :raises OptionError: with ``key = "name"`` (the config adds ``learner.``), naming the
            space and what is accepted. The default accepts every space."""
        return None

    def check_libraries(self, *, transfers: bool) -> None:
        """Optional: refuse, before anything runs, options the installed libraries cannot
        serve. ``transfers``: the command will start attempts from a prior (Algorithm 1, the
        direct baseline, a study of either, ``acg train``); ``acg config check`` asks with
        ``True``, ``acg baseline scratch`` and the curriculum methods with ``False``.

        :raises OptionError: naming the option (the config adds ``learner.``), the version
            needed and what is accepted. The default accepts everything."""
        return None

    @property
    def evaluates(self) -> bool:
        """Whether this learner offers :meth:`evaluate` (default: it overrides it). The engine
        screens an iteration's candidates only with a learner that does."""
        return type(self).evaluate is not Learner.evaluate

    def evaluate(self, spec: AttemptSpec, make_env: EnvFactory) -> Evaluation:
        """Optional: the return of ``spec.prior_policy`` (``None``: an untrained policy) on
        ``spec.task`` with no training, for zero-shot screening (``docs/algorithm.md``).

        Deterministic for ``spec.seed`` (the attempt's seed). If the learner's attempt on the
        same spec evaluates its prior at timestep 0, this must be *that* evaluation (same seed,
        same episodes), so that what screening shows is what the attempt starts from. Writes no
        file and ignores ``spec.budget`` and ``spec.policy_path``. The default raises
        :class:`NotImplementedError`: the capability is not offered."""
        raise NotImplementedError(f"{type(self).__name__} does not offer evaluate()")

    @property
    def acts(self) -> bool:
        """Whether this learner offers :meth:`policy` (default: it overrides it). ``acg render``
        and the HTML report's GIFs need a learner that does."""
        return type(self).policy is not Learner.policy

    def policy(self, spec: AttemptSpec, make_env: EnvFactory) -> Policy:
        """Optional: ``spec.prior_policy`` (a stored policy file, already checked against its
        SHA-256) loaded to act on ``spec.task``, for watching it (``acg render``).

        Loaded the way :meth:`evaluate` and a transfer load a prior (the same function), with
        ``spec.seed`` for any random state; ``spec.budget`` and ``spec.policy_path`` are
        ignored and nothing is written. The default raises :class:`NotImplementedError`: the
        capability is not offered."""
        raise NotImplementedError(f"{type(self).__name__} does not offer policy()")

    # -- optional: several attempts as one computation ---------------------------------------
    #: the most attempts one :meth:`learn_batch` call takes (``0``: any number); executors
    #: split an iteration's jobs into batches of at most this many (``0``: an equal share for
    #: each worker)
    batch_size: int = 0

    @property
    def batches(self) -> bool:
        """Whether this learner offers :meth:`learn_batch` (default: it overrides it).
        Executors group an iteration's attempts for a learner that does, and run one attempt at
        a time otherwise."""
        return type(self).learn_batch is not Learner.learn_batch

    def learn_batch(
        self,
        specs: Sequence[AttemptSpec],
        make_envs: Sequence[EnvFactory],
        contexts: Sequence[AttemptContext],
    ) -> Iterator[tuple[int, AttemptOutcome]]:
        """Optional: run several attempts together (one vectorised program, say) and yield
        ``(index, outcome)`` for each as soon as it finishes, in any order, each index once.

        Member ``i`` is ``(specs[i], make_envs[i], contexts[i])``, and the contract of
        :meth:`learn` holds for each member on its own (checked by
        :func:`acg_core.testing.check_learner_batches`):

        * its outcome depends only on its spec: alone or inside any batch, the same curve;
        * its budget is its own, exact; a member that solves, or whose context is cancelled,
          stops counting timesteps (masked) while the others go on;
        * it reports progress through its own context.

        Yielding as members finish lets the engine commit each one at once (a batch interrupted
        mid-way keeps its finished members) and stop the others (``contexts[j].cancelled()``).
        The default raises :class:`NotImplementedError`: the capability is not offered."""
        raise NotImplementedError(f"{type(self).__name__} does not offer learn_batch()")


#: A learner's value estimates: a batch of observations (an array, first axis the batch) → one
#: value per observation (what the agent expects to collect from there on).
ValueFunction = Callable[[Any], Sequence[float]]


@runtime_checkable
class ValueReceiver(Protocol):
    """A training environment that wants the learner's value estimates (a curriculum such as
    prioritised level replay scores tasks with them). A learner that can estimate values calls
    :meth:`accept_values` once, after building its model and before training."""

    accepts_values: bool

    def accept_values(self, values: ValueFunction) -> None:
        """Use ``values`` from now on (it reads the learner's current networks)."""


# --------------------------------------------------------------------------------------------
# curriculum
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CurriculumSetup:
    """What a curriculum is started with, in the process that trains.

    :param space: the run's task space.
    :param tasks: the grid's tasks, in the space's order (empty for a box without a grid).
    :param threshold: the evaluation return at which a task counts as solved (the learner's
        solve rule, as :attr:`AttemptSpec.threshold`).
    :param seed: seeds every random choice the curriculum makes (from the run seed).
    :param observation_space: the environments' observation space (all tasks share it).
    :param action_space: their action space.
    :param box: the space when it is a box (``[space] kind = "box"``), else ``None``: a
        :attr:`EpisodeCurriculum.continuous` curriculum samples any point of it. It has
        ``names``, ``low`` and ``high`` (tuples in dimension order), ``initial``, ``target``,
        ``contains(task)``, ``sample(rng, n)``, ``point(values)`` (the task at ``values``,
        rounded and clipped into the box: what ``sample()`` returns), ``distance(a, b)`` and
        ``grid`` (its grid's tasks, or ``None``).
    """

    space: TaskSpace
    tasks: tuple[Task, ...]
    threshold: float
    seed: int
    observation_space: Any = None
    action_space: Any = None
    box: TaskSpace | None = None


@dataclass(frozen=True)
class Episode:
    """One finished training episode, as a curriculum hears it.

    :param task: the task it ran on (the curriculum's choice).
    :param episode_return: the sum of its rewards.
    :param length: its environment steps.
    :param initial_observation: the observation its reset returned (for a value estimate of
        where it started: SPDL's ``performance = "values"``).
    """

    task: Task
    episode_return: float
    length: int
    initial_observation: Any = None


class EpisodeCurriculum(ABC):
    """Chooses the task of every training episode while one agent trains (domain
    randomisation, a sequence, prioritised level replay, learning progress...).

    A curriculum is constructed from its options in the main process (validate them there:
    :class:`~acg_core.errors.OptionError` becomes exit 2) and pickled to the worker that trains,
    where :meth:`start` is called once, then :meth:`sample` at every episode's start and
    :meth:`update` at its end (and :meth:`step` after every step when :attr:`step_updates`).

    ``step_updates``: wants :meth:`step`. ``needs_values``: needs the learner's value
    estimates (:meth:`use_values` is called before the first episode, or the attempt fails
    naming the learner). ``label``: how reports name it (default: the method's name).
    ``continuous``: on a box (``[space] kind = "box"``, :attr:`CurriculumSetup.box`) it
    samples any point of the box; otherwise (the default) it chooses among the grid's tasks, and
    a box without a grid is refused before training (exit 2, naming ``space``).
    """

    step_updates: bool = False
    needs_values: bool = False
    label: str = ""
    continuous: bool = False

    def check(self, space: TaskSpace) -> None:
        """Optional: raise :class:`~acg_core.errors.OptionError` when the options do not fit
        ``space`` (a task label that is not in it); called in the main process before any
        training, so the mistake is exit 2."""
        return None

    @abstractmethod
    def start(self, setup: CurriculumSetup) -> None:
        """Prepare to choose among ``setup.tasks`` (seed every random source from
        ``setup.seed``)."""

    @abstractmethod
    def sample(self) -> Task:
        """The task of the next training episode: one of ``setup.tasks``, or, for a
        :attr:`continuous` curriculum on a box, any task inside ``setup.box`` (make it with
        ``setup.box.point(values)``)."""

    @abstractmethod
    def update(self, episode: Episode) -> None:
        """Hear the result of a finished training episode."""

    def step(self, task: Task, observation: Any, reward: float, done: bool) -> None:
        """One training step's result (called only when :attr:`step_updates`)."""
        return None

    def use_values(self, values: ValueFunction) -> None:
        """The learner's value estimates (called only when :attr:`needs_values`, which a
        curriculum that sets it must implement)."""
        raise NotImplementedError(f"{type(self).__name__} sets needs_values without use_values")

    def summary(self) -> Mapping[str, Any]:
        """What is worth keeping about where the curriculum got to (JSON-serialisable), e.g.
        the stage a sequence reached; recorded with the attempt."""
        return {}


# --------------------------------------------------------------------------------------------
# cost
# --------------------------------------------------------------------------------------------
class CostFunction(ABC):
    """Scores a solved attempt; among an iteration's solved tasks the minimum cost is chosen
    (ties go to the task that comes first in the space's order)."""

    @abstractmethod
    def cost(self, attempt: Attempt, task: Task, target: Task, space: TaskSpace) -> float:
        """The cost of choosing ``task`` (solved by ``attempt``) as the next prior."""

    def lower_bound(self, task: Task, target: Task, space: TaskSpace, budget: int) -> float | None:
        """The least cost any attempt solving ``task`` within ``budget`` could have, or
        ``None`` (unknown: the task is never skipped). Optional: a cost function that gives
        one lets the engine skip candidates that cannot be chosen (``docs/algorithm.md``,
        "Exact skipping"); it must never exceed :meth:`cost` of such an attempt."""
        return None


# --------------------------------------------------------------------------------------------
# strategy
# --------------------------------------------------------------------------------------------
class Outcome(StrEnum):
    """How an iteration ends."""

    COMPLETE = "complete"  # the target was solved: the curriculum is complete
    CHOSEN = "chosen"  # a task was chosen; the next iteration starts from its policy
    GROW = "grow"  # nothing solved: retry the same candidates with a larger budget
    STUCK = "stuck"  # nothing solved and the budget may not grow: the run ends
    FAILED = "failed"  # an attempt raised: the run ends


@dataclass(frozen=True)
class Decision:
    """What Algorithm 1 concludes from one iteration.

    :param outcome: how the iteration ends.
    :param chosen: the chosen task (``COMPLETE``: the target; ``None`` otherwise).
    :param costs: the cost of every solved task (``CHOSEN`` only).
    :param solved: the tasks solved in this iteration, in attempt order.
    :param difficult: the tasks attempted and not solved within the budget, in attempt order.
    :param pruned: the candidates no longer between the chosen task and the target.
    :param candidates: the next iteration's candidates (the same ones for ``GROW``).
    :param budget: the next iteration's budget.
    :param discarded: attempts that ran beside a solved target (``COMPLETE``): not part of the
        algorithm's trace.
    :param failure: the first attempt that raised (``FAILED``).
    """

    outcome: Outcome
    budget: int
    chosen: Task | None = None
    costs: Mapping[Task, float] = field(default_factory=dict)
    solved: tuple[Task, ...] = ()
    difficult: tuple[Task, ...] = ()
    pruned: tuple[Task, ...] = ()
    candidates: tuple[Task, ...] = ()
    discarded: tuple[Attempt, ...] = ()
    failure: Attempt | None = None

    @property
    def ends_run(self) -> bool:
        return self.outcome not in (Outcome.CHOSEN, Outcome.GROW)

    def cost_of(self, task: Task) -> float | None:
        return self.costs.get(task)


class Strategy(ABC):
    """Decides, from an iteration's attempts, what to attempt next and which task to transfer
    from.

    ``exact``: the strategy finds Algorithm 1's curriculum. ``skippable``: its decision is "the
    solved task of minimum cost; prune what is not between it and the target", so the engine's
    exact skipping (``[search] exact_skip``) leaves its result unchanged. ``gives_up``: what a
    strategy that is not exact gives up, one sentence for the docs and ``acg plugins list``.
    """

    exact: bool = False
    skippable: bool = False
    gives_up: str = ""

    @abstractmethod
    def select(self, remaining: Sequence[Task], prior: Task, space: TaskSpace) -> list[Task]:
        """The tasks to attempt in this iteration, from ``remaining`` (the candidates), in the
        order they are attempted. The target, when it remains, must come first: if it is
        solved the curriculum is complete and the other attempts are dropped."""

    @abstractmethod
    def decide(
        self,
        attempts: Sequence[Attempt],
        remaining: Sequence[Task],
        space: TaskSpace,
        cost: CostFunction,
        budget: int,
        *,
        growth: float = 1.0,
        max_budget: int | None = None,
    ) -> Decision:
        """What the iteration's ``attempts`` (in :meth:`select`'s order, the skipped ones left
        out) mean: complete, a chosen task with the candidates that remain, a larger budget,
        stuck or failed (:class:`Decision`)."""


def curve_from(pairs: Sequence[Sequence[float]]) -> tuple[tuple[int, float], ...]:
    """Normalise a learning curve to a tuple of ``(int timesteps, float return)``."""
    return tuple((int(t), float(r)) for t, r in pairs)
