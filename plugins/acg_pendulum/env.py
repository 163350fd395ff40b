"""The gymnasium environment ``acg/DoubleInvertedPendulum-v0``, the same on every backend.

Everything a learner sees -- observation, action, reward, termination, reset distribution --
is computed here from the backend's joint state, so MuJoCo and PyBullet can differ only in
how they integrate the dynamics. A backend (:mod:`acg_pendulum.mujoco_backend`,
:mod:`acg_pendulum.pybullet_backend`) only builds the model, sets and reads the joint state
``q = (x, θ1, θ2)``, applies the cart force for some timesteps and renders.

Observation (8 floats, ``float64``), gymnasium's ``InvertedDoublePendulum-v5`` layout without
its solver-specific constraint force::

    [x, sin θ1, sin θ2, cos θ1, cos θ2, ẋ, θ̇1, θ̇2]      velocities clipped to [-10, 10]

followed, with ``context=[names]``, by those constants' values (:mod:`acg_pendulum.context`).

``θ1`` is the lower pole's angle from vertical, ``θ2`` the upper pole's angle relative to the
lower one (hinge2). Action: ``Box(-1, 1, (1,), float32)``, the cart force is
``motor_force · clip(a, -1, 1)``.

Reward (gymnasium's, evaluated at the tip height rescaled to a 1.2 m pendulum,
``ŷ = 1.2 · y_tip / (L1 + L2)``)::

    reward = healthy_reward · [not terminated]
             − (0.01 · x_tip² + (ŷ − 2)²)                      distance_penalty
             − (velocity_weight1 · θ̇1² + velocity_weight2 · θ̇2²)  velocity_penalty
    terminated = ŷ ≤ 1

so the best step reward (upright at the rail's centre) is ``healthy_reward − 0.64`` on every
task, and one threshold means the same for every pole length.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from acg_core.errors import OptionError, check_options

from .constants import (
    DEFAULT_PRESET,
    PENALTY_HEIGHT,
    REFERENCE_HEIGHT,
    TERMINATION_HEIGHT,
    resolve_constants,
)
from .context import check_context, context_bounds, context_values

__all__ = [
    "BACKENDS",
    "BACKEND_OPTIONS",
    "ENV_ID",
    "OBSERVATION_NAMES",
    "Backend",
    "DoubleInvertedPendulumEnv",
]

ENV_ID = "acg/DoubleInvertedPendulum-v0"
OBSERVATION_NAMES = (
    "x",
    "sin_theta1",
    "sin_theta2",
    "cos_theta1",
    "cos_theta2",
    "x_dot",
    "theta1_dot",
    "theta2_dot",
)
_VELOCITY_CLIP = 10.0


class Backend(Protocol):
    """What the environment needs from a physics engine."""

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Put the joints at ``qpos = (x, θ1, θ2)`` with velocities ``qvel``."""

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The joint positions and velocities, as new arrays."""

    def step(self, force: float, substeps: int) -> None:
        """Apply ``force`` (N) to the cart for ``substeps`` physics timesteps."""

    def tip(self) -> tuple[float, float]:
        """World ``(x, z)`` of the upper pole's free end, from the engine's kinematics."""

    def render(self, width: int, height: int) -> np.ndarray:
        """An ``(height, width, 3)`` ``uint8`` image."""

    def close(self) -> None:
        """Release the engine's resources; idempotent."""


def _mujoco(constants: dict[str, Any], **options: Any) -> Backend:
    from .mujoco_backend import MujocoBackend

    return MujocoBackend(constants, **options)


def _pybullet(constants: dict[str, Any], **options: Any) -> Backend:
    from .pybullet_backend import PybulletBackend

    return PybulletBackend(constants, **options)


def _mjx(constants: dict[str, Any], **options: Any) -> Backend:
    from .mjx_backend import MjxBackend

    return MjxBackend(constants, **options)


#: backend name -> ``factory(constants, **backend_options)``
BACKENDS: dict[str, Callable[..., Backend]] = {
    "mujoco": _mujoco,
    "pybullet": _pybullet,
    "mjx": _mjx,
}
#: backend name -> the ``backend_options`` it accepts
BACKEND_OPTIONS: dict[str, tuple[str, ...]] = {
    "mujoco": ("integrator",),
    "pybullet": ("solver_iterations",),
    "mjx": ("integrator",),
}


