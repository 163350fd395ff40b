"""What the teachers' curricula share (``alp-gmm``, ``currot``, ``gradient``, ``spdl``): each
teacher samples points of a box of task parameters; on a box (``[space] kind = "box"``) the
point is the task, on a grid it is snapped to the nearest grid task (docs/teachers.md, "On a
box and on a grid")."""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from acg_core.interfaces import CurriculumSetup, Episode, EpisodeCurriculum
from acg_core.task import Task, TaskSpace

__all__ = ["FALLBACK", "ON_A_BOX", "PointCurriculum", "bounds", "grid_box", "snap"]

#: how the summary names the way a point becomes a task
FALLBACK = "a grid: snap to the nearest task"
ON_A_BOX = "a box: the point itself"


def grid_box(space: TaskSpace) -> tuple[list[float], list[float]]:
    """The grid's bounding box: per dimension the smallest and the largest value."""
    return (
        [min(d.values) for d in space.dimensions],
        [max(d.values) for d in space.dimensions],
    )


def bounds(setup: CurriculumSetup) -> tuple[list[float], list[float]]:
    """Where the teacher samples: the box's bounds, or the grid's bounding box."""
    if setup.box is not None:
        return list(setup.box.low), list(setup.box.high)
    return grid_box(setup.space)


def snap(space: TaskSpace, point: Sequence[float] | np.ndarray) -> Task:
    """The grid task nearest ``point`` (per dimension the nearest value; a tie goes to the
    value that comes first in the dimension)."""
    params = []
    for dim, x in zip(space.dimensions, np.asarray(point, dtype=float), strict=True):
        values = np.asarray(dim.values, dtype=float)
        params.append((dim.name, float(values[int(np.argmin(np.abs(values - x)))])))
    return Task.of(params)


class PointCurriculum(EpisodeCurriculum):
    """A teacher of points as a curriculum: :meth:`_make_teacher` builds it when the curriculum
    starts (its ``sample()`` gives a point, its ``state()`` a record with ``to_json()``);
    :meth:`_feed` gives it each episode (default: the task's values and the episode's return).
    The summary holds the teacher's state under :attr:`state_key`."""

    continuous = True
    #: the summary's key for the teacher's state
    state_key: ClassVar[str] = "teacher"
    options: dict[str, Any]
    _teacher: Any = None
    _space: TaskSpace | None = None
    _box: TaskSpace | None = None

    @abstractmethod
    def _make_teacher(self, setup: CurriculumSetup, low: list[float], high: list[float]) -> Any:
        """The teacher for ``setup``, sampling in ``[low, high]``."""

    def _feed(self, teacher: Any, episode: Episode) -> None:
        teacher.update(np.asarray(episode.task.values, dtype=float), episode.episode_return)

    def start(self, setup: CurriculumSetup) -> None:
        self._space, self._box = setup.space, setup.box
        low, high = bounds(setup)
        self._teacher = self._make_teacher(setup, low, high)

    def _started(self) -> tuple[Any, TaskSpace]:
        if self._teacher is None or self._space is None:
            raise RuntimeError(f"{type(self).__name__}.start(setup) was not called")
        return self._teacher, self._space

    def sample(self) -> Task:
        teacher, space = self._started()
        point = teacher.sample()
        if self._box is not None:
            return self._box.point([float(x) for x in point])
        return snap(space, point)

    def update(self, episode: Episode) -> None:
        teacher, _ = self._started()
        self._feed(teacher, episode)

    def summary(self) -> Mapping[str, Any]:
        teacher, _ = self._started()
        # nested: the engine merges the summary into its own record (trained, episodes)
        mapping = ON_A_BOX if self._box is not None else FALLBACK
        return {"task_mapping": mapping, self.state_key: teacher.state().to_json()}

    def __repr__(self) -> str:
        options = ", ".join(f"{k}={v!r}" for k, v in self.options.items())
        return f"{type(self).__name__}({options})"
