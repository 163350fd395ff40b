"""Wrappers of the test env package: :class:`Scale` (observations times ``factor``) and
:class:`Tag` (records its ``name`` in ``info["tags"]`` on reset, innermost first, so the order
in which wrappers were applied can be seen), :class:`Mark` (a file per process that made the
env, in ``folder``) and :class:`NotAWrapper` (a class that is not one).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["Mark", "NotAWrapper", "Scale", "Tag"]


class Scale(gym.ObservationWrapper):
    """Observations multiplied by ``factor``."""

    def __init__(self, env: gym.Env, factor: float = 1.0) -> None:
        super().__init__(env)
        self.factor = float(factor)

    def observation(self, observation: Any) -> Any:
        return np.asarray(observation, dtype=np.float32) * np.float32(self.factor)


class Tag(gym.Wrapper):
    """Appends ``name`` to ``info["tags"]`` on reset."""

    def __init__(self, env: gym.Env, name: str = "tag") -> None:
        super().__init__(env)
        self.name = name

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        info = dict(info)
        info["tags"] = [*info.get("tags", []), self.name]
        return obs, info


class NotAWrapper:
    """Not a ``gymnasium.Wrapper``."""

    def __init__(self, env: Any) -> None:
        self.env = env


class Mark(gym.Wrapper):
    """Writes an empty file named after the process that made the env (``NAME-PID``) into
    ``folder``, so a test can see that workers made it."""

    def __init__(self, env: gym.Env, folder: str = ".") -> None:
        super().__init__(env)
        import multiprocessing
        import os
        from pathlib import Path

        Path(folder, f"{multiprocessing.current_process().name}-{os.getpid()}").touch()
