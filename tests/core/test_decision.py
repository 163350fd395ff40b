"""The decision step on hand-built attempts: no engine, no store, no learner."""

from __future__ import annotations

import pytest
from acg_costs import LinearCost

from acg_core.decision import Outcome, attempt_order, decide
from acg_core.interfaces import Attempt, CostFunction
from acg_core.task import Dimension, Task, TaskSpace

SPACE = TaskSpace([Dimension.linspace("x", 0.0, 2.0, 3), Dimension.linspace("y", 0.0, 2.0, 3)])
T = SPACE.by_label
TARGET = SPACE.target


def attempt(
    label: str,
    timesteps: int | None,
    budget: int = 1000,
    *,
    error: str | None = None,
    prior: str = "0-0",
) -> Attempt:
    """``timesteps=None``: not solved within the budget."""
    solved = timesteps is not None and error is None
    return Attempt(
        method="plan",
        iteration=1,
        task=T(label),
        prior=T(prior),
        budget=budget,
        seed=0,
        solved=solved,
        timesteps=timesteps if solved else budget,
        error=error,
    )


def candidates() -> list[Task]:
    return [t for t in SPACE.tasks if t != SPACE.initial]


def test_attempt_order_puts_the_target_first_then_the_space_order() -> None:
    order = attempt_order(candidates(), TARGET)
    assert order[0] == TARGET
    assert order[1:] == [t for t in candidates() if t != TARGET]


def test_a_solved_target_completes_and_discards_the_rest() -> None:
    got = decide(
        [attempt("2-2", 400), attempt("1-1", 300)], candidates(), SPACE, LinearCost(), 1000
    )
    assert got.outcome is Outcome.COMPLETE and got.ends_run
    assert got.chosen == TARGET and got.solved == (TARGET,)
    assert [a.label for a in got.discarded] == ["1-1"]


def test_minimum_cost_is_chosen_and_the_box_pruned() -> None:
    # alpha = -1: among solved tasks prefer those that took more of the budget
    attempts = [attempt("2-2", None), attempt("1-0", 900), attempt("1-1", 990), attempt("0-1", 100)]
    got = decide(attempts, candidates(), SPACE, LinearCost(alpha=-1.0, beta=1.0), 1000)
    cost = {t.label: c for t, c in got.costs.items()}
    assert min(cost, key=cost.__getitem__) == got.chosen.label
    assert got.outcome is Outcome.CHOSEN and got.chosen == T("1-1")
    assert got.solved == (T("1-0"), T("1-1"), T("0-1"))
    assert got.difficult == (TARGET,)
    # not between 1-1 and 2-2 (and not solved): 0-2, 2-0 leave; 1-2, 2-1 and the target stay
    assert {t.label for t in got.pruned} == {"0-2", "2-0"}
    assert {t.label for t in got.candidates} == {"1-2", "2-1", "2-2"}
    assert got.budget == 1000


def test_ties_go_to_the_first_task_in_the_space_order() -> None:
    class Flat(CostFunction):
        def cost(self, attempt: Attempt, task: Task, target: Task, space: TaskSpace) -> float:
            return 1.0

    got = decide(
        [attempt("2-2", None), attempt("2-1", 500), attempt("1-0", 500)],
        candidates(),
        SPACE,
        Flat(),
        1000,
    )
    assert got.chosen == T("1-0")  # index 3 in the space, before 2-1


def test_nothing_solved_is_stuck_without_growth() -> None:
    got = decide(
        [attempt("2-2", None), attempt("1-1", None)], candidates(), SPACE, LinearCost(), 1000
    )
    assert got.outcome is Outcome.STUCK and got.ends_run
    assert got.difficult == (TARGET, T("1-1"))


@pytest.mark.parametrize(
    ("growth", "max_budget", "outcome", "budget"),
    [
        (2.0, 4000, Outcome.GROW, 2000),
        (2.0, 2000, Outcome.GROW, 2000),
        (2.0, 1999, Outcome.STUCK, 1000),
        (1.5, 10_000, Outcome.GROW, 1500),
    ],
)
def test_budget_growth(growth: float, max_budget: int, outcome: Outcome, budget: int) -> None:
    got = decide(
        [attempt("2-2", None)],
        candidates(),
        SPACE,
        LinearCost(),
        1000,
        growth=growth,
        max_budget=max_budget,
    )
    assert got.outcome is outcome and got.budget == budget
    if outcome is Outcome.GROW:
        assert got.candidates == tuple(candidates()) and not got.ends_run


def test_an_error_fails_the_iteration_even_when_others_solved() -> None:
    got = decide(
        [attempt("2-2", None), attempt("1-1", 300), attempt("1-0", None, error="boom")],
        candidates(),
        SPACE,
        LinearCost(),
        1000,
    )
    assert got.outcome is Outcome.FAILED and got.failure is not None
    assert got.failure.label == "1-0"
