"""ALP-GMM as an acg episode-level curriculum (``alp-gmm``; docs/teachers.md).

The teacher (:class:`~acg_teachers.alp_gmm.ALPGMM`) works in a box of task parameters. On a
box (``[space] kind = "box"``) it samples any point of the box (rounded as
:meth:`~acg_core.task.TaskSpace.point` keeps points). On a grid the box is the grid's bounding
box (each dimension from its smallest to its largest value) and every sampled point is
**snapped to the nearest grid task** (per dimension the nearest value, which on a product grid
is the Euclidean nearest task); the teacher hears the task that was played, so its
nearest-neighbour ALP compares returns of the same grid task.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from acg_core.curricula import progress
from acg_core.interfaces import CurriculumSetup, Episode, EpisodeCurriculum
from acg_core.task import Task, TaskSpace

from .alp_gmm import ALPGMM, require_sklearn

__all__ = ["ALPGMMCurriculum", "grid_box", "snap"]

#: how the summary names the way a point becomes a task
FALLBACK = "a grid: snap to the nearest task"
ON_A_BOX = "a box: the point itself"


def grid_box(space: TaskSpace) -> tuple[list[float], list[float]]:
    """The grid's bounding box: per dimension the smallest and the largest value."""
    return (
        [min(d.values) for d in space.dimensions],
        [max(d.values) for d in space.dimensions],
    )


def snap(space: TaskSpace, point: Sequence[float] | np.ndarray) -> Task:
    """The grid task nearest ``point`` (per dimension the nearest value; a tie goes to the
    value that comes first in the dimension)."""
    params = []
    for dim, x in zip(space.dimensions, np.asarray(point, dtype=float), strict=True):
        values = np.asarray(dim.values, dtype=float)
        params.append((dim.name, float(values[int(np.argmin(np.abs(values - x)))])))
    return Task.of(params)


class ALPGMMCurriculum(EpisodeCurriculum):
    """ALP-GMM (Portelas et al., CoRL 2019): tasks sampled where the absolute learning
    progress of the agent's returns is high, modelled by a Gaussian mixture over
    ``[task, ALP]`` refitted every ``fit_rate`` episodes; uniform tasks for the first
    ``fit_rate`` episodes and then with probability ``random_task_ratio``. On a grid, each
    sampled point is snapped to the nearest task. Seeded from the attempt's seed.

    The options are :class:`~acg_teachers.alp_gmm.ALPGMM`'s, with the reference
    implementation's defaults (teachDeepRL), except ``reward_range``:

    :param reward_range: ``[low, high]``: an episode's return mapped linearly onto [0, 1] and
        clipped before the ALP is computed (the reference's controller does this with its
        walker's range); default ``None``: the return as a share of the solve threshold,
        clipped to [0, 1] (:func:`acg_core.curricula.progress`, as the Syllabus adapters).
    """

    label = "ALP-GMM"
    continuous = True

    def __init__(
        self,
        fit_rate: int = 250,
        min_k: int = 2,
        max_k: int = 10,
        random_task_ratio: float = 0.2,
        nb_em_init: int = 1,
        criterion: str = "aic",
        warm_start: bool = False,
        alp_max_size: int | None = None,
        reward_range: Sequence[float] | None = None,
    ) -> None:
        require_sklearn("alp-gmm")
        self.options: dict[str, Any] = {
            "fit_rate": fit_rate,
            "min_k": min_k,
            "max_k": max_k,
            "random_task_ratio": random_task_ratio,
            "nb_em_init": nb_em_init,
            "criterion": criterion,
            "warm_start": warm_start,
            "alp_max_size": alp_max_size,
            "reward_range": None if reward_range is None else list(reward_range),
        }
        ALPGMM([0.0], [1.0], 0, **self.options)  # every option checked here: exit 2
        self._teacher: ALPGMM | None = None
        self._space: TaskSpace | None = None
        self._box: TaskSpace | None = None
        self._threshold = 0.0

    def start(self, setup: CurriculumSetup) -> None:
        self._box = setup.box
        if setup.box is not None:
            low, high = list(setup.box.low), list(setup.box.high)
        else:
            low, high = grid_box(setup.space)
        self._space = setup.space
        self._threshold = setup.threshold
        self._teacher = ALPGMM(low, high, setup.seed, **self.options)

    def _started(self) -> tuple[ALPGMM, TaskSpace]:
        if self._teacher is None or self._space is None:
            raise RuntimeError("ALPGMMCurriculum.start(setup) was not called")
        return self._teacher, self._space

    def sample(self) -> Task:
        teacher, space = self._started()
        point = teacher.sample()
        if self._box is not None:
            return self._box.point([float(x) for x in point])
        return snap(space, point)

    def update(self, episode: Episode) -> None:
        teacher, _ = self._started()
        reward = episode.episode_return
        if self.options["reward_range"] is None:
            reward = progress(reward, self._threshold)
        teacher.update(np.asarray(episode.task.values, dtype=float), reward)

    def summary(self) -> Mapping[str, Any]:
        teacher, _ = self._started()
        # nested: the engine merges the summary into its own record (trained, episodes)
        mapping = ON_A_BOX if self._box is not None else FALLBACK
        return {"task_mapping": mapping, "alp_gmm": teacher.state().to_json()}

    def __repr__(self) -> str:
        options = ", ".join(f"{k}={v!r}" for k, v in self.options.items())
        return f"ALPGMMCurriculum({options})"
