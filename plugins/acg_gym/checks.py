"""Checks of a ``gymnasium`` parametriser's declarations against the env itself: make it once
and look (:func:`check_parameters`), and find a MuJoCo body by name (:func:`body_id`, which the
simulator uses to set a body's mass).

Apart from the simulator so that the parametriser, which runs these checks when it is built,
and the simulator, which builds a parametriser for its default physics, do not import each
other. Imports gymnasium: the parametriser imports this module only when it is built.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym

from acg_core.errors import OptionError

from .families import GymParameter, put_path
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
    holds a number (at its dotted path: every step exists), every body exists and every
    wrapper can be built around it; else an :class:`OptionError` naming it."""
    kwargs: dict[str, Any] = copy.deepcopy(dict(make_kwargs))
    owners: dict[str, str] = {}  # a keyword → the key that gave it
    for n, p in declared.items():
        if p.set == "kwarg":
            put_path(kwargs, p.where, p.spec.native(p.spec.default))
            top = p.where.split(".")[0]
            owners[top] = f"parameters.{n}.path" if p.path else f"parameters.{n}"
    for name, value in kwargs.items():
        where = owners.get(name, f"make_kwargs.{name}")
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
        if p.set == "attribute" and p.path:
            _check_path(env_id, env, name, p)
        elif p.set == "attribute":
            value = getattr(env, name, None)
            if not (_is_number(value) or (p.spec.kind == "choice" and hasattr(env, name))):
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


def _check_path(env_id: str, env: Any, name: str, p: GymParameter) -> None:
    """Every step of ``p``'s dotted path exists on the unwrapped env (an attribute, or a key
    of a dict), and its leaf holds a number (or, for a choice, is there)."""
    parts = p.where.split(".")
    target = env
    for i, part in enumerate(parts):
        fields = _fields(target)
        reached = ".".join(parts[: i + 1])
        if part not in fields:
            raise OptionError(
                f"{env_id}'s unwrapped env has no {reached}",
                key=f"parameters.{name}.path",
                value=p.where,
                accepted=", ".join(sorted(fields)) or "none here",
            )
        target = fields[part]
    if p.spec.kind != "choice" and not _is_number(target):
        raise OptionError(
            f"{p.where} of {env_id}'s unwrapped env is {type(target).__name__}, not a number",
            key=f"parameters.{name}.path",
            value=p.where,
            accepted="the path of a numeric attribute",
        )


def _fields(target: Any) -> dict[str, Any]:
    """The attributes (or, for a dict, the items) a path's next step can name."""
    if isinstance(target, Mapping):
        return {str(k): v for k, v in target.items()}
    names = dict(getattr(target, "__dict__", {}))
    for k in dir(type(target)):  # properties and class attributes
        if k not in names:
            try:
                names[k] = getattr(target, k)
            except Exception:  # a property that cannot be read here is not a path step
                continue
    return {k: v for k, v in names.items() if not k.startswith("_") and not callable(v)}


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
