"""The plugin kinds: the one place a kind is declared.

Every other module -- the config loader, the plugin manager, the hook specifications'
consumers, :mod:`acg_core.config.components` and the CLI -- reads :data:`KINDS`. Adding a kind means
adding one :class:`Kind` record here, its hook specification in :mod:`acg_core.plugin.spec`
and its interface (:mod:`acg_core.interfaces`, or :mod:`acg_core.strategy` for the search
strategies); a meta test checks that the records and the hook specifications agree. A config
without an optional kind's table uses the kind's default (``linear``, ``algorithm1``). The
``curriculum`` kind is not configured per run but per study method (``[curricula.<method>]``).

This module imports only the interfaces (which import no plugin code and no heavy library),
so the config loader can read it cheaply.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from acg_core.errors import PluginError
from acg_core.interfaces import (
    CostFunction,
    EpisodeCurriculum,
    Learner,
    Parametriser,
    Simulator,
    Strategy,
)

__all__ = ["KINDS", "NAMES", "Kind", "get_kind"]


@dataclass(frozen=True)
class Kind:
    """One plugin kind.

    :param name: the kind's name; also the name of its config table (``[learner]``).
    :param hook: the registration hook's name (starts with ``acg_``).
    :param interface: the class every component of this kind must be an instance of.
    :param description: one line saying what a component of this kind does.
    :param default: the component used when the config has no table of this kind; ``None``
        when the table is required.
    :param per_run: a run has exactly one component of this kind, configured by the table
        ``[<name>]``; ``False`` for the kinds a config names per method instead (curricula:
        ``[curricula.<method>]``, :mod:`acg_core.methods`).
    """

    name: str
    hook: str
    interface: type
    description: str
    default: str | None = None
    per_run: bool = True

    @property
    def optional(self) -> bool:
        """Whether a config may leave this kind's table out (``default`` is then used, or, for
        a kind that is not ``per_run``, no component is made)."""
        return self.default is not None or not self.per_run


#: Every plugin kind, in the order the config, the manager and ``acg plugins list`` use.
KINDS: tuple[Kind, ...] = (
    Kind(
        "parametriser",
        "acg_register_parametrisers",
        Parametriser,
        "names a task family's parameters and turns a task into physics constants",
    ),
    Kind(
        "simulator",
        "acg_register_simulators",
        Simulator,
        "builds a gymnasium environment for a task's physics on one backend",
    ),
    Kind(
        "learner",
        "acg_register_learners",
        Learner,
        "trains a policy on a task within a budget, from scratch or from a prior",
    ),
    Kind(
        "cost",
        "acg_register_costs",
        CostFunction,
        "scores a solved attempt; the minimum is chosen",
        default="linear",
    ),
    Kind(
        "strategy",
        "acg_register_strategies",
        Strategy,
        "decides what to attempt in an iteration and which task to transfer from",
        default="algorithm1",
    ),
    Kind(
        "curriculum",
        "acg_register_curricula",
        EpisodeCurriculum,
        "chooses the task of every training episode while one agent trains (a study method)",
        per_run=False,
    ),
)

#: The kinds' names, in order.
NAMES: tuple[str, ...] = tuple(k.name for k in KINDS)


_BY_NAME: Mapping[str, Kind] = {k.name: k for k in KINDS}


def get_kind(name: str) -> Kind:
    """The record of kind ``name``; :class:`PluginError` listing the kinds when it is unknown."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise PluginError(f"unknown plugin kind {name!r} (accepted: {', '.join(NAMES)})") from None
