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

from collections.abc import Sequence
from typing import Any

import numpy as np

from acg_core.curricula import progress
from acg_core.interfaces import CurriculumSetup, Episode

from .alp_gmm import ALPGMM, require_sklearn
from .points import FALLBACK, ON_A_BOX, PointCurriculum, grid_box, snap

__all__ = ["FALLBACK", "ON_A_BOX", "ALPGMMCurriculum", "grid_box", "snap"]


class ALPGMMCurriculum(PointCurriculum):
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
    state_key = "alp_gmm"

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
        self._threshold = 0.0

    def _make_teacher(self, setup: CurriculumSetup, low: list[float], high: list[float]) -> ALPGMM:
        self._threshold = setup.threshold
        return ALPGMM(low, high, setup.seed, **self.options)

    def _feed(self, teacher: ALPGMM, episode: Episode) -> None:
        reward = episode.episode_return
        if self.options["reward_range"] is None:
            reward = progress(reward, self._threshold)
        teacher.update(np.asarray(episode.task.values, dtype=float), reward)
