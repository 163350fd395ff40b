"""Learner options a plugin resolves from the config before anything is built: for the SB3
learners, ``[learner] hyperparams = "zoo"`` (RL Zoo's tuned settings for the parametriser's env,
docs/learners.md).

A learner's factory may have a ``resolve_config(learner_options, parametriser_name,
parametriser_options)`` callable returning ``None`` (nothing to resolve) or an
:class:`OptionsResolution`. The resolved options replace the config's, so what a run records
and fingerprints are the values themselves, never the source's version, and a recorded config
is never resolved again. A learner without the hook leaves every option as it is (an option it
does not take is refused when it is built, as always).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Protocol

from acg_core.config.loader import Config, read_config
from acg_core.errors import ConfigError, OptionError, PluginError

__all__ = ["OptionsResolution", "Resolved", "load_config", "resolve_options"]


class OptionsResolution(Protocol):
    """What a learner's ``resolve_config`` returns."""

    @property
    def learner_options(self) -> Mapping[str, Any]: ...

    @property
    def parametriser_options(self) -> Mapping[str, Any]: ...

    def lines(self) -> list[str]:
        """What ``acg config check --show`` prints: each option and its source."""
        ...


@dataclass(frozen=True)
class Resolved:
    """A config with its learner's options resolved, and the lines that say where each came
    from (empty when nothing was resolved)."""

    config: Config
    lines: tuple[str, ...] = ()


def _hook(config: Config, manager: Any) -> Callable[..., OptionsResolution | None] | None:
    name = config.learner.name
    try:
        factory = manager.get("learner", name).factory
    except PluginError as exc:
        raise ConfigError(str(exc), file=config.path, key="learner.name", value=name) from None
    return getattr(factory, "resolve_config", None)


def resolve_options(config: Config, manager: Any = None) -> Resolved:
    """``config`` with its learner's ``resolve_config`` applied (see the module's docstring)."""
    hook = None
    if "hyperparams" in config.learner.options:  # the one key a resolver reads today
        if manager is None:
            from acg_core.plugin.manager import get_plugin_manager

            manager = get_plugin_manager()
        hook = _hook(config, manager)
    if hook is None:
        return Resolved(config)
    try:
        learner, parametriser = config.learner, config.parametriser
        res = hook(dict(learner.options), parametriser.name, dict(parametriser.options))
    except OptionError as exc:
        raise exc.located(config.path, prefix="learner") from None
    if res is None:
        return Resolved(config)
    components = dict(config.components)
    components["learner"] = replace(config.learner, options=dict(res.learner_options))
    components["parametriser"] = replace(
        config.parametriser, options=dict(res.parametriser_options)
    )
    return Resolved(replace(config, components=components), tuple(res.lines()))


def load_config(path: str | Path) -> Config:
    """Read and validate a TOML configuration file (:func:`~acg_core.config.loader.read_config`),
    its learner's options resolved."""
    return resolve_options(read_config(path)).config
