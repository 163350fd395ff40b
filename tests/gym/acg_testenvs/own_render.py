"""An env whose constructor refuses ``render_mode=None`` and defaults to ``"rgb_array"``, as
panda-gym's do (``ValueError: The 'render' argument is must be in {'rgb_array', 'human'}``):
importing this module registers ``acg_testenvs/OwnRender-v0``."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

__all__ = ["OwnRender"]


class OwnRender(gym.Env[np.ndarray, np.ndarray]):
    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"]}

    def __init__(self, render_mode: str | None = "rgb_array") -> None:
        if render_mode not in self.metadata["render_modes"]:
            raise ValueError("The 'render' argument is must be in {'rgb_array', 'human'}")
        self.render_mode = render_mode
        self.gain = 1.0
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return np.zeros(1, np.float32), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        return (
            np.zeros(1, np.float32),
            -abs(float(np.asarray(action).reshape(-1)[0])),
            False,
            False,
            {},
        )

    def render(self) -> np.ndarray:
        return np.zeros((8, 8, 3), np.uint8)


gym.register(id="acg_testenvs/OwnRender-v0", entry_point=OwnRender, max_episode_steps=10)
