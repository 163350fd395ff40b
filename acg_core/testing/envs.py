"""Small, fast ``gymnasium`` environments for contract tests and dry runs.

:class:`PointMassEnv` is a 1-D point mass pushed by a bounded force towards the origin. It is a
real continuous-control problem (a linear policy solves it), cheap enough to train an SB3 agent
on for a few hundred steps in a contract test. With ``discrete=True`` the force is one of
-1, 0, +1 (``Discrete(3)``), for learners that act in discrete action spaces (DQN).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["PointMassEnv"]


class PointMassEnv(gym.Env):
    """A point mass on a line; reward ``1 - x**2 - 0.01 a**2`` per step, 100 steps.

    :param mass: the mass (a task parameter may scale it).
    :param dt: integration step in seconds.
    :param max_steps: episode length (truncation).
    :param render_mode: ``"rgb_array"`` gives a 32x64 image of the mass's position.
    :param discrete: actions ``0, 1, 2`` push with force -1, 0, +1 instead of a ``Box`` force.
    """

    # gymnasium.Env declares metadata an instance attribute, so mypy refuses a ClassVar here
    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 20}  # noqa: RUF012

    def __init__(
        self,
        mass: float = 1.0,
        dt: float = 0.05,
        max_steps: int = 100,
        render_mode: str | None = None,
        discrete: bool = False,
    ) -> None:
        self.mass, self.dt, self.max_steps = float(mass), float(dt), int(max_steps)
        self.render_mode = render_mode
        self.discrete = bool(discrete)
        self.observation_space = gym.spaces.Box(-5.0, 5.0, shape=(2,), dtype=np.float32)
        self.action_space: gym.spaces.Space[Any] = (
            gym.spaces.Discrete(3)
            if self.discrete
            else gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        )
        self._state = np.zeros(2)
        self._steps = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._state = self.np_random.uniform(-1.0, 1.0, size=2)
        self._steps = 0
        return self._state.astype(np.float32), {}

    def step(self, action):
        force = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        if self.discrete:
            force = float(int(np.asarray(action).reshape(-1)[0]) - 1)
        x, v = self._state
        v = v + self.dt * force / self.mass
        x = x + self.dt * v
        self._state = np.array([np.clip(x, -5, 5), np.clip(v, -5, 5)])
        self._steps += 1
        reward_position = 1.0 - float(x * x)
        reward_control = -0.01 * force * force
        info = {"reward_position": reward_position, "reward_control": reward_control}
        return (
            self._state.astype(np.float32),
            reward_position + reward_control,
            False,
            self._steps >= self.max_steps,
            info,
        )

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        image = np.zeros((32, 64, 3), dtype=np.uint8)
        col = int(np.clip((self._state[0] + 5) / 10 * 63, 0, 63))
        image[:, col] = 255
        return image
