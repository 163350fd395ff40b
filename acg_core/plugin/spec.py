"""Hook specifications. Every hook name starts with ``acg_``.

Each registration hook is called once, when the plugin manager is first asked for a component,
with a :class:`~acg_core.plugin.registry.Registry` for one plugin kind. Return values are
ignored. Each hook belongs to one record of :data:`acg_core.plugin.kinds.KINDS`, which names
the kind, its interface and its config table; a meta test keeps the two in step.
"""

from __future__ import annotations

from acg_core.plugin import hookspec
from acg_core.plugin.kinds import KINDS
from acg_core.plugin.registry import Registry

__all__ = [
    "HOOKS",
    "acg_register_costs",
    "acg_register_curricula",
    "acg_register_learners",
    "acg_register_parametrisers",
    "acg_register_simulators",
    "acg_register_strategies",
]


@hookspec
def acg_register_parametrisers(register: Registry) -> None:
    """Register task parametrisers.

    :param register: call ``register.add(name, factory, description=...)`` once per
        parametriser; ``factory(**options)`` returns an
        :class:`acg_core.interfaces.Parametriser`.

    .. versionadded:: 0.1
    """


@hookspec
def acg_register_simulators(register: Registry) -> None:
    """Register simulators (physics backends).

    :param register: ``register.add(name, factory, description=...)``; ``factory(**options)``
        returns an :class:`acg_core.interfaces.Simulator`.

    .. versionadded:: 0.1
    """


@hookspec
def acg_register_learners(register: Registry) -> None:
    """Register learners.

    :param register: ``register.add(name, factory, description=...)``; ``factory(**options)``
        returns an :class:`acg_core.interfaces.Learner`.

    .. versionadded:: 0.1
    """


@hookspec
def acg_register_costs(register: Registry) -> None:
    """Register cost functions.

    :param register: ``register.add(name, factory, description=...)``; ``factory(**options)``
        returns an :class:`acg_core.interfaces.CostFunction`.

    .. versionadded:: 0.1
    """


#: plugin kind -> the hook that registers it (read from :data:`~acg_core.plugin.kinds.KINDS`)
@hookspec
def acg_register_strategies(register: Registry) -> None:
    """Register search strategies.

    :param register: ``register.add(name, factory, description=...)``; ``factory(**options)``
        returns an :class:`acg_core.strategy.Strategy`.

    .. versionadded:: 0.2
    """


@hookspec
def acg_register_curricula(register: Registry) -> None:
    """Register episode-level curricula (the methods ``[study] methods`` may name besides
    ``plan``, ``direct`` and ``scratch``; ``docs/curricula.md``).

    :param register: ``register.add(name, factory, description=...)``; ``factory(**options)``
        returns an :class:`acg_core.interfaces.EpisodeCurriculum`.

    .. versionadded:: 0.3
    """


HOOKS: dict[str, str] = {k.name: k.hook for k in KINDS}
