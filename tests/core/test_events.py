"""Events own their plain-log line and what the store keeps of them."""

from __future__ import annotations

from typing import Any

from acg_core import events
from acg_core.events import AttemptFinished, AttemptsDiscarded, Event, TaskChosen
from acg_core.interfaces import Attempt
from acg_core.task import Dimension, TaskSpace

SPACE = TaskSpace([Dimension.linspace("x", 0.0, 1.0, 2)])


def _attempt() -> Attempt:
    return Attempt(
        method="plan",
        iteration=1,
        task=SPACE.target,
        prior=SPACE.initial,
        budget=100,
        seed=0,
        solved=True,
        timesteps=40,
    )


class Sink:
    def __init__(self) -> None:
        self.records: list[tuple[str, bool]] = []
        self.logs: list[tuple[str, str, dict[str, Any]]] = []

    def record(self, attempt: Attempt, *, speculative: bool = False) -> None:
        self.records.append((attempt.label, speculative))

    def log(self, method: str, kind: str, data: dict[str, Any]) -> None:
        self.logs.append((method, kind, data))

    def finish(self, method: str, result: Any) -> None:  # pragma: no cover - not used here
        raise AssertionError


def test_every_event_describes_itself() -> None:
    classes = [
        c
        for c in vars(events).values()
        if isinstance(c, type) and issubclass(c, Event) and c is not Event
    ]
    assert len(classes) == len(events.__all__) - 3  # less Event, EventSink and Listener
    for cls in classes:
        assert cls.describe is not Event.describe, f"{cls.__name__} has no describe()"


def test_target_chosen_has_no_cost_and_says_so() -> None:
    event = TaskChosen("plan", 2, SPACE.target, None)
    assert event.describe() == "iteration=2 chosen=1 cost=- (the target)"
    sink = Sink()
    event.persist(sink)
    assert sink.logs == [
        ("plan", "task chosen", {"iteration": 2, "task": {"x": 1.0}, "cost": None})
    ]


def test_attempts_are_committed_unless_taken_from_the_store() -> None:
    sink = Sink()
    AttemptFinished(_attempt()).persist(sink)
    AttemptFinished(_attempt(), reused=True).persist(sink)  # already there: not again
    AttemptFinished(_attempt(), reused=True, copied=True).persist(sink)  # another method's
    AttemptsDiscarded("plan", 1, (_attempt(),)).persist(sink)
    assert sink.records == [("1", False), ("1", False), ("1", True)]
    assert sink.logs == []
