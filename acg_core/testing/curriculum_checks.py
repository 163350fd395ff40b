"""Contract checks for episode-level curricula (``acg_core.interfaces.EpisodeCurriculum``), on
a synthetic stream of episodes: no simulator, no learner, no engine.

The stream: a 4 x 4 grid from ``0-0`` to ``3-3``, threshold 100; an episode on task ``m`` after
``k`` earlier episodes on it returns ``100 * min(1, (k + 1) / (2 + a + b))`` (tasks far from the
initial one take longer to learn), 10 steps long; observations are 2 numbers, values the sum of
the observation (for a curriculum that needs them).
"""

from __future__ import annotations

import copy
import json
import pickle
import random
from collections.abc import Callable
from typing import Any

from acg_core.interfaces import CurriculumSetup, Episode, EpisodeCurriculum, ValueFunction
from acg_core.task import Dimension, Task, TaskSpace

__all__ = [
    "CURRICULUM_CHECKS",
    "box_setup",
    "check_curriculum",
    "curriculum_setup",
    "run_episodes",
]

THRESHOLD = 100.0
EPISODE_STEPS = 10


def _fail(message: str) -> AssertionError:
    return AssertionError(
        f"{message} (see docs/curricula.md, 'Writing your own curriculum plugin')"
    )


def curriculum_setup(seed: int = 0) -> CurriculumSetup:
    """The checks' setup: the 4 x 4 grid, threshold 100, point-mass-like spaces."""
    import gymnasium
    import numpy as np

    space = TaskSpace([Dimension.linspace("a", 0.0, 3.0, 4), Dimension.linspace("b", 0.0, 3.0, 4)])
    return CurriculumSetup(
        space=space,
        tasks=space.tasks,
        threshold=THRESHOLD,
        seed=seed,
        observation_space=gymnasium.spaces.Box(-5.0, 5.0, shape=(2,), dtype=np.float32),
        action_space=gymnasium.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32),
    )


def box_setup(seed: int = 0) -> CurriculumSetup:
    """The checks' box: any point of ``[0, 3] x [0, 3]`` is a task, no grid (what a
    :attr:`~acg_core.interfaces.EpisodeCurriculum.continuous` curriculum samples from)."""
    import gymnasium
    import numpy as np

    dims = [Dimension(n, (0.0, 3.0), low=0.0, high=3.0) for n in ("a", "b")]
    space = TaskSpace(dims, grid=False)
    return CurriculumSetup(
        space=space,
        tasks=(),
        threshold=THRESHOLD,
        seed=seed,
        observation_space=gymnasium.spaces.Box(-5.0, 5.0, shape=(2,), dtype=np.float32),
        action_space=gymnasium.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32),
        box=space,
    )


def _values(observations: Any) -> list[float]:
    import numpy as np

    obs = np.asarray(observations, dtype=np.float32).reshape(-1, 2)
    return [float(v) for v in obs.sum(axis=1)]


def run_episodes(
    curriculum: EpisodeCurriculum,
    episodes: int = 200,
    seed: int = 0,
    values: ValueFunction | None = _values,
    *,
    box: bool = False,
) -> list[Task]:
    """Start ``curriculum`` on :func:`curriculum_setup` (``box``: on :func:`box_setup`) and
    drive it through ``episodes`` episodes of the synthetic stream the way the task-switching
    environment does; the tasks it chose, in order."""
    import numpy as np

    setup = box_setup(seed) if box else curriculum_setup(seed)
    curriculum.start(setup)
    if curriculum.needs_values and values is not None:
        curriculum.use_values(values)
    rng = random.Random(seed)
    starts = random.Random(seed + 1)  # each episode's initial observation
    seen: dict[Task, int] = {}
    chosen: list[Task] = []
    for _ in range(episodes):
        task = curriculum.sample()
        if box and not setup.space.contains(task):
            raise _fail(f"sample() returned {task!r}, which is not inside setup.box")
        if not box and task not in setup.tasks:
            raise _fail(f"sample() returned {task!r}, which is not one of setup.tasks")
        chosen.append(task)
        k = seen.get(task, 0)
        seen[task] = k + 1
        ret = THRESHOLD * min(1.0, (k + 1) / (2 + sum(task.values)))
        for step in range(EPISODE_STEPS):
            if curriculum.step_updates:
                obs = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1)], dtype=np.float32)
                curriculum.step(task, obs, ret / EPISODE_STEPS, step == EPISODE_STEPS - 1)
        initial = np.array([starts.uniform(-1, 1), starts.uniform(-1, 1)], dtype=np.float32)
        curriculum.update(Episode(task, ret, EPISODE_STEPS, initial))
    return chosen