class DoubleInvertedPendulumEnv(gym.Env):
    """A cart on a rail with two poles, for any pole lengths, on MuJoCo, PyBullet or MJX.

    :param backend: ``"mujoco"``, ``"pybullet"`` or ``"mjx"`` (MuJoCo's model on
        ``mujoco.mjx``; its functional form through :meth:`functional`).
    :param render_mode: ``None`` or ``"rgb_array"``.
    :param preset: ``"roboschool"`` (default) or ``"gymnasium"``: where the constants not given
        come from (see :mod:`acg_pendulum.constants`).
    :param backend_options: engine-specific settings, e.g. ``{"integrator": "RK4"}`` for MuJoCo.
    :param render_width: image width in pixels (default 480).
    :param render_height: image height in pixels (default 480).
    :param context: names of constants whose values are appended to every observation, in
        this order (default none); the observation space is extended by their declared ranges.
    :param constants: any constant of :data:`acg_pendulum.constants.PARAMETERS`
        (``length1``, ``length2``, ``pole_mass``, ``motor_force``, ``timestep``, ...).
    :raises OptionError: for an unknown backend or constant, or a value out of range.
    """

    # gymnasium.Env declares metadata an instance attribute, so mypy refuses a ClassVar here
    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 61}  # noqa: RUF012

    def __init__(
        self,
        backend: str = "mujoco",
        render_mode: str | None = None,
        *,
        preset: str | None = None,
        backend_options: dict[str, Any] | None = None,
        render_width: int = 480,
        render_height: int = 480,
        context: Sequence[str] | None = None,
        **constants: Any,
    ) -> None:
        if not isinstance(backend, str) or backend not in BACKENDS:
            raise OptionError(
                "unknown backend", key="backend", value=backend, accepted=", ".join(BACKENDS)
            )
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise OptionError(
                "unsupported render mode",
                key="render_mode",
                value=render_mode,
                accepted="None, " + ", ".join(self.metadata["render_modes"]),
            )
        self.constants = resolve_constants(preset or DEFAULT_PRESET, **constants)
        self.backend_name = backend
        self.render_mode = render_mode
        self.render_width, self.render_height = int(render_width), int(render_height)
        c = self.constants
        self.height = float(c["length1"] + c["length2"])
        self.dt = float(c["timestep"] * c["frame_skip"])
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.dt))}
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.context = check_context(context)
        self._context = context_values(c, self.context)
        low, high = context_bounds(self.context)
        self.observation_space = spaces.Box(
            np.concatenate([np.full(8, -np.inf), low]),
            np.concatenate([np.full(8, np.inf), high]),
            dtype=np.float64,
        )
        options = dict(backend_options or {})
        check_options(options, BACKEND_OPTIONS[backend], plugin=backend)
        self._sim: Backend | None = BACKENDS[backend](c, **options)
        self._steps = 0

    # -- gymnasium API -----------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode near upright: uniform noise of ±``reset_noise`` on the cart
        position and both angles, normal noise of ``reset_velocity_noise`` on the velocities."""
        super().reset(seed=seed)
        c = self.constants
        qpos = self.np_random.uniform(-c["reset_noise"], c["reset_noise"], size=3)
        qvel = self.np_random.standard_normal(3) * c["reset_velocity_noise"]
        self.sim.set_state(qpos, qvel)
        self._steps = 0
        return self._observation(), {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        c = self.constants
        self.sim.step(c["motor_force"] * a, int(c["frame_skip"]))
        self._steps += 1
        obs = self._observation()
        reward, terminated, info = self.reward()
        truncated = self._steps >= c["episode_steps"] and not terminated
        return obs, reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        return self.sim.render(self.render_width, self.render_height)

    def close(self) -> None:
        if self._sim is not None:
            self._sim.close()
            self._sim = None

    # -- what the env computes, the same for every backend -----------------------------------
    @property
    def sim(self) -> Backend:
        """The physics backend (raises once the environment is closed)."""
        if self._sim is None:
            raise RuntimeError("the environment is closed")
        return self._sim

    def functional(self) -> Any:
        """The task's dynamics as pure JAX functions
        (:class:`acg_core.functional.FunctionalEnv`) when the backend has them (``mjx``),
        else ``None``. The same observation (the context included), reward, termination and
        reset noise as this env; truncation after ``episode_steps`` is the caller's."""
        offer = getattr(self.sim, "functional", None)
        return offer(self.context) if callable(offer) else None

    def set_state(self, qpos: Any, qvel: Any) -> np.ndarray:
        """Put the pendulum in joint state ``(x, θ1, θ2)``, ``(ẋ, θ̇1, θ̇2)``; returns the
        observation. For tests and controllers that start from a chosen state."""
        self.sim.set_state(np.asarray(qpos, dtype=np.float64), np.asarray(qvel, dtype=np.float64))
        return self._observation()

    def reward(self) -> tuple[float, bool, dict[str, float]]:
        """``(reward, terminated, info)`` for the current state (formula in the module doc)."""
        c = self.constants
        qpos, qvel = self.sim.get_state()
        x_tip, y_tip = self.sim.tip()
        y_hat = REFERENCE_HEIGHT * y_tip / self.height
        finite = bool(np.all(np.isfinite(qpos)) and np.all(np.isfinite(qvel)))
        terminated = bool(not finite or y_hat <= TERMINATION_HEIGHT)
        distance = 0.01 * x_tip**2 + (y_hat - PENALTY_HEIGHT) ** 2
        velocity = c["velocity_weight1"] * qvel[1] ** 2 + c["velocity_weight2"] * qvel[2] ** 2
        survive = c["healthy_reward"] * float(not terminated)
        reward = float(survive - distance - velocity) if finite else 0.0
        info = {
            "reward_survive": float(survive),
            "distance_penalty": -float(distance),
            "velocity_penalty": -float(velocity),
            "x_tip": float(x_tip),
            "y_tip": float(y_tip),
            "tip_height_fraction": float(y_tip / self.height),
        }
        return reward, terminated, info

    def _observation(self) -> np.ndarray:
        qpos, qvel = self.sim.get_state()
        return np.concatenate(
            [
                qpos[:1],
                np.sin(qpos[1:]),
                np.cos(qpos[1:]),
                np.clip(qvel, -_VELOCITY_CLIP, _VELOCITY_CLIP),
                self._context,
            ]
        ).astype(np.float64)
