"""Checks of a ``gymnasium`` parametriser's declarations against the env itself: make it once
and look (:func:`check_parameters`), and find a MuJoCo body by name (:func:`body_id`, which the
simulator uses to set a body's mass).

Apart from the simulator so that the parametriser, which runs these checks when it is built,
and the simulator, which builds a parametriser for its default physics, do not import each
other. Imports gymnasium: the parametriser imports this module only when it is built.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym

from acg_core.errors import OptionError

from .families import GymParameter
from .packages import WrapperSpec, last_line

__all__ = ["body_id", "check_parameters"]


def body_id(model: Any, body: str) -> int:
    """The index of MuJoCo body ``body`` in ``model``; else an :class:`OptionError` listing the
    bodies."""
    import mujoco

    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
    if index < 0:
        names = [model.body(i).name for i in range(model.nbody)]
        raise OptionError(
            "no such MuJoCo body", key="body", value=body, accepted=", ".join(n for n in names if n)
        )
    return int(index)


def check_parameters(
    env_id: str,
    declared: Mapping[str, GymParameter],
    make_kwargs: Mapping[str, Any],
    wrappers: Sequence[WrapperSpec] = (),
) -> None:
    """Make the env once and check that every keyword is accepted, every attribute exists and
    holds a number, every body exists and every wrapper can be built around it; else an
    :class:`OptionError` naming it."""
    kwargs = {n: p.spec.default for n, p in declared.items() if p.set == "kwarg"}
    for name, value in {**make_kwargs, **kwargs}.items():
        where = f"parameters.{name}" if name in kwargs else f"make_kwargs.{name}"
        try:
            gym.make(env_id, **{name: value}).close()
        except TypeError as exc:
            raise OptionError(
                f"not a keyword of gymnasium.make({env_id!r}, ...) ({exc})",
                key=where,
                value=value,
                accepted=_keywords(env_id),
            ) from None
    env = gym.make(env_id, **dict(make_kwargs))
    try:
        _check_attributes(env_id, env.unwrapped, declared)
        env = _check_wrappers(env, wrappers)
    finally:
        env.close()


def _check_wrappers(env: Any, wrappers: Sequence[WrapperSpec]) -> Any:
    """``env`` in each wrapper in turn; a wrapper that raises (a keyword's value it refuses, a
    space it cannot take) is an :class:`OptionError` naming ``wrappers[i]``."""
    from .packages import apply_wrappers

    for i, spec in enumerate(wrappers):
        try:
            env = apply_wrappers(env, [spec.to_json()])
        except Exception as exc:  # the wrapper's own refusal, reported as one line
            raise OptionError(
                f"{spec.path} cannot wrap the env ({last_line(exc)})",
                key=f"wrappers[{i}]",
                value=dict(spec.kwargs) or spec.path,
                accepted="keywords and an env the wrapper takes",
            ) from None
    return env


def _check_attributes(env_id: str, env: Any, declared: Mapping[str, GymParameter]) -> None:
    numeric = sorted(k for k, v in vars(env).items() if _is_number(v))
    for name, p in declared.items():
        if p.set == "attribute":
            if not _is_number(getattr(env, name, None)):
                raise OptionError(
                    f"not a numeric attribute of {env_id}'s unwrapped env",
                    key=f"parameters.{name}",
                    value=name,
                    accepted=", ".join(numeric),
                )
        elif p.set == "body_mass":
            if not hasattr(env, "model"):
                raise OptionError(
                    f"{env_id} is not a MuJoCo env",
                    key=f"parameters.{name}.set",
                    value=p.set,
                    accepted="kwarg, attribute",
                )
            try:
                body_id(env.model, str(p.body))
            except OptionError as exc:
                raise OptionError(
                    exc.detail, key=f"parameters.{name}.body", value=p.body, accepted=exc.accepted
                ) from None


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _keywords(env_id: str) -> str:
    import inspect

    spec = gym.spec(env_id)
    entry = spec.entry_point
    cls = gym.envs.registration.load_env_creator(entry) if isinstance(entry, str) else entry
    if cls is None:
        return "none"
    names = [n for n in inspect.signature(cls).parameters if n not in ("self", "kwargs")]
    return ", ".join(names) or "none"
