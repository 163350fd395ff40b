"""What a registration hook receives: a :class:`Registry` for one plugin kind.

Type your hook's argument with it::

    from acg_core.plugin import Registry, impl

    @impl
    def acg_register_learners(register: Registry) -> None:
        register.add("my-learner", MyLearner, description="PPO with my tricks")

It lives in its own module (as tox 4 keeps its registries apart from its manager), so that the
hook specifications can be typed with it and the manager imports both without a cycle.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from acg_core.errors import PluginError

__all__ = ["Component", "Registry"]

_NAME = re.compile(r"^[a-z0-9][a-z0-9_.-]*$")


@dataclass(frozen=True)
class Component:
    """One registered component.

    :param kind: the plugin kind (see :data:`acg_core.plugin.kinds.KINDS`).
    :param name: what a config's ``name`` key refers to.
    :param factory: called with the config's options; returns the component.
    :param description: one line shown by ``acg plugins list``.
    :param plugin: the plugin (entry-point name or registered name) that registered it.
    :param distribution: the distribution that provides the plugin, with ``version``.
    """

    kind: str
    name: str
    factory: Callable[..., Any]
    description: str
    plugin: str
    distribution: str
    version: str

    def to_dict(self) -> dict[str, str]:
        """What ``acg plugins list --json`` shows (everything but the factory)."""
        return {
            "kind": self.kind,
            "name": self.name,
            "description": self.description,
            "plugin": self.plugin,
            "distribution": self.distribution,
            "version": self.version,
        }


class Registry:
    """Collects the components one plugin registers for one kind.

    The plugin manager makes one per (plugin, kind) and passes it to the plugin's
    registration hook as ``register``.

    :param kind: the plugin kind this registry collects (``learner``, ...).
    :param plugin: the name of the plugin whose hook receives it (for messages and listings).
    :param distribution: the distribution that provides the plugin (``?`` when unknown).
    :param version: that distribution's version (``?`` when unknown).
    """

    def __init__(
        self, kind: str, plugin: str = "?", distribution: str = "?", version: str = "?"
    ) -> None:
        self.kind = kind
        self.plugin = plugin
        self.distribution = distribution
        self.version = version
        self._entries: list[Component] = []

    @property
    def entries(self) -> tuple[Component, ...]:
        """The components registered so far, in registration order."""
        return tuple(self._entries)

    def add(self, name: str, factory: Callable[..., Any], *, description: str = "") -> None:
        """Register ``factory`` under ``name`` for this registry's plugin kind.

        :param name: lower-case, digits, ``-``, ``_`` or ``.``; unique per kind.
        :param factory: ``factory(**options)`` returns the component (often the class itself).
        :param description: one line shown by ``acg plugins list`` (default: the first line of
            the factory's docstring).
        :raises PluginError: for an invalid name or a factory that is not callable.
        """
        if not isinstance(name, str) or not _NAME.match(name):
            raise PluginError(
                f"plugin '{self.plugin}' registers a {self.kind} with an invalid name {name!r} "
                "(accepted: lower-case letters, digits, '-', '_', '.')"
            )
        if not callable(factory):
            raise PluginError(
                f"plugin '{self.plugin}': {self.kind} '{name}' factory is not callable"
            )
        if not description:
            lines = (factory.__doc__ or "").strip().splitlines()
            description = lines[0] if lines else ""
        self._entries.append(
            Component(
                self.kind, name, factory, description, self.plugin, self.distribution, self.version
            )
        )

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, plugin={self.plugin!r})"
