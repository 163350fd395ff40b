"""CURROT's 2-D contextual point mass (Klink et al., ICML 2022) as a gymnasium env.

Importing this module registers ``acg_teachers/ContextualPointMass-v0`` (100 steps an episode,
as the reference registers ``ContextualPointMass2D-v1``), so a config makes it a task family
with ``[parametriser] name = "gymnasium"`` and ``imports = ["acg_teachers.point_mass"]``
(``examples/point_mass.toml``, docs/teachers.md "The point mass").

A point at ``(x, y)`` starts at ``(0, 3)`` above a wall at ``y = 0`` and should reach the goal
``(0, -3)`` below it, through a gate in the wall. The context is the gate's centre
``gate_position`` (``[-4, 4]``) and its width ``gate_width`` (``[0.5, 8]``): constructor
keywords and attributes of the unwrapped env, which the gymnasium parametriser may set either
way. Written from a reading of ``psclklnk/currot``'s
``deep_sprl/environments/contextual_point_mass.py`` (with ``contextual_point_mass_2d.py``'s
friction 0):

* the state is ``(x, dx, y, dy)``, clipped to ``x, y`` in ``[-4, 4]``; the action an
  acceleration command in ``[-10, 10]^2``;
* one step is ``substeps = 10`` Euler steps of ``dt = 0.01``: ``pos += dt * vel``,
  ``vel += dt * (1.5 * action - friction * vel + noise)``, the noise Gaussian with standard
  deviation 0.05 per coordinate and sub-step (the reference draws it from numpy's global
  generator; here from the env's seeded ``np_random``);
* a sub-step that crosses ``y = 0`` at ``x_crit`` (linear interpolation) with
  ``|x_crit - gate_position| > gate_width / 2`` is a crash: the state becomes
  ``(x_crit, 0, 0, 0)``, the remaining sub-steps are skipped and the episode terminates;
* the reward is ``exp(-0.6 * |goal - pos|)``; ``info["success"]`` is ``|goal - pos| < 0.25``.
  Reaching the goal does not end the episode.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium import spaces

__all__ = ["ENV_ID", "ContextualPointMass", "register"]

ENV_ID = "acg_teachers/ContextualPointMass-v0"
#: the reference's context bounds (``PointMass2DExperiment.LOWER/UPPER_CONTEXT_BOUNDS``)
GATE_POSITION_RANGE = (-4.0, 4.0)
GATE_WIDTH_RANGE = (0.5, 8.0)


class ContextualPointMass(gymnasium.Env[np.ndarray, np.ndarray]):
    """The point mass behind a wall with a gate.

    :param gate_position: the gate's centre on the wall (``x``), default 0.
    :param gate_width: the gate's width, default 2 (the reference's default context).
    :param friction: the velocity damping (the 2-D experiment's 0).
    :param noise_std: the acceleration noise's standard deviation per sub-step (0.05).
    :param render_mode: ``"rgb_array"`` or ``None``.
    :param render_size: the frame's side in pixels.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012 (gymnasium's)

    dt = 0.01
    substeps = 10
    action_gain = 1.5
    max_action = 10.0
    arena = 4.0
    start = (0.0, 0.0, 3.0, 0.0)
    goal = (0.0, -3.0)
    reward_scale = 0.6
    success_radius = 0.25

    def __init__(
        self,
        gate_position: float = 0.0,
        gate_width: float = 2.0,
        friction: float = 0.0,
        noise_std: float = 0.05,
        render_mode: str | None = None,
        render_size: int = 128,
    ) -> None:
        self.gate_position = float(gate_position)
        self.gate_width = float(gate_width)
        self.friction = float(friction)
        self.noise_std = float(noise_std)
        self.render_mode = render_mode
        self.render_size = int(render_size)
        a, inf = self.arena, np.inf
        self.action_space = spaces.Box(-self.max_action, self.max_action, (2,), np.float64)
        self._low, self._high = np.array([-a, -inf, -a, -inf]), np.array([a, inf, a, inf])
        self.observation_space = spaces.Box(self._low, self._high, dtype=np.float64)
        self._state = np.array(self.start, dtype=np.float64)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._state = np.array(self.start, dtype=np.float64)
        return self._state.copy(), {}

    def _substep(self, state: np.ndarray, action: np.ndarray) -> tuple[np.ndarray, bool]:
        noise = self.np_random.normal(0.0, self.noise_std, 2)
        derivative = np.empty(4)
        derivative[0::2] = state[1::2]
        derivative[1::2] = self.action_gain * action - self.friction * state[1::2] + noise
        new = np.clip(state + self.dt * derivative, self._low, self._high)
        if (state[2] >= 0.0 > new[2]) or (state[2] <= 0.0 < new[2]):
            alpha = -state[2] / (new[2] - state[2])
            x_crit = alpha * new[0] + (1.0 - alpha) * state[0]
            if abs(x_crit - self.gate_position) > 0.5 * self.gate_width:
                return np.array([x_crit, 0.0, 0.0, 0.0]), True
        return new, False

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        act = np.clip(np.asarray(action, dtype=np.float64), -self.max_action, self.max_action)
        state, crash = self._state, False
        for _ in range(self.substeps):
            state, crash = self._substep(state, act)
            if crash:
                break
        self._state = state
        distance = float(np.linalg.norm(np.asarray(self.goal) - state[0::2]))
        reward = float(np.exp(-self.reward_scale * distance))
        info = {"success": distance < self.success_radius, "distance": distance, "crash": crash}
        return state.copy(), reward, crash, False, info

    def render(self) -> np.ndarray | None:
        """An ``rgb_array`` frame: the wall (black) with its gate, the goal (red cross), the
        point (blue disc); ``None`` without ``render_mode = "rgb_array"``."""
        if self.render_mode != "rgb_array":
            return None
        size = self.render_size
        frame = np.full((size, size, 3), 255, dtype=np.uint8)
        scale = size / (2 * self.arena)

        def pixel(v: float) -> int:
            return int(np.clip((v + self.arena) * scale, 0, size - 1))

        wall_row = size - 1 - pixel(0.0)
        half = max(1, size // 64)
        lo, hi = (
            pixel(self.gate_position - 0.5 * self.gate_width),
            pixel(self.gate_position + 0.5 * self.gate_width),
        )
        rows = slice(max(0, wall_row - half), wall_row + half + 1)
        frame[rows, :lo] = 0
        frame[rows, hi + 1 :] = 0
        gx, gy = pixel(self.goal[0]), size - 1 - pixel(self.goal[1])
        arm = max(2, size // 40)
        for d in range(-arm, arm + 1):
            for px, py in ((gx + d, gy + d), (gx + d, gy - d)):
                if 0 <= px < size and 0 <= py < size:
                    frame[py, px] = (255, 0, 0)
        px, py = pixel(self._state[0]), size - 1 - pixel(self._state[2])
        yy, xx = np.ogrid[:size, :size]
        radius = max(2, size // 40)
        frame[(xx - px) ** 2 + (yy - py) ** 2 <= radius**2] = (0, 0, 200)
        return frame


def register() -> None:
    """Register :data:`ENV_ID` (once; importing the module does it)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point=f"{__name__}:ContextualPointMass",
            max_episode_steps=100,
        )


register()
