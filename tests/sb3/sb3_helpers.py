"""Fixtures shared by the SB3 learner tests: tiny simulators and a recording environment.

Every simulator here is a module-level class, so an :class:`EnvFactory` built from it pickles
(the engine sends learners and factories to worker processes).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

from acg_core.interfaces import AttemptSpec, EnvFactory, Simulator
from acg_core.task import Task
from acg_core.testing.envs import PointMassEnv

__all__ = [
    "ACTIONS",
    "GymSimulator",
    "PointMassSimulator",
    "RecordingSimulator",
    "idp_factory",
    "point_factory",
    "spec",
]

#: (env id, observation, action) of every step of every RecordingSimulator env, in order.
ACTIONS: list[tuple[int, np.ndarray, np.ndarray]] = []


class PointMassSimulator(Simulator):
    """The core's point mass, with the task's ``mass``, ``max_steps`` and ``discrete``."""

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> gym.Env:
        return PointMassEnv(
            mass=float(physics.get("mass", 1.0)),
            max_steps=int(physics.get("max_steps", 50)),
            render_mode=render_mode,
            discrete=bool(physics.get("discrete", False)),
        )


class _Recorder(gym.Wrapper):
    _next_id = 0

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        _Recorder._next_id += 1
        self.env_id = _Recorder._next_id
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self._obs = np.array(obs)
        return obs, info

    def step(self, action):
        ACTIONS.append((self.env_id, self._obs, np.array(action, dtype=np.float64).reshape(-1)))
        obs, *rest = self.env.step(action)
        self._obs = np.array(obs)
        return (obs, *rest)


class RecordingSimulator(PointMassSimulator):
    """A point mass whose environments record every (observation, action) into ACTIONS."""

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> gym.Env:
        return _Recorder(super().make_env(physics, render_mode=render_mode))


class GymSimulator(Simulator):
    """Any registered gymnasium id with keyword arguments from ``physics``."""

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> gym.Env:
        kwargs = {k: v for k, v in physics.items() if k != "id"}
        return gym.make(str(physics["id"]), render_mode=render_mode, **kwargs)


def point_factory(
    mass: float = 1.0, max_steps: int = 50, *, record: bool = False, discrete: bool = False
) -> EnvFactory:
    sim = RecordingSimulator() if record else PointMassSimulator()
    physics = {"mass": mass, "max_steps": max_steps, "discrete": discrete}
    return EnvFactory(sim, Task.of({"mass": mass}), physics)


def idp_factory() -> EnvFactory:
    return EnvFactory(GymSimulator(), Task.of({"id": 0.0}), {"id": "InvertedDoublePendulum-v5"})


def spec(
    tmp_path: Any,
    name: str = "policy",
    *,
    budget: int = 300,
    threshold: float = 1e9,
    seed: int = 0,
    prior: str | None = None,
    mass: float = 1.0,
) -> AttemptSpec:
    return AttemptSpec(
        task=Task.of({"mass": mass}),
        budget=budget,
        seed=seed,
        threshold=threshold,
        policy_path=str(tmp_path / name),
        prior_policy=prior,
        prior_task=None if prior is None else Task.of({"mass": mass}),
    )