def check_curriculum_picklable(curriculum: EpisodeCurriculum) -> None:
    """A configured curriculum travels to the worker by pickling."""
    try:
        copy_ = pickle.loads(pickle.dumps(curriculum))
    except Exception as exc:
        raise _fail(f"{type(curriculum).__name__} does not pickle: {exc}") from None
    if type(copy_) is not type(curriculum):
        raise _fail("pickling changed the curriculum's type")


def check_curriculum_samples_tasks(curriculum: EpisodeCurriculum) -> None:
    """Every sample is a task of the setup, over a stream of episodes."""
    chosen = run_episodes(copy.deepcopy(curriculum))
    if len(chosen) != 200:
        raise _fail("sample() did not answer every episode")


def check_curriculum_deterministic(curriculum: EpisodeCurriculum) -> None:
    """The same setup (seed) and the same episodes give the same choices."""
    first = run_episodes(copy.deepcopy(curriculum), seed=3)
    second = run_episodes(copy.deepcopy(curriculum), seed=3)
    if first != second:
        at = next(i for i, (a, b) in enumerate(zip(first, second, strict=True)) if a != b)
        raise _fail(
            f"two runs with seed 3 chose differently at episode {at} "
            f"({first[at].label} vs {second[at].label}): seed every random source from "
            "setup.seed"
        )


def check_curriculum_summary_serialisable(curriculum: EpisodeCurriculum) -> None:
    """``summary()`` is JSON, after a stream of episodes."""
    started = copy.deepcopy(curriculum)
    run_episodes(started, episodes=50)
    try:
        json.dumps(dict(started.summary()))
    except (TypeError, ValueError) as exc:
        raise _fail(f"summary() is not JSON-serialisable: {exc}") from None


def check_curriculum_checks_the_space(curriculum: EpisodeCurriculum) -> None:
    """``check(space)`` accepts the setup's space (it is called before any training)."""
    curriculum.check(curriculum_setup().space)


def check_curriculum_on_a_box(curriculum: EpisodeCurriculum) -> None:
    """A :attr:`~acg_core.interfaces.EpisodeCurriculum.continuous` curriculum samples points
    inside ``setup.box`` (not a handful of them: at least 20 distinct in 200 episodes), the same
    points for the same seed. A curriculum that is not continuous passes (it is refused on a
    box without a grid before training)."""
    if not curriculum.continuous:
        return
    first = run_episodes(copy.deepcopy(curriculum), seed=3, box=True)
    if len(set(first)) < 20:
        raise _fail(
            f"on a box, sample() chose only {len(set(first))} distinct points in 200 episodes: "
            "a continuous curriculum samples any point of setup.box (setup.box.point(values))"
        )
    if run_episodes(copy.deepcopy(curriculum), seed=3, box=True) != first:
        raise _fail("on a box, two runs with seed 3 chose differently: seed from setup.seed")


#: every check, in the order ``acg plugins check`` runs them
CURRICULUM_CHECKS: tuple[Callable[[EpisodeCurriculum], None], ...] = (
    check_curriculum_picklable,
    check_curriculum_checks_the_space,
    check_curriculum_samples_tasks,
    check_curriculum_deterministic,
    check_curriculum_summary_serialisable,
    check_curriculum_on_a_box,
)


def check_curriculum(curriculum: EpisodeCurriculum) -> None:
    """Run every curriculum check; the first failure raises ``AssertionError``."""
    for check in CURRICULUM_CHECKS:
        check(curriculum)
