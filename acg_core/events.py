"""Events the engine emits while it runs.

The run store, the live view and the plain log are all listeners: callables that receive each
event in order, synchronously, on the engine's thread. A listener must not raise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .interfaces import Attempt
from .task import Task, TaskSpace

__all__ = [
    "Event",
    "RunStarted",
    "IterationStarted",
    "AttemptStarted",
    "AttemptProgressed",
    "AttemptFinished",
    "AttemptsDiscarded",
    "TaskChosen",
    "TasksPruned",
    "IterationFinished",
    "RunFinished",
    "Listener",
]


@dataclass(frozen=True)
class Event:
    """Base class; ``kind`` is the event's name in the plain log."""

    kind: str = field(init=False, default="event")


@dataclass(frozen=True)
class RunStarted(Event):
    method: str
    space: TaskSpace
    seed: int
    budget: int
    workers: int
    kind: str = field(init=False, default="run started")


@dataclass(frozen=True)
class IterationStarted(Event):
    method: str
    iteration: int
    prior: Task | None
    candidates: tuple[Task, ...]
    budget: int
    kind: str = field(init=False, default="iteration started")


@dataclass(frozen=True)
class AttemptStarted(Event):
    method: str
    iteration: int
    task: Task
    prior: Task | None
    budget: int
    seed: int
    kind: str = field(init=False, default="attempt started")


@dataclass(frozen=True)
class AttemptProgressed(Event):
    method: str
    iteration: int
    task: Task
    timesteps: int
    budget: int
    mean_return: float | None = None
    kind: str = field(init=False, default="attempt progressed")


@dataclass(frozen=True)
class AttemptFinished(Event):
    attempt: Attempt
    reused: bool = False
    speculative: bool = False
    kind: str = field(init=False, default="attempt finished")


@dataclass(frozen=True)
class AttemptsDiscarded(Event):
    """Attempts that ran in parallel with a target that turned out solved: not part of the
    algorithm's trace (their timesteps are reported as speculative)."""

    method: str
    iteration: int
    attempts: tuple[Attempt, ...]
    kind: str = field(init=False, default="attempts discarded")


@dataclass(frozen=True)
class TaskChosen(Event):
    method: str
    iteration: int
    task: Task
    cost: float
    kind: str = field(init=False, default="task chosen")


@dataclass(frozen=True)
class TasksPruned(Event):
    method: str
    iteration: int
    solved: tuple[Task, ...]
    not_between: tuple[Task, ...]
    kind: str = field(init=False, default="tasks pruned")


@dataclass(frozen=True)
class IterationFinished(Event):
    method: str
    iteration: int
    solved: tuple[Task, ...]
    difficult: tuple[Task, ...]
    kind: str = field(init=False, default="iteration finished")


@dataclass(frozen=True)
class RunFinished(Event):
    method: str
    status: str
    result: dict[str, Any]
    kind: str = field(init=False, default="run finished")


Listener = Callable[[Event], None]
