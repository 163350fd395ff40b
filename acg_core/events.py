"""Events the engine and the study emit while they run.

The run store, the live views and the plain logs are all listeners: callables that receive each
event in order, synchronously, on the engine's thread. A listener must not raise.

Each event owns what is said about it: :meth:`Event.describe` is its one plain-log line (without
the time stamp and kind), :meth:`Event.persist` what the run store keeps of it. Listeners do not
dispatch on the event's class for either.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

from acg_core.decision import Bounds
from acg_core.formatting import format_steps
from acg_core.interfaces import Attempt
from acg_core.results.screening import Screening
from acg_core.task import Task, TaskSpace

if TYPE_CHECKING:  # pragma: no cover
    from acg_core.results import MethodResult

__all__ = [
    "AttemptFinished",
    "AttemptProgressed",
    "AttemptStarted",
    "AttemptsDiscarded",
    "Event",
    "EventSink",
    "HeldOutEvaluated",
    "IterationFinished",
    "IterationStarted",
    "Listener",
    "MethodFinished",
    "MethodStarted",
    "PriorScreened",
    "RunFinished",
    "RunStarted",
    "ScreeningUnavailable",
    "SkipOutlook",
    "StudyFinished",
    "StudyStarted",
    "TaskChosen",
    "TaskScreened",
    "TasksPruned",
    "TasksSkipped",
]


class EventSink(Protocol):
    """What :meth:`Event.persist` writes to (the run store)."""

    def record(self, attempt: Attempt, *, speculative: bool = False) -> None: ...
    def record_screening(self, screening: Screening) -> None: ...
    def log(self, method: str, kind: str, data: dict[str, Any]) -> None: ...
    def finish(self, method: str, result: MethodResult) -> None: ...


def _prior(task: Task | None) -> str:
    return task.label if task is not None else "scratch"


def _labels(tasks: tuple[Task, ...]) -> str:
    return ",".join(t.label for t in tasks) or "-"


def _params(tasks: tuple[Task, ...]) -> list[dict[str, float]]:
    return [dict(t.params) for t in tasks]


@dataclass(frozen=True)
class Event:
    """Base class; ``kind`` is the event's name in the plain log and the store."""

    kind: str = field(init=False, default="event")
    #: the plain log names the method on this event's line (a run's first and last)
    names_method: ClassVar[bool] = False
    #: the plain log leaves this event out (progress ticks)
    quiet: ClassVar[bool] = False

    def describe(self) -> str:
        """The event's plain-log line, after the time stamp and the kind."""
        return repr(self)  # pragma: no cover - every event says more

    def data(self) -> dict[str, Any] | None:
        """What the store's event log keeps of it (``None``: nothing)."""
        return None

    def persist(self, sink: EventSink) -> None:
        """Write what the store keeps of this event."""
        data = self.data()
        if data is not None:
            sink.log(getattr(self, "method", ""), self.kind, data)


# -- a run -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunStarted(Event):
    method: str
    space: TaskSpace
    seed: int
    budget: int
    workers: int
    kind: str = field(init=False, default="run started")
    names_method: ClassVar[bool] = True

    def describe(self) -> str:
        return (
            f"tasks={len(self.space)} seed={self.seed} budget={self.budget} workers={self.workers}"
        )

    def data(self) -> dict[str, Any]:
        return {"seed": self.seed, "budget": self.budget, "workers": self.workers}


@dataclass(frozen=True)
class IterationStarted(Event):
    method: str
    iteration: int
    prior: Task | None
    candidates: tuple[Task, ...]
    budget: int
    kind: str = field(init=False, default="iteration started")

    def describe(self) -> str:
        return (
            f"iteration={self.iteration} prior={_prior(self.prior)} budget={self.budget} "
            f"candidates={len(self.candidates)}"
        )

    def data(self) -> dict[str, Any]:
        return {
            "iteration": self.iteration,
            "budget": self.budget,
            "prior": dict(self.prior.params) if self.prior else None,
            "candidates": _params(self.candidates),
        }


