"""The plugin manager: loads the entry-point group ``acg`` and answers "which component is
called X?".

It wraps :class:`pluggy.PluginManager`, honours ``ACG_DISABLE_PLUGIN_AUTOLOAD`` and
``ACG_BLOCK_PLUGINS``, calls ``check_pending()`` so a misspelt hook fails loudly, and keeps
going when one plugin fails to import (the failure is recorded, named, and shown by
``acg plugins list``).
"""

from __future__ import annotations

import importlib.metadata as md
import os
import re
import sys
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import pluggy

from ..errors import AcgError, OptionError, PluginError
from . import PROJECT
from .spec import HOOKS

__all__ = ["Component", "LoadFailure", "Registry", "PluginManager", "KINDS", "get_plugin_manager"]

KINDS = tuple(HOOKS)
ENV_DISABLE = "ACG_DISABLE_PLUGIN_AUTOLOAD"
ENV_BLOCK = "ACG_BLOCK_PLUGINS"
_NAME = re.compile(r"^[a-z0-9][a-z0-9_.-]*$")


@dataclass(frozen=True)
class Component:
    """One registered component.

    :param kind: ``parametriser``, ``simulator``, ``learner`` or ``cost``.
    :param name: what a config's ``name`` key refers to.
    :param factory: called with the config's options; returns the component.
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
        return {
            "kind": self.kind,
            "name": self.name,
            "description": self.description,
            "plugin": self.plugin,
            "distribution": self.distribution,
            "version": self.version,
        }


@dataclass(frozen=True)
class LoadFailure:
    """A plugin that could not be loaded, and why."""

    plugin: str
    distribution: str
    error: str


class Registry:
    """What a registration hook receives: ``register.add(name, factory, description=...)``."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._plugin = "?"
        self._dist = ("?", "?")
        self.entries: list[Component] = []

    def add(self, name: str, factory: Callable[..., Any], *, description: str = "") -> None:
        """Register ``factory`` under ``name`` for this registry's plugin kind.

        :param name: lower-case, digits, ``-``, ``_`` or ``.``; unique per kind.
        :param factory: ``factory(**options)`` returns the component (often the class itself).
        :param description: one line shown by ``acg plugins list``.
        """
        if not isinstance(name, str) or not _NAME.match(name):
            raise PluginError(
                f"plugin '{self._plugin}' registers a {self.kind} with an invalid name {name!r} "
                "(accepted: lower-case letters, digits, '-', '_', '.')"
            )
        if not callable(factory):
            raise PluginError(f"plugin '{self._plugin}': {self.kind} '{name}' factory is not callable")
        doc = description or (factory.__doc__ or "").strip().splitlines()[0:1]
        if isinstance(doc, list):
            doc = doc[0] if doc else ""
        self.entries.append(
            Component(self.kind, name, factory, doc, self._plugin, self._dist[0], self._dist[1])
        )


