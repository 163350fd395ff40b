"""The task-switching training environment of a curriculum method
(:class:`~acg_core.envs.curriculum.CurriculumEnvFactory` describes what it does). Imported when
one is made: it needs gymnasium.

The recipe is read through :class:`SwitchingRecipe`, the fields of a
:class:`~acg_core.envs.curriculum.CurriculumEnvFactory` the environment uses, so that this module
does not import the factory that imports it."""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Mapping
from typing import Any, Protocol, SupportsFloat

import gymnasium

from acg_core.envs.samples import SampledTasks
from acg_core.errors import CurriculumError
from acg_core.interfaces import (
    CurriculumSetup,
    EnvFactory,
    Episode,
    EpisodeCurriculum,
    ValueFunction,
)
from acg_core.seeding import derive_seed
from acg_core.task import Task, TaskSpace

__all__ = ["MAX_SAMPLES", "SwitchingRecipe", "TaskSwitchingEnv"]

#: how many environments of points off the grid a box's training environment keeps open (the
#: latest used; the others are closed and rebuilt if sampled again)
KEPT_POINTS = 4
#: how many sampled points ``curriculum_info`` records (the count of the rest is kept)
MAX_SAMPLES = 20_000


class SwitchingRecipe(Protocol):
    """What :class:`TaskSwitchingEnv` reads of its recipe (a
    :class:`~acg_core.envs.curriculum.CurriculumEnvFactory`): the method's name, each task's
    environment recipe, the solve threshold, the attempt's seed and the learner's name."""

    @property
    def method(self) -> str: ...

    @property
    def tasks(self) -> tuple[EnvFactory, ...]: ...

    @property
    def threshold(self) -> float: ...

    @property
    def seed(self) -> int: ...

    @property
    def learner(self) -> str: ...

    @property
    def task(self) -> Task: ...

    def factory(self, task: Task) -> EnvFactory: ...


