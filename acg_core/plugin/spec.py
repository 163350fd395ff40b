"""Hook specifications. Every hook name starts with ``acg_``.

Each registration hook is called once, when the plugin manager is first asked for a component,
with a :class:`~acg_core.plugin.manager.Registry` for one plugin kind. Return values are ignored.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import hookspec

if TYPE_CHECKING:  # pragma: no cover
    from .manager import Registry

__all__ = [
    "acg_register_parametrisers",
    "acg_register_simulators",
    "acg_register_learners",
    "acg_register_costs",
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


#: plugin kind -> the hook that registers it
HOOKS = {
    "parametriser": "acg_register_parametrisers",
    "simulator": "acg_register_simulators",
    "learner": "acg_register_learners",
    "cost": "acg_register_costs",
}
