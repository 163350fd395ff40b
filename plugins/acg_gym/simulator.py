"""The ``gymnasium`` simulator: the env package's modules imported, ``gymnasium.make`` with the
task's keywords, then its attributes (dotted paths too) and MuJoCo body masses set on the
unwrapped env, the family's derivation applied, the configured wrappers applied in order and,
optionally, the task's parameters appended to the observation.

It holds no state, so it pickles into worker processes; every env it makes is new.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, MutableMapping
from typing import Any

import gymnasium as gym
import numpy as np

from acg_core.errors import OptionError
from acg_core.interfaces import Simulator

from .checks import body_id, check_parameters
from .families import FAMILIES, derive
from .packages import apply_wrappers, import_modules

__all__ = [
    "ContextObservation",
    "GymSimulator",
    "check_parameters",
    "make_task_env",
    "set_path",
]


class ContextObservation(gym.ObservationWrapper):
    """Appends the task's parameters to a ``Box`` observation (CARL's "visible context"); the
    observation space is extended by the parameters' declared ranges."""

    def __init__(self, env: gym.Env, context: Mapping[str, Any]) -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise OptionError(
                "needs a flat Box observation",
                key="context_in_observation",
                value=True,
                accepted="false for this env",
            )
        self._context = np.asarray(context["values"], dtype=space.dtype)
        low = np.concatenate([space.low, np.asarray(context["low"], dtype=space.dtype)])
        high = np.concatenate([space.high, np.asarray(context["high"], dtype=space.dtype)])
        self.observation_space = gym.spaces.Box(low, high, dtype=space.dtype)

    def observation(self, observation: Any) -> Any:
        return np.concatenate([np.asarray(observation, dtype=self._context.dtype), self._context])


def set_path(env: Any, path: str, value: Any) -> None:
    """``env.a.b = value`` for ``path`` ``"a.b"``; an intermediate that is a dict is indexed
    (``env.a["b"] = value`` when ``env.a`` is a dict)."""
    *parents, leaf = path.split(".")
    target = env
    for part in parents:
        target = target[part] if isinstance(target, Mapping) else getattr(target, part)
    if isinstance(target, MutableMapping):
        target[leaf] = value
    else:
        setattr(target, leaf, value)


def set_body_mass(env: Any, body: str, mass: float) -> None:
    """Set a body's mass and scale its inertia by the same factor (a uniformly denser body)."""
    model = env.model
    i = body_id(model, body)
    factor = mass / float(model.body_mass[i])
    model.body_mass[i] = mass
    model.body_inertia[i] = model.body_inertia[i] * factor


def _offscreen() -> None:
    """Classic-control envs draw ``rgb_array`` frames with pygame: offscreen (SDL's dummy video
    driver, so no display and no warning about one is needed) and without pygame's banner on
    stdout. Only where the user set neither."""
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")


def make_task_env(physics: Mapping[str, Any], render_mode: str | None = None) -> gym.Env:
    """The env of ``physics`` (:meth:`GymParametriser.physics`): its modules imported (here,
    so in every worker), made, the task put in, then its wrappers in order (the first innermost)
    and the context. The engine's finite-value check wraps the result, outermost."""
    env_id = str(physics["env_id"])
    if render_mode is not None:
        _offscreen()
    import_modules(physics.get("imports", ()))
    # no render mode: none passed, so the env's own default holds (panda-gym's envs refuse None)
    modes: dict[str, Any] = {} if render_mode is None else {"render_mode": render_mode}
    env = gym.make(env_id, **modes, **dict(physics.get("kwargs", {})))
    unwrapped = env.unwrapped
    for path, value in physics.get("attributes", {}).items():
        set_path(unwrapped, path, value)
    for body, mass in physics.get("body_mass", {}).items():
        set_body_mass(unwrapped, body, float(mass))
    derive(env_id, unwrapped)
    env = apply_wrappers(env, physics.get("wrappers", ()))
    if physics.get("context"):
        env = ContextObservation(env, physics["context"])
    return env


class GymSimulator(Simulator):
    """Gymnasium's own envs, their task parameters put in (see :mod:`acg_gym.parametriser`).

    Renders (``rgb_array``) as the env itself does: MuJoCo envs through ``mujoco.Renderer``,
    classic-control envs through pygame (the optional extra ``acg[classic-control]``).
    """

    renders = True

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> gym.Env:
        return make_task_env(physics, render_mode)

    def default_physics(self) -> dict[str, Any]:
        from acg_core.task import Task

        from .parametriser import GymParametriser

        family = FAMILIES["Pendulum-v1"]
        p = GymParametriser(env_id=family.env_id)
        return p.physics(Task.of({d: p.parameters()[d].default for d in family.dimensions}))

    def __repr__(self) -> str:
        return "GymSimulator()"
