"""The plugin manager: loads the entry-point group ``acg`` and answers "which component is
called X?".

It wraps :class:`pluggy.PluginManager`, honours ``ACG_DISABLE_PLUGIN_AUTOLOAD`` and
``ACG_BLOCK_PLUGINS``, calls ``check_pending()`` so a misspelt hook fails loudly, and keeps
going when one plugin fails to import (the failure is recorded, named, and shown by
``acg plugins list``). The kinds it knows are the records of :mod:`acg_core.plugin.kinds`;
each plugin's hook receives a :class:`~acg_core.plugin.registry.Registry` (re-exported here,
where it used to live).
"""

from __future__ import annotations

import importlib.metadata as md
import inspect
import os
import traceback
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import pluggy

from acg_core.errors import AcgError, OptionError, PluginError
from acg_core.plugin import PROJECT
from acg_core.plugin import spec as hookspecs
from acg_core.plugin.kinds import KINDS as _KINDS
from acg_core.plugin.kinds import NAMES, get_kind
from acg_core.plugin.registry import Component, Registry

__all__ = ["KINDS", "Component", "LoadFailure", "PluginManager", "Registry", "get_plugin_manager"]

#: The plugin kinds' names, in order (the records are :data:`acg_core.plugin.kinds.KINDS`).
KINDS = NAMES
ENV_DISABLE = "ACG_DISABLE_PLUGIN_AUTOLOAD"
ENV_BLOCK = "ACG_BLOCK_PLUGINS"
#: the parameter kinds an option (a keyword argument) can bind to
_KEYWORD = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)


@dataclass(frozen=True)
class LoadFailure:
    """A plugin that could not be loaded, and why."""

    plugin: str
    distribution: str
    error: str


class PluginManager:
    """Loads plugins and looks components up by kind and name.

    :param autoload: load the entry-point group ``acg`` (default: unless
        ``ACG_DISABLE_PLUGIN_AUTOLOAD`` is set to a non-empty value other than ``0``).
    :param block: entry-point names to skip (default: from ``ACG_BLOCK_PLUGINS``).
    """

    def __init__(self, autoload: bool | None = None, block: Iterable[str] | None = None) -> None:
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
            except KeyboardInterrupt:
                raise
            except BaseException as exc:  # a broken plugin (sys.exit at import included)
                # must not break the others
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
        found: dict[str, dict[str, list[Component]]] = {k.name: {} for k in _KINDS}
        for kind in _KINDS:
            hook = getattr(self._pm.hook, kind.hook)
            for hookimpl in hook.get_hookimpls():
                registry = self._call(hookimpl, kind.name)
                for comp in registry.entries if registry else ():
                    found[kind.name].setdefault(comp.name, []).append(comp)
        self._components = found
        return found

    def _call(self, hookimpl: pluggy.HookImpl, kind: str) -> Registry | None:
        """Call one plugin's registration hook; ``None`` (and a recorded failure) when it
        raises, so that one broken plugin does not hide the others."""
        plugin = hookimpl.plugin_name
        distribution, version = self._dists.get(plugin, ("?", "?"))
        registry = Registry(kind, plugin, distribution, version)
        try:
            hookimpl.function(register=registry)
        except AcgError as exc:
            self.failures.append(LoadFailure(plugin, distribution, str(exc)))
            return None
        except Exception as exc:
            self.failures.append(LoadFailure(plugin, distribution, _one_line(exc)))
            return None
        return registry

    def components(self, kind: str | None = None) -> list[Component]:
        """Every registered component (of ``kind``), sorted by kind and name; names that two
        plugins registered appear twice."""
        found = self._collect()
        out: list[Component] = []
        for k in NAMES if kind is None else (kind,):
            for name in sorted(found[k]):
                out.extend(found[k][name])
        return out

    def names(self, kind: str) -> list[str]:
        """The names registered for ``kind``, sorted."""
        return sorted(self._collect()[kind])

    def get(self, kind: str, name: str) -> Component:
        """The component ``name`` of ``kind``; :class:`PluginError` when it is unknown (listing
        the available names) or registered by more than one plugin."""
        get_kind(kind)  # an unknown kind is a PluginError listing the kinds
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
            raise PluginError(
                f"{kind} {name!r} is registered by more than one plugin: {who}; "
                f"block one with {ENV_BLOCK}"
            )
        return found[name][0]

    def create(self, kind: str, name: str, options: Mapping[str, Any] | None = None) -> Any:
        """Construct component ``name`` of ``kind`` with ``options``.

        The options are checked against the factory's signature before it is called: one it
        does not accept is an :class:`OptionError` naming the key and the accepted options. A
        factory taking ``**options`` receives every option and checks them itself.

        :raises OptionError: for an option the factory's signature does not accept, or one the
            factory rejects.
        :raises PluginError: when the factory fails in any other way (one line, no traceback).
        """
        comp = self.get(kind, name)
        given = dict(options or {})
        unknown = _unknown_option(comp.factory, given)
        if unknown is not None:
            raise OptionError(
                f"unknown option of {kind} '{name}'",
                key=unknown,
                value=given[unknown],
                accepted=_parameters(comp.factory),
            )
        try:
            return comp.factory(**given)
        except AcgError:
            raise
        except TypeError as exc:
            raise PluginError(
                f"{kind} '{name}' ({comp.plugin}) rejected its options {given!r}: {_one_line(exc)}"
            ) from None
        except Exception as exc:  # a plugin's own bug or check: one line, not a traceback
            raise PluginError(
                f"{kind} '{name}' ({comp.plugin}) could not be created with "
                f"options {given!r}: {_one_line(exc)}"
            ) from None


def _unknown_option(factory: Callable[..., Any], options: Mapping[str, Any]) -> str | None:
    """The first key of ``options`` that ``factory``'s signature cannot take as a keyword
    argument; ``None`` when it takes them all (or takes ``**kwargs``, or has no signature)."""
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):  # a builtin without a signature: let the call decide
        return None
    try:
        signature.bind_partial(**options)
    except TypeError:
        keywords = {n for n, p in signature.parameters.items() if p.kind in _KEYWORD}
        return next((key for key in options if key not in keywords), None)
    return None


def _parameters(factory: Callable[..., Any]) -> str:
    """The keyword options a factory accepts, for an "unknown option" message."""
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return "see the plugin's documentation"
    names = [p.name for p in params if p.kind in _KEYWORD]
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


def get_plugin_manager() -> PluginManager:
    """The process-wide plugin manager (created on first use)."""
    global _default
    if _default is None:
        _default = PluginManager()
    return _default
