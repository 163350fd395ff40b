"""Tasks, the task space and the default cost."""

from __future__ import annotations

import pickle

import pytest
from acg_costs import LinearCost

from acg_core.errors import OptionError
from acg_core.interfaces import Attempt
from acg_core.task import Dimension, Task, TaskSpace


def paper_space() -> TaskSpace:
    return TaskSpace(
        [Dimension.linspace("length1", 0.3, 1.1, 5), Dimension.linspace("length2", 0.3, 1.1, 5)]
    )


def test_paper_grid_labels_and_order():
    space = paper_space()
    assert len(space) == 25
    assert space.dimensions[0].values == (0.3, 0.5, 0.7, 0.9, 1.1)
    assert space.initial.label == "0.3-0.3" and space.target.label == "1.1-1.1"
    assert space.tasks[1].label == "0.3-0.5"  # the first dimension varies slowest
    assert space.by_label("0.9-0.3") == Task.of({"length1": 0.9, "length2": 0.3})
    assert space.index(space.target) == 24


def test_task_is_immutable_hashable_and_picklable():
    t = Task.of({"a": 0.1 + 0.2, "b": 1})
    assert t == Task.of({"a": 0.3, "b": 1.0})  # rounded, so float noise does not split tasks
    assert hash(t) == hash(Task.of({"a": 0.3, "b": 1.0}))
    assert pickle.loads(pickle.dumps(t)) == t
    with pytest.raises(AttributeError):
        t.items = ()  # type: ignore[misc]
    assert Task.of({"a": 1, "b": 2}) != Task.of({"b": 2, "a": 1})  # order is the dimension order


def test_between_and_distance():
    space = paper_space()
    c, t = space.by_label("0.9-0.3"), space.target
    assert space.between(space.by_label("1.1-0.7"), c, t)
    assert space.between(c, c, t) and space.between(t, c, t)
    assert not space.between(space.by_label("0.7-1.1"), c, t)  # length1 < 0.9
    assert space.distance(space.initial, t) == pytest.approx((2 * 0.8**2) ** 0.5)
    norm = TaskSpace(space.dimensions, distance="normalised")
    assert norm.distance(norm.initial, norm.target) == pytest.approx(2**0.5)


def test_space_round_trips_through_pickle():
    space = paper_space()
    clone = pickle.loads(pickle.dumps(space))
    assert clone.tasks == space.tasks and clone.distance_kind == "euclidean"


def test_space_rejects_bad_input():
    with pytest.raises(ValueError, match="n >= 2"):
        Dimension.linspace("a", 0, 1, 1)
    with pytest.raises(ValueError, match="initial task equals the target"):
        TaskSpace([Dimension("a", (1.0, 1.0))])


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