@dataclass(frozen=True)
class AttemptStarted(Event):
    method: str
    iteration: int
    task: Task
    prior: Task | None
    budget: int
    seed: int
    kind: str = field(init=False, default="attempt started")

    def describe(self) -> str:
        return (
            f"iteration={self.iteration} task={self.task.label} prior={_prior(self.prior)} "
            f"budget={self.budget} seed={self.seed}"
        )


@dataclass(frozen=True)
class AttemptProgressed(Event):
    """A running attempt reported its progress: ``timesteps`` of its ``budget`` trained and,
    when it just evaluated, the ``mean_return`` it measured. The executors build it through
    :meth:`AttemptJob.progressed <acg_core.execution.job.AttemptJob.progressed>`, one place."""

    method: str
    iteration: int
    task: Task
    timesteps: int
    budget: int
    mean_return: float | None = None
    kind: str = field(init=False, default="attempt progressed")
    quiet: ClassVar[bool] = True

    def describe(self) -> str:
        return f"iteration={self.iteration} task={self.task.label} timesteps={self.timesteps}"


@dataclass(frozen=True)
class AttemptFinished(Event):
    """An attempt ended. ``reused``: it was taken from the store, not trained; ``copied``: it
    is another method's identical attempt (same task, prior policy, budget and seed), taken
    under this method, so the store commits it as this method's own."""

    attempt: Attempt
    reused: bool = False
    speculative: bool = False
    copied: bool = False
    kind: str = field(init=False, default="attempt finished")

    @property
    def method(self) -> str:
        return self.attempt.method

    def describe(self) -> str:
        a = self.attempt
        state = (
            "error"
            if a.error
            else "solved"
            if a.solved
            else "cancelled"
            if a.cancelled
            else "difficult"
        )
        last = f"return={a.curve[-1][1]:.6g} " if a.curve else ""  # its last evaluation's
        return (
            f"iteration={a.iteration} task={a.label} {state} timesteps={a.timesteps} {last}"
            f"wall={a.wall_seconds:.2f}s" + (" reused" if self.reused else "")
        )

    def persist(self, sink: EventSink) -> None:
        if self.copied or not self.reused:
            sink.record(self.attempt, speculative=self.speculative)


@dataclass(frozen=True)
class AttemptsDiscarded(Event):
    """Attempts that ran in parallel with a target that turned out solved: not part of the
    algorithm's trace (their timesteps are reported as speculative)."""

    method: str
    iteration: int
    attempts: tuple[Attempt, ...]
    kind: str = field(init=False, default="attempts discarded")

    def describe(self) -> str:
        return f"iteration={self.iteration} discarded={','.join(a.label for a in self.attempts)}"

    def persist(self, sink: EventSink) -> None:
        for attempt in self.attempts:
            sink.record(attempt, speculative=True)


@dataclass(frozen=True)
class TaskScreened(Event):
    """The prior was evaluated on one candidate before the iteration trains (zero-shot
    screening); ``reused``: taken from the store. The store commits it as it finishes, so a
    resumed run does not evaluate it again."""

    screening: Screening
    reused: bool = False
    kind: str = field(init=False, default="task screened")
    quiet: ClassVar[bool] = True

    @property
    def method(self) -> str:
        return self.screening.method

    def describe(self) -> str:
        s = self.screening
        return f"iteration={s.iteration} task={s.label} return={s.mean_return:.6g}"

    def persist(self, sink: EventSink) -> None:
        if not self.reused and self.screening.error is None:
            sink.record_screening(self.screening)


@dataclass(frozen=True)
class PriorScreened(Event):
    """The prior's zero-shot returns on an iteration's candidates, all of them (the plain
    log's one line about screening)."""

    method: str
    iteration: int
    prior: Task
    screenings: tuple[Screening, ...]
    reused: int
    wall_seconds: float
    kind: str = field(init=False, default="prior screened")

    def describe(self) -> str:
        ok = [s for s in self.screenings if s.error is None]
        failed = [s.label for s in self.screenings if s.error is not None]
        best = max(ok, key=lambda s: s.mean_return, default=None)
        steps = sum(s.eval_timesteps for s in ok)
        return (
            f"iteration={self.iteration} prior={self.prior.label} tasks={len(ok)} "
            f"reused={self.reused} "
            f"at_threshold={_labels(tuple(s.task for s in ok if s.reaches_threshold))} "
            + (f"best={best.label}:{best.mean_return:.6g} " if best else "")
            + f"eval_timesteps={format_steps(steps)} wall={self.wall_seconds:.2f}s"
            + (f" failed={','.join(failed)}" if failed else "")
        )

    def data(self) -> dict[str, Any]:
        return {
            "iteration": self.iteration,
            "tasks": len(self.screenings),
            "reused": self.reused,
            "wall_seconds": round(self.wall_seconds, 3),
            "errors": {s.label: s.error for s in self.screenings if s.error is not None},
        }


