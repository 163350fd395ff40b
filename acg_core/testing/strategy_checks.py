"""Contract checks for search strategies, on hand-built attempts (no learner, no engine)."""

from __future__ import annotations

import pickle
from collections.abc import Callable

from acg_core.interfaces import Attempt, Outcome, Strategy
from acg_core.task import Dimension, Task, TaskSpace

__all__ = ["STRATEGY_CHECKS", "check_strategy"]


class _Cost:
    """The paper's linear cost with alpha = -1, beta = 1, as a plain object (the checks must
    not depend on the cost plugin)."""

    def cost(self, attempt: Attempt, task: Task, target: Task, space: TaskSpace) -> float:
        span = space.distance(space.initial, target) or 1.0
        return -attempt.timesteps / attempt.budget + space.distance(task, target) / span

    def lower_bound(self, task: Task, target: Task, space: TaskSpace, budget: int) -> float | None:
        return None


def _fail(message: str) -> AssertionError:
    return AssertionError(f"{message} (see docs/plugins.md, 'Strategy')")


def _space() -> TaskSpace:
    return TaskSpace([Dimension.linspace("a", 0.0, 3.0, 4), Dimension.linspace("b", 0.0, 3.0, 4)])


def _attempt(space: TaskSpace, task: Task, timesteps: int | None, budget: int = 1000) -> Attempt:
    solved = timesteps is not None
    return Attempt(
        method="plan",
        iteration=1,
        task=task,
        prior=space.initial,
        budget=budget,
        seed=0,
        solved=solved,
        timesteps=budget if timesteps is None else timesteps,
    )


def _remaining(space: TaskSpace) -> list[Task]:
    return [t for t in space.tasks if t != space.initial]


def check_strategy_selects(strategy: Strategy) -> None:
    space = _space()
    remaining = _remaining(space)
    chosen = strategy.select(remaining, space.initial, space)
    if not chosen or chosen[0] != space.target:
        raise _fail(
            f"select() must attempt the target first when it remains; got "
            f"{[t.label for t in chosen]}"
        )
    if len(set(chosen)) != len(chosen) or not set(chosen) <= set(remaining):
        raise _fail("select() must return distinct tasks from the remaining candidates")


def check_strategy_completes(strategy: Strategy) -> None:
    space = _space()
    order = strategy.select(_remaining(space), space.initial, space)
    attempts = [_attempt(space, t, 500 if t == space.target else None) for t in order]
    got = strategy.decide(attempts, _remaining(space), space, _Cost(), 1000)  # type: ignore[arg-type]
    if got.outcome is not Outcome.COMPLETE or got.chosen != space.target:
        raise _fail(f"decide() must complete when the target is solved; got {got.outcome}")


def check_strategy_chooses(strategy: Strategy) -> None:
    space = _space()
    remaining = _remaining(space)
    order = strategy.select(remaining, space.initial, space)
    solvable = set(order[1:2])  # the first task after the target is solved
    attempts = [_attempt(space, t, 700 if t in solvable else None) for t in order]
    got = strategy.decide(attempts, remaining, space, _Cost(), 1000)  # type: ignore[arg-type]
    if not solvable:
        return
    if got.outcome is not Outcome.CHOSEN or got.chosen not in solvable:
        raise _fail(
            f"decide() must choose a solved task when one was solved; got {got.outcome} "
            f"{got.chosen}"
        )
    if got.chosen in got.candidates or not set(got.candidates) <= set(remaining):
        raise _fail(
            "decide()'s next candidates must come from the remaining ones, without the chosen task"
        )


def check_strategy_deterministic(strategy: Strategy) -> None:
    space = _space()
    clone = pickle.loads(pickle.dumps(strategy))
    a = strategy.select(_remaining(space), space.initial, space)
    b = clone.select(_remaining(space), space.initial, space)
    if a != b:
        raise _fail("select() must be a pure function of its arguments (and survive pickling)")


STRATEGY_CHECKS: list[Callable[[Strategy], None]] = [
    check_strategy_selects,
    check_strategy_completes,
    check_strategy_chooses,
    check_strategy_deterministic,
]


def check_strategy(strategy: Strategy) -> None:
    """Run every strategy check."""
    if not isinstance(strategy, Strategy):
        raise _fail(f"{type(strategy).__name__} does not subclass acg_core.interfaces.Strategy")
    for check in STRATEGY_CHECKS:
        check(strategy)
