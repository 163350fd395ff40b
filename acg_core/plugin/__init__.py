"""The plugin system: how to write an ``acg`` plugin.

A plugin is an importable module (or object) with hook implementations, published under the
entry-point group ``acg``::

    # my_acg_plugin.py
    from acg_core.plugin import Registry, impl

    @impl
    def acg_register_learners(register: Registry) -> None:
        register.add("my-learner", MyLearner, description="PPO with my tricks")

    # pyproject.toml of your distribution
    [project.entry-points.acg]
    my-plugin = "my_acg_plugin"

There is one registration hook per plugin kind -- ``acg_register_parametrisers``,
``acg_register_simulators``, ``acg_register_learners``, ``acg_register_costs`` -- each receiving a
:class:`~acg_core.plugin.registry.Registry`. The kinds, their hooks and their interfaces are
declared once, in :data:`acg_core.plugin.kinds.KINDS`. The factory you register is called with
the config table's options as keyword arguments (``MyLearner(**options)``) and must return a
picklable component implementing the matching interface of :mod:`acg_core.interfaces`. An option
the factory's signature does not accept is reported for you; a factory taking ``**options``
receives everything and rejects unknown or invalid options itself, by raising
:class:`acg_core.errors.OptionError`.

Check a plugin with ``acg plugins check NAME`` or the contract suites in :mod:`acg_core.testing`.

Environment variables:

``ACG_DISABLE_PLUGIN_AUTOLOAD=1``
    load no entry points at all (register plugins yourself with ``PluginManager.register``).
``ACG_BLOCK_PLUGINS=name1,name2``
    skip these entry points (by entry-point name).

The default plugins of this project (``toy``, ``costs``, ``pendulum``, ``sb3``) are entry points
of the ``acg`` distribution and get no back door.
"""

from __future__ import annotations

import pluggy

from acg_core.plugin.registry import Registry

__all__ = ["PROJECT", "Registry", "hookimpl", "hookspec", "impl"]

PROJECT = "acg"

#: Marks a hook implementation: ``@impl def acg_register_learners(register): ...``.
impl = pluggy.HookimplMarker(PROJECT)
hookimpl = impl
#: Marks a hook specification (used by :mod:`acg_core.plugin.spec`).
hookspec = pluggy.HookspecMarker(PROJECT)
