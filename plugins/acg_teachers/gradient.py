"""GRADIENT (P. Huang, M. Xu, J. Zhu, L. Shi, F. Fang, D. Zhao, *Curriculum reinforcement
learning using optimal transport via gradual domain adaptation*, NeurIPS 2022,
arXiv:2210.10195) as an acg curriculum (``gradient``; docs/teachers.md).

GRADIENT trains on a sequence of task distributions that move from an initial distribution
to the target distribution along the Wasserstein geodesic between them: stage ``k`` of
``num_stage`` is the Wasserstein barycentre of the two with weights ``1 - k / num_stage`` and
``k / num_stage``. Training stays on a stage until the agent's performance on the stage's
distribution reaches a criterion, then moves to the next; the last stage, the target
distribution, lasts.

The reference (``PeideHuang/gradient``, ``run_maze_continuous.py`` and
``helpers/bary_utils.py``) represents each distribution by 100 samples and computes each stage
with POT's ``free_support_barycenter`` between the previous stage and the target, with weight
``1 / (num_stage - k + 1)`` on the target: the same geodesic. Between two uniform empirical
measures of the same size the barycentre is exact and needs no POT: the optimal assignment of
the initial samples to the target samples (:func:`scipy.optimize.linear_sum_assignment` on
squared distances), each pair moved ``k / num_stage`` of the way (McCann's displacement
interpolation). That is what :class:`Gradient` computes, once, in the unit box.

:class:`Gradient` knows nothing of acg's tasks; :class:`GradientCurriculum` is the acg face.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from acg_core.errors import OptionError, PluginError
from acg_core.interfaces import CurriculumSetup, Episode
from acg_core.validate import integer, number

from .points import PointCurriculum

__all__ = ["Gradient", "GradientCurriculum", "GradientState", "interpolate", "require_scipy"]

SCIPY = 'pip install "acg[teachers]" (scikit-learn, which brings scipy)'
#: the reference's initial and target distributions: standard deviation 1 in a box 12 wide
REFERENCE_STD = 1.0 / 12.0
INITIALS = ("task", "uniform")


def require_scipy(name: str) -> None:
    """Refuse to build ``name`` without scipy, naming the extra that brings it."""
    try:
        import scipy.optimize  # noqa: F401
    except ImportError:
        raise PluginError(
            f"curriculum '{name}' needs scipy, which is not installed: {SCIPY}"
        ) from None


def interpolate(source: np.ndarray, target: np.ndarray, alphas: Sequence[float]) -> np.ndarray:
    """The Wasserstein-2 barycentres of two uniform empirical measures of ``n`` points each
    (``source``, ``target``: ``(n, d)``), one per weight ``alpha`` on the target: ``(len(alphas),
    n, d)``. Each source point is moved towards the target point the optimal assignment gives
    it, ``alpha`` of the way."""
    from scipy.optimize import linear_sum_assignment

    cost = ((source[:, None, :] - target[None, :, :]) ** 2).sum(axis=2)
    rows, cols = linear_sum_assignment(cost)
    matched = np.empty_like(target)
    matched[rows] = target[cols]
    return np.stack([(1.0 - a) * source + a * matched for a in alphas])


@dataclass
class GradientState:
    """Where GRADIENT got to (JSON via :meth:`to_json`).

    :param stage: the stage under way (0: the initial distribution; ``num_stage``: the target).
    :param num_stage: the last stage's index.
    :param alpha: the stage's weight on the target distribution.
    :param episodes: episodes heard.
    :param advanced_after_episodes: for each stage reached, the episode count at which it was.
    :param advanced_by: why each advance happened: ``threshold`` (the solve rule) or
        ``max_steps`` (the stage's step cap).
    :param stage_episodes: episodes heard on the stage under way.
    :param stage_steps: environment steps of those episodes.
    :param mean_return: the mean return of the stage's last ``episodes`` episodes (``None``
        before any).
    """

    stage: int
    num_stage: int
    alpha: float
    episodes: int
    advanced_after_episodes: list[int] = field(default_factory=list)
    advanced_by: list[str] = field(default_factory=list)
    stage_episodes: int = 0
    stage_steps: int = 0
    mean_return: float | None = None

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class Gradient:
    """GRADIENT over the box ``[low, high]``: stages of task distributions from ``initial``
    to ``target`` (each ``(n, d)`` samples in the box's units, ``n`` the same for both).

    :param initial: samples of the initial distribution.
    :param target: samples of the target distribution.
    :param low: the box's lower corner (samples are clipped into the box).
    :param high: its upper corner.
    :param num_stage: stages after the initial one; stage ``k`` has weight ``k / num_stage`` on
        the target (default 10, the reference's ``--num_stage``).
    :param threshold: a stage is passed when the mean return of its last ``episodes`` episodes
        reaches it.
    :param episodes: how many of a stage's latest episodes are averaged (default 5).
    :param stage_max_steps: a stage is passed anyway after this many environment steps on it
        (default 100,000, the reference's ``--stage_max_step``; ``None``: never).
    :param seed: seeds the choice of a stage's sample for every episode.
    """

    def __init__(
        self,
        initial: np.ndarray,
        target: np.ndarray,
        low: Sequence[float] | np.ndarray,
        high: Sequence[float] | np.ndarray,
        *,
        threshold: float,
        num_stage: int = 10,
        episodes: int = 5,
        stage_max_steps: int | None = 100_000,
        seed: int = 0,
    ) -> None:
        self.low = np.asarray(low, dtype=float)
        self.high = np.asarray(high, dtype=float)
        width = np.where(self.high > self.low, self.high - self.low, 1.0)
        unit = [(np.asarray(x, dtype=float) - self.low) / width for x in (initial, target)]
        # matched in the unit box, so that dimensions in different units weigh alike
        alphas = [k / num_stage for k in range(num_stage + 1)]
        stages = interpolate(unit[0], unit[1], alphas) * width + self.low
        self.stages = np.clip(stages, self.low, self.high)
        self.alphas = alphas
        self.threshold = float(threshold)
        self.stage_max_steps = stage_max_steps
        self._rng = np.random.default_rng(seed)
        self._returns: deque[float] = deque(maxlen=episodes)
        self._state = GradientState(stage=0, num_stage=num_stage, alpha=0.0, episodes=0)

    @property
    def stage(self) -> int:
        """The stage under way."""
        return self._state.stage

    def sample(self) -> np.ndarray:
        """A task of the stage's distribution: one of its samples, uniformly (the reference's
        environment draws a row of its context array)."""
        points = self.stages[self._state.stage]
        return points[int(self._rng.integers(len(points)))].copy()

    def update(self, episode_return: float, length: int) -> None:
        """Hear an episode of the stage under way: pass the stage when the mean of its last
        ``episodes`` returns reaches the threshold, or when its steps reach the cap."""
        state = self._state
        state.episodes += 1
        if state.stage == state.num_stage:
            return
        state.stage_episodes += 1
        state.stage_steps += int(length)
        self._returns.append(float(episode_return))
        state.mean_return = float(np.mean(self._returns))
        if len(self._returns) == self._returns.maxlen and state.mean_return >= self.threshold:
            self._advance("threshold")
        elif self.stage_max_steps is not None and state.stage_steps >= self.stage_max_steps:
            self._advance("max_steps")

    def _advance(self, why: str) -> None:
        state = self._state
        state.stage += 1
        state.alpha = self.alphas[state.stage]
        state.advanced_after_episodes.append(state.episodes)
        state.advanced_by.append(why)
        state.stage_episodes = state.stage_steps = 0
        state.mean_return = None
        self._returns.clear()

    def state(self) -> GradientState:
        """A copy of where it got to."""
        return GradientState(**asdict(self._state))


def _distribution(
    rng: np.random.Generator,
    centre: Sequence[float],
    std: float,
    low: np.ndarray,
    high: np.ndarray,
    n: int,
    uniform: bool = False,
) -> np.ndarray:
    """``n`` samples: uniform in the box, or Gaussian at ``centre`` with ``std`` times the box's
    width per dimension (``std`` 0: the point itself), clipped into the box."""
    if uniform:
        return rng.uniform(low, high, size=(n, len(low)))
    points = np.asarray(centre, dtype=float) + rng.standard_normal((n, len(low))) * std * (
        high - low
    )
    return np.clip(points, low, high)


def _std(key: str, value: Any) -> float:
    return number(key, value, low=0.0, high=1.0, accepted="a share of the box's width in [0, 1]")


class GradientCurriculum(PointCurriculum):
    """GRADIENT (Huang et al., NeurIPS 2022): training moves through ``num_stage + 1`` task
    distributions on the Wasserstein geodesic from the initial distribution to the target's;
    a stage is passed by acg's solve rule (the mean return of its last ``episodes`` episodes
    reaches the threshold, as ``sequence``) or after ``stage_max_steps`` steps on it; the last
    stage (the target distribution) lasts. On a box a task is any point of the box; on a grid
    the grid's bounding box, each sampled point snapped to the nearest task.

    :param num_stage: stages after the initial distribution (default 10, the reference's).
    :param episodes: the episodes a stage's mean return is taken over (default 5, ``sequence``'s).
    :param stage_max_steps: steps after which a stage is passed anyway (default 100,000, the
        reference's ``stage_max_step``); ``0``: never.
    :param initial: ``"task"`` (default: a Gaussian at the initial task, ``initial_std``) or
        ``"uniform"`` (uniform over the box).
    :param initial_std: that Gaussian's standard deviation as a share of the box's width per
        dimension (default 1/12: the reference's standard deviation 1 in its box 12 wide).
    :param target_std: the target distribution's, likewise (default 0: the target task
        itself; the reference's target is a Gaussian of the same width as its initial one).
    :param samples: the samples that represent each distribution (default 100, the reference's).
    """

    label = "GRADIENT"
    state_key = "gradient"

    def __init__(
        self,
        num_stage: int = 10,
        episodes: int = 5,
        stage_max_steps: int = 100_000,
        initial: str = "task",
        initial_std: float = REFERENCE_STD,
        target_std: float = 0.0,
        samples: int = 100,
    ) -> None:
        require_scipy("gradient")
        if initial not in INITIALS:
            raise OptionError(
                "unknown initial distribution",
                key="initial",
                value=initial,
                accepted=", ".join(INITIALS),
            )
        self.options: dict[str, Any] = {
            "num_stage": integer("num_stage", num_stage, low=1, accepted="an integer >= 1"),
            "episodes": integer("episodes", episodes, low=1, accepted="an integer >= 1"),
            "stage_max_steps": integer(
                "stage_max_steps", stage_max_steps, low=0, accepted="an integer >= 0 (0: no cap)"
            ),
            "initial": initial,
            "initial_std": _std("initial_std", initial_std),
            "target_std": _std("target_std", target_std),
            "samples": integer("samples", samples, low=1, accepted="an integer >= 1"),
        }

    def _make_teacher(self, setup: CurriculumSetup, lo: list[float], hi: list[float]) -> Gradient:
        o = self.options
        low, high = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        rng = np.random.default_rng(setup.seed)
        n = o["samples"]
        source = _distribution(
            rng,
            setup.space.initial.values,
            o["initial_std"],
            low,
            high,
            n,
            uniform=o["initial"] == "uniform",
        )
        target = _distribution(rng, setup.space.target.values, o["target_std"], low, high, n)
        return Gradient(
            source,
            target,
            low,
            high,
            threshold=setup.threshold,
            num_stage=o["num_stage"],
            episodes=o["episodes"],
            stage_max_steps=o["stage_max_steps"] or None,
            seed=int(rng.integers(2**32)),
        )

    def _feed(self, teacher: Gradient, episode: Episode) -> None:
        teacher.update(episode.episode_return, episode.length)
