"""A researcher's own environment package, as acg sees one installed from PyPI: importing it
registers ``my_envs/Reach-v0`` with gymnasium (as ``import gymnasium_robotics`` or ``import
ale_py`` do theirs).

``Reach``: a point on a line starts near 0 and moves by ``speed`` (a ``gymnasium.make``
keyword, m per step at full action) times the action in [-1, 1] towards ``goal`` (an
attribute, m); observation ``[position, goal]``, reward ``-|goal - position|`` per step, 50
steps. A farther goal takes more steps to reach and costs more on the way.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["Reach"]


class Reach(gym.Env[np.ndarray, np.ndarray]):
    """Reach ``goal`` on a line at ``speed`` per step."""

    def __init__(self, speed: float = 0.1, render_mode: str | None = None) -> None:
        self.speed = float(speed)
        self.goal = 1.0
        self.position = 0.0
        self.render_mode = render_mode
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = gym.spaces.Box(-5.0, 5.0, (2,), np.float32)

    def _obs(self) -> np.ndarray:
        return np.array([self.position, self.goal], dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.position = float(self.np_random.uniform(-0.05, 0.05))
        return self._obs(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = float(np.clip(np.asarray(action, dtype=float).reshape(-1)[0], -1.0, 1.0))
        self.position = float(np.clip(self.position + self.speed * a, -5.0, 5.0))
        return self._obs(), -abs(self.goal - self.position), False, False, {}


gym.register(id="my_envs/Reach-v0", entry_point=Reach, max_episode_steps=50)