@dataclass(frozen=True)
class ScreeningUnavailable(Event):
    """``[search] screen = true`` with a learner that does not offer ``evaluate()``: the run
    goes on without screening."""

    method: str
    learner: str
    kind: str = field(init=False, default="screening off")

    def describe(self) -> str:
        return (
            f"learner {self.learner} does not offer evaluate(); iterations are not screened "
            "(docs/plugins.md, learner capabilities)"
        )

    def data(self) -> dict[str, Any]:
        return {"learner": self.learner}


@dataclass(frozen=True)
class TasksSkipped(Event):
    """Candidates of an iteration that were not attempted (or were stopped) because a task
    before them in the attempt order was solved at a cost below their lower bound."""

    method: str
    iteration: int
    tasks: tuple[Task, ...]
    kind: str = field(init=False, default="tasks skipped")

    def describe(self) -> str:
        return f"iteration={self.iteration} skipped={_labels(self.tasks)}"

    def data(self) -> dict[str, Any]:
        return {"iteration": self.iteration, "tasks": _params(self.tasks)}


@dataclass(frozen=True)
class SkipOutlook(Event):
    """What exact skipping knows of an iteration while it runs: its ``bounds`` (the attempt
    order and each candidate's lower bound) and the ``costs`` of the solved attempts finished so
    far. Sent when the iteration's attempts start and after each one finishes, so that a
    listener sees which candidates are already ruled out (``bounds.skipped_set(costs)``, the
    engine's own rule) before :class:`TasksSkipped` names them at the iteration's end; the live
    view counts only the attempts that can still run in its ETA. Not stored."""

    method: str
    iteration: int
    bounds: Bounds
    costs: tuple[tuple[Task, float], ...] = ()
    kind: str = field(init=False, default="skip outlook")
    quiet: ClassVar[bool] = True

    @cached_property
    def ruled_out(self) -> tuple[Task, ...]:
        """The candidates that will not be attempted (or are being stopped), in attempt order."""
        return self.bounds.skipped_set(dict(self.costs))

    def describe(self) -> str:
        return f"iteration={self.iteration} ruled_out={_labels(self.ruled_out)}"


@dataclass(frozen=True)
class TaskChosen(Event):
    """The task whose policy becomes the prior; ``cost`` is ``None`` when it is the target
    (solved: the curriculum is complete, no cost was compared)."""

    method: str
    iteration: int
    task: Task
    cost: float | None
    kind: str = field(init=False, default="task chosen")

    def describe(self) -> str:
        cost = "- (the target)" if self.cost is None else f"{self.cost:.4g}"
        return f"iteration={self.iteration} chosen={self.task.label} cost={cost}"

    def data(self) -> dict[str, Any]:
        return {"iteration": self.iteration, "task": dict(self.task.params), "cost": self.cost}


@dataclass(frozen=True)
class TasksPruned(Event):
    method: str
    iteration: int
    solved: tuple[Task, ...]
    not_between: tuple[Task, ...]
    kind: str = field(init=False, default="tasks pruned")

    def describe(self) -> str:
        return (
            f"iteration={self.iteration} removed_solved={_labels(self.solved)} "
            f"pruned={_labels(self.not_between)}"
        )

    def data(self) -> dict[str, Any]:
        return {
            "iteration": self.iteration,
            "solved": _params(self.solved),
            "not_between": _params(self.not_between),
        }