class TaskSwitchingEnv(gymnasium.Env):
    """One environment per task; the curriculum chooses the task of every episode."""

    accepts_values = True

    def __init__(
        self, recipe: SwitchingRecipe, curriculum: EpisodeCurriculum, space: TaskSpace
    ) -> None:
        self.recipe = recipe
        self.curriculum = curriculum
        self.space = space
        self._factories = {f.task: f for f in recipe.tasks}
        self._envs: dict[Task, Any] = {}
        #: environments of points off the grid, least recently used first
        self._points: OrderedDict[Task, Any] = OrderedDict()
        #: environments built for points off the grid, and the seconds that took
        self.builds = 0
        self.build_seconds = 0.0
        self._first = recipe.tasks[0].task if recipe.tasks else recipe.task
        env = self._env(self._first, check=False)
        self.observation_space = env.observation_space
        self.action_space = env.action_space
        self.metadata = dict(getattr(env, "metadata", {}) or {})
        self._values: ValueFunction | None = None
        self._initial: Any = None  # the episode's first observation
        self._task: Task | None = None
        self._return = 0.0
        self._length = 0
        #: training steps and finished episodes per task label (a grid's tasks; on a box the
        #: episodes' points are :attr:`samples`)
        self.trained: dict[str, int] = {}
        self.episodes: dict[str, int] = {}
        #: on a box: every episode's point (values in dimension order) and its steps
        self.samples: list[list[float]] = []
        self.sample_steps: list[int] = []
        self._dropped = 0
        curriculum.start(
            CurriculumSetup(
                space=space,
                tasks=tuple(f.task for f in recipe.tasks),
                threshold=recipe.threshold,
                seed=derive_seed(recipe.seed, 0, f"curriculum:{recipe.method}"),
                observation_space=self.observation_space,
                action_space=self.action_space,
                box=space if space.is_box else None,
            )
        )

    # -- the tasks' environments -------------------------------------------------------
    def _env(self, task: Task, *, check: bool = True) -> Any:
        if task in self._envs:
            return self._envs[task]
        if task in self._points:
            self._points.move_to_end(task)
            return self._points[task]
        factory = self._factories.get(task)
        started = time.perf_counter()
        env = (factory or self.recipe.factory(task))()
        if check and (
            env.observation_space != self.observation_space or env.action_space != self.action_space
        ):
            env.close()
            raise CurriculumError(
                f"task {task.label}'s environment has other spaces than "
                f"{self._first.label}'s ({env.observation_space}, "
                f"{env.action_space}); a curriculum method needs tasks that share them"
            )
        env.reset(seed=derive_seed(self.recipe.seed, 0, f"env:{task.label}"))
        if factory is not None:
            self._envs[task] = env
            return env
        self.builds += 1
        self.build_seconds += time.perf_counter() - started
        self._points[task] = env
        while len(self._points) > KEPT_POINTS:
            _, old = self._points.popitem(last=False)
            old.close()
        return env

    def curriculum_info(self) -> dict[str, Any]:
        """What a learner may keep in its outcome's ``info``: training steps and finished
        episodes per task, and the curriculum's :meth:`~EpisodeCurriculum.summary`."""
        if not self.space.is_box:
            return {
                "curriculum": {
                    "trained": dict(self.trained),
                    "episodes": dict(self.episodes),
                    **self.curriculum.summary(),
                }
            }
        return {
            "curriculum": {
                "samples": SampledTasks(
                    self.space.names,
                    tuple(tuple(p) for p in self.samples),
                    tuple(self.sample_steps),
                    self._dropped,
                ).to_json(),
                "env_builds": self.builds,
                "env_build_seconds": round(self.build_seconds, 4),
                **self.curriculum.summary(),
            }
        }

    @property
    def current_task(self) -> Task | None:
        """The task of the episode under way (``None`` before the first reset)."""
        return self._task

    # -- gymnasium --------------------------------------------------------------------
    def accept_values(self, values: ValueFunction) -> None:
        self._values = values
        if self.curriculum.needs_values:
            self.curriculum.use_values(values)

    def reset(
        self, *, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        # ``seed`` (the learner's) is not used: the curriculum and every task's environment
        # are seeded from the attempt's seed when they are made.
        if self.curriculum.needs_values and self._values is None:
            raise CurriculumError(
                f"curriculum method '{self.recipe.method}' needs value estimates and learner "
                f"'{self.recipe.learner}' offers none (docs/curricula.md)"
            )
        task = self.curriculum.sample()
        env = self._env(task)
        self._task, self._return, self._length = task, 0.0, 0
        if self.space.is_box:
            if len(self.samples) < MAX_SAMPLES:
                self.samples.append(list(task.values))
                self.sample_steps.append(0)
            else:
                self._dropped += 1
        obs, info = env.reset()
        self._initial = obs
        return obs, {**info, "acg_task": task.label}

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        task = self._task
        if task is None:
            raise CurriculumError("step() before reset()")
        env = self._envs[task] if task in self._envs else self._points[task]
        obs, reward, terminated, truncated, info = env.step(action)
        self._return += float(reward)
        self._length += 1
        label = task.label
        boxed = self.space.is_box
        if not boxed:
            self.trained[label] = self.trained.get(label, 0) + 1
        elif self._dropped == 0:
            self.sample_steps[-1] += 1
        done = bool(terminated or truncated)
        if self.curriculum.step_updates:
            self.curriculum.step(task, obs, float(reward), done)
        if done:
            if not boxed:
                self.episodes[label] = self.episodes.get(label, 0) + 1
            self.curriculum.update(Episode(task, self._return, self._length, self._initial))
        return obs, reward, terminated, truncated, {**info, "acg_task": label}

    def close(self) -> None:
        for env in (*self._envs.values(), *self._points.values()):
            env.close()
        self._envs.clear()
        self._points.clear()
