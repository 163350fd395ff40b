"""Small environments with a ``Dict`` and an image observation, and their simulators, for the
tests of issue 22, item 4 (``tests/sb3/test_observations.py``, ``tests/batched/``). Module-level
classes, so that an :class:`EnvFactory` built from them pickles."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from acg_core.interfaces import EnvFactory, Simulator
from acg_core.task import Task

__all__ = [
    "SIDE",
    "GoalEnv",
    "GoalSimulator",
    "ImageEnv",
    "ImageSimulator",
    "goal_factory",
    "image_factory",
]

SIDE = 36  # the smallest image SB3's default NatureCNN takes


class GoalEnv(gym.Env):
    """A point that moves towards a goal: ``{"position": Box(2), "goal": Box(2)}``; the goal
    lies at ``goal_scale`` times a fixed direction; ``nan_at``: the goal turns NaN then."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(
        self,
        goal_scale: float = 0.5,
        steps: int = 20,
        nan_at: int = -1,
        render_mode: str | None = None,
    ) -> None:
        self.render_mode = render_mode
        box = gym.spaces.Box(-2.0, 2.0, (2,), np.float32)
        self.observation_space = gym.spaces.Dict({"position": box, "goal": box})
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.goal_scale = goal_scale  # read at every reset (a parametriser may set it)
        self.goal = np.array([goal_scale, -goal_scale], np.float32)
        self.steps, self.nan_at = steps, nan_at
        self.t, self.pos = 0, np.zeros(2, np.float32)

    def _obs(self) -> dict[str, np.ndarray]:
        goal = self.goal.copy()
        if self.t == self.nan_at:
            goal[1] = np.nan
        return {"position": self.pos.copy(), "goal": goal}

    def reset(self, *, seed: int | None = None, options: Any = None):
        super().reset(seed=seed)
        self.goal = np.array([self.goal_scale, -self.goal_scale], np.float32)
        self.t, self.pos = 0, self.np_random.uniform(-0.1, 0.1, 2).astype(np.float32)
        return self._obs(), {}

    def step(self, action: Any):
        self.t += 1
        self.pos = np.clip(self.pos + 0.1 * np.asarray(action, np.float32), -2, 2)
        reward = -float(np.linalg.norm(self.pos - self.goal))
        return self._obs(), reward, False, self.t >= self.steps, {}


class ImageEnv(gym.Env):
    """A ``SIDE`` x ``SIDE`` x 3 ``uint8`` image whose brightness is the state; a 1-d action."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, level: float = 0.5, steps: int = 10, render_mode: str | None = None) -> None:
        self.render_mode = render_mode
        self.observation_space = gym.spaces.Box(0, 255, (SIDE, SIDE, 3), np.uint8)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.level, self.steps, self.t, self.x = level, steps, 0, 0.0

    def _obs(self) -> np.ndarray:
        return np.full((SIDE, SIDE, 3), int(127 + 100 * self.x), np.uint8)

    def reset(self, *, seed: int | None = None, options: Any = None):
        super().reset(seed=seed)
        self.t, self.x = 0, float(self.np_random.uniform(-0.1, 0.1))
        return self._obs(), {}

    def step(self, action: Any):
        self.t += 1
        self.x = float(np.clip(self.x + 0.1 * float(np.asarray(action).reshape(-1)[0]), -1, 1))
        return self._obs(), -abs(self.x - self.level), False, self.t >= self.steps, {}


class GoalSimulator(Simulator):
    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> gym.Env:
        return GoalEnv(float(physics.get("goal_scale", 0.5)), nan_at=int(physics.get("nan", -1)))


class ImageSimulator(Simulator):
    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> gym.Env:
        return ImageEnv(float(physics.get("level", 0.5)))


def goal_factory(goal_scale: float = 0.5, nan: int = -1) -> EnvFactory:
    physics = {"goal_scale": goal_scale, "nan": nan}
    return EnvFactory(GoalSimulator(), Task.of({"goal_scale": goal_scale}), physics)


def image_factory(level: float = 0.5) -> EnvFactory:
    return EnvFactory(ImageSimulator(), Task.of({"level": level}), {"level": level})
