"""A goal env of the test package with everything of issue 22 at once (the whole test,
``tests/gym/test_env_package_whole.py``): importing it registers ``acg_testenvs/Goal-v0``.

``Goal``: a point on a line, kept within ``[-size / 2, size / 2]`` (``size`` an ``int`` make
keyword; any other type is refused, as :class:`~acg_testenvs.grid.Grid` does), moves by
:data:`STEP` times the action in [-1, 1] each step towards ``task.goal`` (a float attribute of
an attribute, as gymnasium-robotics' goal envs have). The observation is a ``Dict``
(``observation``: position and time, ``desired_goal``: the goal), so SB3 needs its
``MultiInputPolicy``; the reward is dense, ``-|goal - position|``; 10 steps. With
``render_mode="rgb_array"`` it draws a small frame (the goal green, the point white,
the time a red bar).

:class:`Record` writes what the unwrapped env received (``size`` and its type's name,
``task.goal``) to a file per env, so a test can read what the workers' envs got.
"""

from __future__ import annotations

import json
import tempfile
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

__all__ = ["HORIZON", "STEP", "Goal", "Record"]

STEP = 0.25  # m per step at full action
HORIZON = 10  # steps per episode
_LIMIT = 10.0  # the observation's bounds (m), the same for every size: transfers keep spaces


class GoalTask:
    """Where the goal is (m)."""

    def __init__(self) -> None:
        self.goal = 0.5


class Goal(gym.Env[dict[str, np.ndarray], np.ndarray]):
    """Reach ``task.goal`` on a line of ``size`` metres."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, size: int = 4, render_mode: str | None = None) -> None:
        if not isinstance(size, int) or isinstance(size, bool):
            raise ValueError(f"size must be an int, got {size!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"unknown render_mode {render_mode!r}")
        self.size = size
        self.task = GoalTask()
        self.render_mode = render_mode
        self.position = 0.0
        self.t = 0
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = gym.spaces.Dict(
            {
                "observation": gym.spaces.Box(-_LIMIT, _LIMIT, (2,), np.float32),
                "desired_goal": gym.spaces.Box(-_LIMIT, _LIMIT, (1,), np.float32),
            }
        )

    def _obs(self) -> dict[str, np.ndarray]:
        return {
            "observation": np.array([self.position, self.t / HORIZON], dtype=np.float32),
            "desired_goal": np.array([self.task.goal], dtype=np.float32),
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self.position = float(self.np_random.uniform(-0.1, 0.1))
        self.t = 0
        return self._obs(), {}

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        a = float(np.clip(np.asarray(action, dtype=float).reshape(-1)[0], -1.0, 1.0))
        half = self.size / 2
        self.position = float(np.clip(self.position + STEP * a, -half, half))
        self.t += 1
        distance = abs(self.task.goal - self.position)
        return self._obs(), -distance, False, False, {"distance": distance}

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        frame = np.zeros((16, 64, 3), np.uint8)
        half = self.size / 2

        def column(x: float) -> int:
            return int(np.clip((x + half) / (2 * half) * 63, 0, 63))

        frame[:, column(self.task.goal), 1] = 255
        frame[4:12, column(self.position), :] = 255
        frame[15, : 64 * self.t // HORIZON, 0] = 255  # time: no two frames of an episode alike
        return frame


class Record(gym.Wrapper):
    """Writes what the unwrapped env received (``size``, the name of its type, ``task.goal``)
    as JSON to a new file in ``folder``."""

    def __init__(self, env: gym.Env, folder: str = ".") -> None:
        super().__init__(env)
        u = env.unwrapped
        got = {"size": u.size, "size_type": type(u.size).__name__, "goal": u.task.goal}
        with tempfile.NamedTemporaryFile("w", dir=folder, suffix=".json", delete=False) as f:
            json.dump(got, f)


gym.register(id="acg_testenvs/Goal-v0", entry_point=Goal, max_episode_steps=HORIZON)
