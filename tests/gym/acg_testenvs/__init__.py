"""A tiny environment package, as a researcher's own would be (the tests of the ``gymnasium``
parametriser's ``imports`` and ``wrappers``): importing it registers ``acg_testenvs/Reach-v0``.

``Reach``: a point on a line moves towards a goal at 1.0, by ``speed`` (a make keyword) times
the action in [-1, 1] each step; observation ``[position, goal]``, reward ``-|goal - position|``,
20 steps. Its attribute ``goal`` is a float, so both ways of setting a parameter reach it; the
package registers a derivation (``steps_needed = goal / speed``) as it is imported, as an env
package may.

:mod:`acg_testenvs.wrappers` holds the wrappers, :mod:`acg_testenvs.broken` fails to import.
Found by subprocesses and workers because the tests put ``tests/gym`` on ``PYTHONPATH``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from acg_gym import register_derivation

__all__ = ["Reach"]


class Reach(gym.Env[np.ndarray, np.ndarray]):
    """Reach a goal on a line; ``speed`` (m per step at full action) is a make keyword."""

    def __init__(self, speed: float = 0.1, render_mode: str | None = None) -> None:
        self.speed = float(speed)
        self.goal = 1.0
        self.steps_needed = self.goal / self.speed
        self.render_mode = render_mode
        self.position = 0.0
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = gym.spaces.Box(-10.0, 10.0, (2,), np.float32)

    def _obs(self) -> np.ndarray:
        return np.array([self.position, self.goal], dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.position = float(self.np_random.uniform(-0.1, 0.1))
        return self._obs(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = float(np.clip(np.asarray(action, dtype=float).reshape(-1)[0], -1.0, 1.0))
        self.position = float(np.clip(self.position + self.speed * a, -10.0, 10.0))
        return self._obs(), -abs(self.goal - self.position), False, False, {}


gym.register(id="acg_testenvs/Reach-v0", entry_point=Reach, max_episode_steps=20)


def _steps_needed(env: Reach) -> None:
    env.steps_needed = env.goal / env.speed


register_derivation("acg_testenvs/Reach-v0", _steps_needed)
