"""Env packages and wrappers of the ``gymnasium`` parametriser, from the config alone.

``imports = ["pkg", ...]`` (RL Zoo's ``--gym-packages``) and gymnasium's ``"module:EnvId"``
form of ``env_id`` name the modules whose import registers the env; ``wrappers = [...]`` (RL
Zoo's ``env_wrapper`` form) names the wrapper classes applied around the made env, each a
dotted class path ``"pkg.mod.Wrapper"`` or a one-key table ``{ "pkg.mod.Wrapper" = { kwarg =
value } }``.

Both travel in the task's physics as plain names and keywords (JSON, so picklable for every
executor); :func:`import_modules` and :func:`apply_wrappers` run where the env is made, so a
spawned worker or a Ray worker imports the package itself. The parametriser checks them when it
is built (:func:`check_imports`, :func:`parse_wrappers`): a module that does not import, a
class that is not found or is not a ``gymnasium.Wrapper``, or a keyword it does not take is an
:class:`OptionError` naming the key.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from acg_core.errors import OptionError

__all__ = [
    "WrapperSpec",
    "apply_wrappers",
    "check_imports",
    "import_modules",
    "last_line",
    "parse_wrappers",
    "split_env_id",
]

_WRAPPER_FORMS = 'a dotted class path "pkg.mod.Wrapper" or a table { "pkg.mod.Wrapper" = { ... } }'


@dataclass(frozen=True)
class WrapperSpec:
    """One wrapper: its class's dotted path and the keywords it is built with."""

    path: str
    kwargs: Mapping[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {"class": self.path, "kwargs": dict(self.kwargs)}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> WrapperSpec:
        return cls(str(data["class"]), dict(data.get("kwargs", {})))


def last_line(exc: BaseException) -> str:
    """The error's last line, as a traceback ends: ``ModuleNotFoundError: No module ...``."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[-1]}" if text else type(exc).__name__


def split_env_id(env_id: str) -> tuple[str | None, str]:
    """``"module:EnvId"`` into its module and the id; a plain id has no module."""
    module, sep, name = env_id.partition(":")
    return (module, name) if sep else (None, env_id)


def import_modules(modules: Iterable[str]) -> None:
    """Import each module (each registers its envs with gymnasium); where the env is made."""
    for module in modules:
        importlib.import_module(module)


def check_imports(value: Any, key: str = "imports") -> tuple[str, ...]:
    """The module names of ``imports``, each imported once; else an :class:`OptionError`
    naming ``imports[i]``, the module and the error's last line."""
    if not isinstance(value, list) or not all(isinstance(m, str) and m for m in value):
        raise OptionError(
            "must be a list of module names",
            key=key,
            value=value,
            accepted='a list of importable modules, e.g. ["my_envs"]',
        )
    for i, module in enumerate(value):
        try_import(module, f"{key}[{i}]")
    return tuple(value)


def try_import(module: str, key: str, value: Any = None) -> None:
    """Import ``module``; else an :class:`OptionError` naming ``key`` and ``value`` (default
    the module), the module and the error's last line."""
    try:
        importlib.import_module(module)
    except Exception as exc:  # any error of the package's own import, reported as one line
        raise OptionError(
            f"cannot import module {module!r} ({last_line(exc)})",
            key=key,
            value=module if value is None else value,
            accepted="an installed, importable module",
        ) from None


def parse_wrappers(value: Any) -> tuple[WrapperSpec, ...]:
    """The entries of ``wrappers``, each class found and checked to be a ``gymnasium.Wrapper``
    whose constructor takes the keywords given; else an :class:`OptionError` naming
    ``wrappers[i]``."""
    if not isinstance(value, list):
        raise OptionError("must be a list", key="wrappers", value=value, accepted=_WRAPPER_FORMS)
    return tuple(_entry(entry, f"wrappers[{i}]") for i, entry in enumerate(value))


def _entry(entry: Any, key: str) -> WrapperSpec:
    kwargs: Any
    if isinstance(entry, str):
        path, kwargs = entry, {}
    elif isinstance(entry, Mapping) and len(entry) == 1:
        path, kwargs = next(iter(entry.items()))
        if not isinstance(kwargs, Mapping):
            raise OptionError(
                "a wrapper's keywords must be a table",
                key=key,
                value=dict(entry),
                accepted='{ "pkg.mod.Wrapper" = { kwarg = value } }',
            )
    else:
        raise OptionError("not a wrapper entry", key=key, value=entry, accepted=_WRAPPER_FORMS)
    cls = _load(str(path), key)
    _check_keywords(cls, dict(kwargs), key, str(path))
    return WrapperSpec(str(path), dict(kwargs))


def _load(path: str, key: str) -> type:
    import gymnasium as gym

    module, _, name = path.rpartition(".")
    if not module or not name:
        raise OptionError("not a dotted class path", key=key, value=path, accepted=_WRAPPER_FORMS)
    try_import(module, key, path)
    cls = getattr(importlib.import_module(module), name, None)
    if cls is None:
        found = sorted(
            n
            for n, v in vars(importlib.import_module(module)).items()
            if isinstance(v, type) and issubclass(v, gym.Wrapper) and not n.startswith("_")
        )
        raise OptionError(
            f"module {module!r} has no class {name!r}",
            key=key,
            value=path,
            accepted="its wrappers: " + (", ".join(found) or "none"),
        )
    if not (isinstance(cls, type) and issubclass(cls, gym.Wrapper)):
        raise OptionError(
            "not a gymnasium.Wrapper subclass",
            key=key,
            value=path,
            accepted="a subclass of gymnasium.Wrapper (ObservationWrapper, ActionWrapper, ...)",
        )
    return cls


def _check_keywords(cls: type, kwargs: Mapping[str, Any], key: str, path: str) -> None:
    params = list(inspect.signature(cls).parameters.values())[1:]  # after env
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return
    names = [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    unknown = [k for k in kwargs if k not in names]
    if unknown:
        raise OptionError(
            f"{path} takes no keyword {unknown[0]!r}",
            key=f"{key}.{unknown[0]}",
            value=kwargs[unknown[0]],
            accepted=", ".join(names) or "no keywords",
        )
    required = [p.name for p in params if p.default is p.empty and p.name not in kwargs]
    required = [n for n in required if n in names]
    if required:
        raise OptionError(
            f"{path} needs the keyword {required[0]!r}",
            key=key,
            value=path,
            accepted=f'{{ "{path}" = {{ {required[0]} = ... }} }}',
        )


def apply_wrappers(env: Any, wrappers: Sequence[Mapping[str, Any]]) -> Any:
    """``env`` wrapped by each of ``wrappers`` (:meth:`WrapperSpec.to_json` records) in order,
    the first innermost."""
    for data in wrappers:
        spec = WrapperSpec.from_json(data)
        module, _, name = spec.path.rpartition(".")
        env = getattr(importlib.import_module(module), name)(env, **dict(spec.kwargs))
    return env
