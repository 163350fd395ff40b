"""The linear cost (acg_costs): its contract suite, its formula and options, and what it
prefers among attempts (docs/algorithm.md)."""

from __future__ import annotations

import pytest
from acg_costs import LinearCost

from acg_core.errors import OptionError
from acg_core.interfaces import Attempt
from acg_core.task import Dimension, TaskSpace
from acg_core.testing import CostContract


def paper_space() -> TaskSpace:
    return TaskSpace(
        [Dimension.linspace("length1", 0.3, 1.1, 5), Dimension.linspace("length2", 0.3, 1.1, 5)]
    )


class TestLinearCost(CostContract):
    def make_cost(self):
        return LinearCost()


def _attempt(space: TaskSpace, label: str, timesteps: int, budget: int = 20000) -> Attempt:
    return Attempt(
        method="plan",
        iteration=1,
        task=space.by_label(label),
        prior=space.initial,
        budget=budget,
        seed=0,
        solved=True,
        timesteps=timesteps,
    )


def test_default_cost_prefers_more_budget_used_among_equally_distant():
    space, cost = paper_space(), LinearCost()
    a, b = _attempt(space, "0.9-0.3", 4000), _attempt(space, "0.3-0.9", 16000)
    assert space.distance(a.task, space.target) == pytest.approx(
        space.distance(b.task, space.target)
    )
    ca = cost.cost(a, a.task, space.target, space)
    cb = cost.cost(b, b.task, space.target, space)
    assert cb < ca  # the task that took more of the budget "teaches more"


def test_default_cost_prefers_nearer_target_among_equal_timesteps():
    space, cost = paper_space(), LinearCost()
    near, far = _attempt(space, "0.9-0.9", 8000), _attempt(space, "0.5-0.5", 8000)
    assert cost.cost(near, near.task, space.target, space) < cost.cost(
        far, far.task, space.target, space
    )


def test_cost_formula_and_options():
    space = paper_space()
    a = _attempt(space, "0.9-0.3", 5000)
    dist = space.distance(a.task, space.target) / space.distance(space.initial, space.target)
    assert LinearCost(alpha=2.0, beta=3.0).cost(a, a.task, space.target, space) == pytest.approx(
        2.0 * 5000 / 20000 + 3.0 * dist
    )
    with pytest.raises(OptionError, match="alpha"):
        LinearCost(alpha="big")  # type: ignore[arg-type]
