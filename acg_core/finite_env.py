"""Environments whose observations and rewards are checked to be finite.

A simulator that emits NaN or inf makes a learner train on garbage (or crash deep inside
torch); :class:`FiniteEnv` wraps every environment the engine hands to a learner
(:class:`~acg_core.interfaces.EnvFactory`) and raises :class:`NonFiniteObservation` at the first
non-finite observation or reward, naming the simulator, the task and the step. The attempt
then ends with that error and the run fails naming it. Imported when an environment is made
(it needs gymnasium).
"""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium
import numpy as np

from acg_core.errors import NonFiniteObservation

__all__ = ["FiniteEnv", "NonFiniteObservation", "is_finite_observation"]


def is_finite_observation(value: Any) -> bool:
    """Whether every float in an observation (an array, or a dict or tuple of arrays) is
    finite; integer and boolean parts are finite by construction."""
    if isinstance(value, dict):
        return all(is_finite_observation(v) for v in value.values())
    if isinstance(value, (tuple, list)):
        return all(is_finite_observation(v) for v in value)
    arr = np.asarray(value)
    return arr.dtype.kind not in "fc" or bool(np.isfinite(arr).all())


def _short(value: Any) -> str:
    text = (
        np.array2string(np.asarray(value), threshold=8)
        if not isinstance(value, dict)
        else (repr(value))
    )
    return text if len(text) <= 80 else text[:77] + "..."


class FiniteEnv(gymnasium.Wrapper):
    """``env`` unchanged, except that a non-finite observation (from ``reset`` or ``step``) or
    reward raises :class:`NonFiniteObservation`."""

    def __init__(self, env: gymnasium.Env, simulator: str, task: str) -> None:
        super().__init__(env)
        self.simulator, self.task, self.steps = simulator, task, 0

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.steps = 0
        self._check(obs, "observation", "reset()")
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        self._check(obs, "observation", f"step {self.steps}")
        if not math.isfinite(float(reward)):
            self._fail("reward", reward, f"step {self.steps}")
        return obs, reward, terminated, truncated, info

    def _check(self, obs: Any, what: str, where: str) -> None:
        if not is_finite_observation(obs):
            self._fail(what, obs, where)

    def _fail(self, what: str, value: Any, where: str) -> None:
        raise NonFiniteObservation(
            f"simulator '{self.simulator}' gave a non-finite {what} on task {self.task} at "
            f"{where}: {_short(value)}"
        )
