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
from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium
import numpy as np

from acg_core.errors import NonFiniteObservation

__all__ = ["FiniteEnv", "NonFiniteObservation", "is_finite_observation"]


def is_finite_observation(value: Any) -> bool:
    """Whether every float in an observation (an array, or a dict or tuple of arrays, nested
    as gymnasium's ``Dict`` and ``Tuple`` spaces nest) is finite; integer and boolean parts
    are finite by construction, and entries that are not numbers (a ``Text`` space's string)
    are not checked."""
    return _non_finite_entry(value, "") is None


def _non_finite_entry(value: Any, where: str) -> tuple[str, Any] | None:
    """The first entry of ``value`` holding a non-finite float: its path (``['goal']``,
    ``[1]``; empty for ``value`` itself) and the entry; ``None`` when every float is finite."""
    if isinstance(value, Mapping):
        parts: Any = ((f"[{k!r}]", v) for k, v in value.items())
    elif isinstance(value, (tuple, list)):
        parts = ((f"[{i}]", v) for i, v in enumerate(value))
    else:
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError):  # not a number: nothing to check
            return None
        finite = arr.dtype.kind not in "fc" or bool(np.isfinite(arr).all())
        return None if finite else (where, value)
    for key, part in parts:
        found = _non_finite_entry(part, where + key)
        if found is not None:
            return found
    return None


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
        found = _non_finite_entry(obs, "")
        if found is not None:
            entry, value = found
            self._fail(f"{what}{' entry ' + entry if entry else ''}", value, where)

    def _fail(self, what: str, value: Any, where: str) -> None:
        raise NonFiniteObservation(
            f"simulator '{self.simulator}' gave a non-finite {what} on task {self.task} at "
            f"{where}: {_short(value)}"
        )
