"""Tasks and the task space (the linear cost: tests/costs)."""

from __future__ import annotations

import pickle

import pytest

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