@dataclass(frozen=True)
class IterationFinished(Event):
    method: str
    iteration: int
    solved: tuple[Task, ...]
    difficult: tuple[Task, ...]
    kind: str = field(init=False, default="iteration finished")

    def describe(self) -> str:
        return (
            f"iteration={self.iteration} solved={len(self.solved)} "
            f"difficult={_labels(self.difficult)}"
        )

    def data(self) -> dict[str, Any]:
        return {
            "iteration": self.iteration,
            "solved": _params(self.solved),
            "difficult": _params(self.difficult),
        }


@dataclass(frozen=True)
class RunFinished(Event):
    method: str
    status: str
    result: MethodResult
    kind: str = field(init=False, default="run finished")
    names_method: ClassVar[bool] = True

    def describe(self) -> str:
        totals = self.result.totals.to_json()
        return f"status={self.status} " + " ".join(f"{k}={v}" for k, v in totals.items())

    def persist(self, sink: EventSink) -> None:
        sink.finish(self.method, self.result)


@dataclass(frozen=True)
class HeldOutEvaluated(Event):
    """A method's policies were evaluated on the held-out test set (docs/evaluation.md):
    ``policies`` of its training on ``tasks`` test tasks, ``ran`` evaluations now, ``stored``
    already in the store, ``failed`` whose learner raised; ``mastered`` the test tasks its last
    policy masters (``None``: none of its evaluations is stored). A study event too: its line
    names the run seed and the method itself (the method's run has finished)."""

    seed: int
    method: str
    policies: int
    tasks: int
    ran: int
    stored: int
    failed: int
    mastered: int | None
    seconds: float
    kind: str = field(init=False, default="held-out evaluated")

    def describe(self) -> str:
        final = "-" if self.mastered is None else f"{self.mastered}/{self.tasks}"
        return (
            f"seed={self.seed} method={self.method} policies={self.policies} "
            f"tasks={self.tasks} evaluated={self.ran} reused={self.stored} "
            f"failed={self.failed} mastered_at_end={final} wall={self.seconds:.2f}s"
        )

    def data(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "policies": self.policies,
            "tasks": self.tasks,
            "ran": self.ran,
            "stored": self.stored,
            "failed": self.failed,
            "mastered": self.mastered,
            "seconds": round(self.seconds, 3),
        }


# -- a study -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class StudyStarted(Event):
    """The study's plan: every (seed, method) run, and those already finished in the store."""

    seeds: tuple[int, ...]
    methods: tuple[str, ...]
    finished: tuple[tuple[int, str], ...]
    tasks: int
    budget: int
    initial_budget: int
    scratch_budget: int
    workers: int
    kind: str = field(init=False, default="study started")

    def describe(self) -> str:
        return (
            f"seeds={','.join(map(str, self.seeds))} methods={','.join(self.methods)} "
            f"runs={len(self.seeds) * len(self.methods)} stored={len(self.finished)} "
            f"workers={self.workers}"
        )


@dataclass(frozen=True)
class MethodStarted(Event):
    seed: int
    method: str
    index: int  # 1-based position among the study's runs
    total: int
    kind: str = field(init=False, default="method started")

    def describe(self) -> str:
        return f"seed={self.seed} method={self.method} run={self.index}/{self.total}"


@dataclass(frozen=True)
class MethodFinished(Event):
    """A (seed, method) run ended; ``trained`` are the timesteps trained in this session,
    ``reused`` the attempts taken from the store."""

    seed: int
    method: str
    status: str
    seconds: float
    trained: int
    reused: int
    kind: str = field(init=False, default="method finished")

    def describe(self) -> str:
        return (
            f"seed={self.seed} method={self.method} status={self.status} "
            f"wall={self.seconds:.2f}s trained={self.trained} reused={self.reused}"
        )


@dataclass(frozen=True)
class StudyFinished(Event):
    status: str  # complete | incomplete
    seconds: float
    kind: str = field(init=False, default="study finished")

    def describe(self) -> str:
        return f"status={self.status} wall={self.seconds:.2f}s"


#: study events: the study log prints them without a (seed, method) prefix
STUDY_EVENTS = (StudyStarted, MethodStarted, MethodFinished, StudyFinished, HeldOutEvaluated)

Listener = Callable[[Event], None]