class PluginManager:
    """Loads plugins and looks components up by kind and name.

    :param autoload: load the entry-point group ``acg`` (default: unless
        ``ACG_DISABLE_PLUGIN_AUTOLOAD`` is set to a non-empty value other than ``0``).
    :param block: entry-point names to skip (default: from ``ACG_BLOCK_PLUGINS``).
    """

    def __init__(self, autoload: bool | None = None, block: Iterable[str] | None = None) -> None:
        from . import spec as hookspecs

        self._pm = pluggy.PluginManager(PROJECT)
        self._pm.add_hookspecs(hookspecs)
        if autoload is None:
            autoload = os.environ.get(ENV_DISABLE, "") in ("", "0")
        if block is None:
            block = [b.strip() for b in os.environ.get(ENV_BLOCK, "").split(",") if b.strip()]
        self.blocked = set(block)
        self.failures: list[LoadFailure] = []
        self._dists: dict[str, tuple[str, str]] = {}
        self._components: dict[str, dict[str, list[Component]]] | None = None
        if autoload:
            self._load_entry_points()

    # -- loading -----------------------------------------------------------------------------
    def _load_entry_points(self) -> None:
        for ep in sorted(md.entry_points(group=PROJECT), key=lambda e: e.name):
            dist = (ep.dist.name, ep.dist.version) if ep.dist else ("?", "?")
            if ep.name in self.blocked or self._pm.has_plugin(ep.name):
                continue
            try:
                plugin = ep.load()
                self._register(plugin, ep.name, dist)
            except Exception as exc:  # a broken plugin must not break the others
                self.failures.append(LoadFailure(ep.name, dist[0], _one_line(exc)))

    def register(self, plugin: object, name: str | None = None) -> str:
        """Register a plugin object (module or instance) by hand, e.g. in tests."""
        name = name or getattr(plugin, "__name__", None) or repr(plugin)
        module = getattr(plugin, "__module__", None) or getattr(plugin, "__name__", "")
        dist = _distribution_of(str(module))
        self._register(plugin, name, dist)
        return name

    def _register(self, plugin: object, name: str, dist: tuple[str, str]) -> None:
        if name in self.blocked:
            return
        self._pm.register(plugin, name=name)
        try:
            self._pm.check_pending()
        except pluggy.PluginValidationError as exc:
            self._pm.unregister(name=name)
            raise PluginError(f"plugin '{name}': {exc}") from None
        self._dists[name] = dist
        self._components = None

    # -- lookup ------------------------------------------------------------------------------
    def _collect(self) -> dict[str, dict[str, list[Component]]]:
        if self._components is not None:
            return self._components
        found: dict[str, dict[str, list[Component]]] = {k: {} for k in KINDS}
        for kind, hook_name in HOOKS.items():
            hook = getattr(self._pm.hook, hook_name)
            for hookimpl in hook.get_hookimpls():
                registry = Registry(kind)
                registry._plugin = hookimpl.plugin_name
                registry._dist = self._dists.get(hookimpl.plugin_name, ("?", "?"))
                try:
                    hookimpl.function(register=registry)
                except AcgError as exc:
                    self.failures.append(LoadFailure(hookimpl.plugin_name, registry._dist[0], str(exc)))
                    continue
                except Exception as exc:
                    self.failures.append(
                        LoadFailure(hookimpl.plugin_name, registry._dist[0], _one_line(exc))
                    )
                    continue
                for comp in registry.entries:
                    found[kind].setdefault(comp.name, []).append(comp)
        self._components = found
        return found

    def components(self, kind: str | None = None) -> list[Component]:
        """Every registered component (of ``kind``), sorted by kind and name; names that two
        plugins registered appear twice."""
        found = self._collect()
        out = []
        for k in KINDS if kind is None else (kind,):
            for name in sorted(found[k]):
                out.extend(found[k][name])
        return out

    def names(self, kind: str) -> list[str]:
        return sorted(self._collect()[kind])

    def get(self, kind: str, name: str) -> Component:
        """The component ``name`` of ``kind``; :class:`PluginError` when it is unknown (listing
        the available names) or registered by more than one plugin."""
        if kind not in KINDS:
            raise PluginError(f"unknown plugin kind {kind!r} (accepted: {', '.join(KINDS)})")
        found = self._collect()[kind]
        if name not in found:
            available = ", ".join(sorted(found)) or "none installed"
            hint = ""
            failed = [f.plugin for f in self.failures]
            if failed:
                hint = f"; plugins that failed to load: {', '.join(failed)}"
            raise PluginError(f"unknown {kind} {name!r} (available: {available}{hint})")
        if len(found[name]) > 1:
            who = " and ".join(f"'{c.plugin}' ({c.distribution})" for c in found[name])
            raise PluginError(f"{kind} {name!r} is registered by more than one plugin: {who}; "
                              f"block one with {ENV_BLOCK}")
        return found[name][0]

    def create(self, kind: str, name: str, options: dict[str, Any] | None = None) -> Any:
        """Construct component ``name`` of ``kind`` with ``options``.

        Unknown options the factory does not accept become an :class:`OptionError`.
        """
        comp = self.get(kind, name)
        options = dict(options or {})
        try:
            return comp.factory(**options)
        except AcgError:
            raise
        except TypeError as exc:
            match = re.search(r"unexpected keyword argument '([^']+)'", str(exc))
            if match:
                key = match.group(1)
                raise OptionError(f"unknown option of {kind} '{name}'", key=key,
                                  value=options.get(key), accepted=_parameters(comp.factory)) from None
            raise PluginError(f"{kind} '{name}' ({comp.plugin}) rejected its options "
                              f"{options!r}: {_one_line(exc)}") from None
        except Exception as exc:  # a plugin's own bug or check: one line, not a traceback
            raise PluginError(f"{kind} '{name}' ({comp.plugin}) could not be created with options "
                              f"{options!r}: {_one_line(exc)}") from None


def _parameters(factory: Callable[..., Any]) -> str:
    """The keyword options a factory accepts, for an "unknown option" message."""
    import inspect

    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return "see the plugin's documentation"
    names = [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    return ", ".join(names) or "none"


def _one_line(exc: BaseException) -> str:
    last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
    where = f" ({last[0].filename}:{last[0].lineno})" if last else ""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return f"{type(exc).__name__}: {text}{where}"


def _distribution_of(module: str) -> tuple[str, str]:
    top = module.split(".")[0]
    try:
        dists = md.packages_distributions().get(top, [])
    except Exception:  # pragma: no cover - metadata can be broken in odd environments
        dists = []
    if dists:
        try:
            return dists[0], md.version(dists[0])
        except md.PackageNotFoundError:  # pragma: no cover
            return dists[0], "?"
    return (top or "?"), "local"


_default: PluginManager | None = None


def get_plugin_manager(refresh: bool = False) -> PluginManager:
    """The process-wide plugin manager (created on first use)."""
    global _default
    if _default is None or refresh:
        _default = PluginManager()
    return _default


def _reset_for_tests() -> None:
    global _default
    _default = None


if sys.version_info < (3, 11):  # pragma: no cover
    raise RuntimeError("acg needs Python >= 3.11")
