"""An env of the test package whose task parameters are not all floats (the tests of the
``gymnasium`` parametriser's ``type = "int"`` and ``type = "choice"`` and of dotted paths):
importing it registers ``acg_testenvs/Grid-v0``.

``Grid``: a point walks a line of ``size`` cells (an ``int`` make keyword; any other type is
refused, as an env that indexes arrays with it would fail), laid out as ``layout`` (a string
keyword, one of :data:`LAYOUTS`), with ``config`` a dict keyword (``lanes_count``, an ``int``,
and ``speed``) as highway-env's is, and ``task`` an object attribute (``task.goal_steps``, an
``int``, and ``task.distance_threshold``) as gymnasium-robotics' goal envs have. The reward is
always 0, so every task is solved at once: the tests are about what reaches the env.

:class:`Record` writes what the env received (values and their JSON types) to a file per env,
so a test can read what the workers' envs got.
"""

from __future__ import annotations

import json
import tempfile
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["LAYOUTS", "Grid", "Record"]

LAYOUTS = ("open", "maze", "rooms")


class GoalTask:
    """The goal of a grid: how many steps count as reaching it and how near is near."""

    def __init__(self) -> None:
        self.goal_steps = 3
        self.distance_threshold = 0.5


class Grid(gym.Env[np.ndarray, np.ndarray]):
    """A line of ``size`` cells; ``layout`` and ``config`` only recorded."""

    def __init__(
        self,
        size: int = 5,
        layout: str = "open",
        config: dict[str, Any] | None = None,
        render_mode: str | None = None,
    ) -> None:
        if not isinstance(size, int) or isinstance(size, bool):
            raise ValueError(f"size must be an int, got {size!r}")
        if layout not in LAYOUTS:
            raise ValueError(f"unknown layout {layout!r}")
        self.size = size
        self.layout = layout
        self.config = {"lanes_count": 2, "speed": 1.0, **(config or {})}
        if not isinstance(self.config["lanes_count"], int):
            raise ValueError(f"lanes_count must be an int, got {self.config['lanes_count']!r}")
        self.task = GoalTask()
        self.render_mode = render_mode
        self.position = 0
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = gym.spaces.Box(0.0, 1.0, (2,), np.float32)

    def _obs(self) -> np.ndarray:
        return np.array([self.position / self.size, 0.5], dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.position = 0
        return self._obs(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        move = 1 if float(np.asarray(action).reshape(-1)[0]) > 0 else 0
        self.position = min(self.position + move, self.size - 1)
        return self._obs(), 0.0, False, False, {}


class Record(gym.Wrapper):
    """Writes what the unwrapped env received (``size``, ``layout``, ``config``,
    ``task.goal_steps``, ``task.distance_threshold``) as JSON to a new file in ``folder``."""

    def __init__(self, env: gym.Env, folder: str = ".") -> None:
        super().__init__(env)
        u = env.unwrapped
        got = {
            "size": u.size,
            "layout": u.layout,
            "config": u.config,
            "goal_steps": u.task.goal_steps,
            "distance_threshold": u.task.distance_threshold,
        }
        with tempfile.NamedTemporaryFile("w", dir=folder, suffix=".json", delete=False) as f:
            json.dump(got, f)


gym.register(id="acg_testenvs/Grid-v0", entry_point=Grid, max_episode_steps=10)
