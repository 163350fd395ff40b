"""Turn a validated :class:`~acg_core.config.loader.Config` into live components.

Everything the plugins reject (an unknown name, an unknown option, a target outside the
parametriser's range) becomes a :class:`~acg_core.errors.ConfigError` naming the config file and
the key.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from acg_core.config.evaluation import check_evaluation
from acg_core.config.loader import Config
from acg_core.config.space_types import typed_space
from acg_core.errors import AcgError, ConfigError, OptionError, PluginError
from acg_core.interfaces import (
    CostFunction,
    EnvFactory,
    EpisodeCurriculum,
    Learner,
    ParameterSpec,
    Parametriser,
    Simulator,
    Strategy,
)
from acg_core.plugin.kinds import KINDS, get_kind
from acg_core.plugin.manager import PluginManager, get_plugin_manager
from acg_core.task import Task, TaskSpace

__all__ = ["Components", "build_components", "create_component", "probe_environments"]


@dataclass
class Components:
    """The run's task space and its components, one per plugin kind."""

    config: Config
    space: TaskSpace
    parametriser: Parametriser
    simulator: Simulator
    learner: Learner
    cost: CostFunction
    strategy: Strategy
    #: the curriculum methods' curricula, by method name (``[curricula.<method>]``)
    curricula: Mapping[str, EpisodeCurriculum] = field(default_factory=dict)

    def env_factory(self, task: Task) -> EnvFactory:
        """The picklable environment recipe for ``task``."""
        physics = self.parametriser.physics(task)
        return EnvFactory(self.simulator, task, physics, self.config.simulator.name)


def create_component(
    manager: PluginManager,
    kind: str,
    name: str,
    options: dict[str, Any],
    file: str,
    table: str | None = None,
) -> Any:
    """Construct one component and check that it implements its kind's interface; errors
    name ``file`` and ``table.key`` (``table``: the config table, default the kind's)."""
    table = table or kind
    try:
        component = manager.create(kind, name, options)
    except OptionError as exc:
        raise exc.located(file, prefix=table) from None
    except PluginError as exc:
        raise ConfigError(str(exc), file=file, key=f"{table}.name", value=name) from None
    expected = get_kind(kind).interface
    if not isinstance(component, expected):
        raise PluginError(
            f"{kind} '{name}' ({manager.get(kind, name).plugin}) returned "
            f"{type(component).__name__}, which does not implement {expected.__name__}"
        )
    return component


def probe_environments(components: Components) -> list[str]:
    """Build (and close) the environments of the initial and the target task, so that a
    simulator that cannot simulate the parametriser's physics, or a learner that cannot act in
    the environment's action space (:meth:`Learner.check_spaces`), is reported before any
    training.

    :returns: one line per task describing its observation and action spaces.
    :raises ConfigError: naming ``simulator.name`` and the simulator's error, or
        ``learner.name`` and the space the learner refused.
    """
    cfg = components.config
    lines = []
    for task in (components.space.initial, components.space.target):
        spaces = _spaces(components, task)
        lines.append(f"{task.label}: observation {spaces[0]}, action {spaces[1]}")
        try:
            components.learner.check_spaces(*spaces, task.label)
        except OptionError as exc:
            raise exc.located(cfg.path, prefix="learner") from None
    return lines


def _spaces(components: Components, task: Task) -> tuple[Any, Any]:
    """The observation and action space of ``task``'s environment (built and closed)."""
    cfg = components.config
    try:
        env = components.env_factory(task)()
        try:
            return env.observation_space, env.action_space
        finally:
            env.close()
    except Exception as exc:
        if isinstance(exc, AcgError):
            reason = str(exc)
        else:
            first = (str(exc).strip().splitlines() or [""])[0]
            reason = f"{type(exc).__name__}: {first}"
        raise ConfigError(
            f"cannot build an environment for task {task.label} from "
            f"parametriser '{cfg.parametriser.name}': {reason}",
            file=cfg.path,
            key="simulator.name",
            value=cfg.simulator.name,
        ) from None


def _check_dimensions(
    config: Config, space: TaskSpace, params: Mapping[str, ParameterSpec]
) -> None:
    """Every dimension is a parameter and its values (a box's ``low`` and ``high`` too) are in
    the parameter's range; the ends first: "the target is out of range" is the message the user
    needs."""
    for dim in space.dimensions:
        if dim.name not in params:
            raise ConfigError(
                f"not a parameter of parametriser '{config.parametriser.name}'",
                file=config.path,
                key=f"space.initial.{dim.name}",
                accepted=", ".join(params),
            )
        last = len(dim.values) - 1
        checks = [
            (dim.values[i], "initial" if i == 0 else "target" if i == last else "values")
            for i in (last, 0, *range(1, last))
        ]
        if dim.low is not None and dim.high is not None:
            checks += [(dim.low, "low"), (dim.high, "high")]
        for value, where in checks:
            try:
                params[dim.name].check(value)
            except OptionError as exc:
                raise ConfigError(
                    exc.detail,
                    file=config.path,
                    key=f"space.{where}.{dim.name}",
                    value=value,
                    accepted=exc.accepted,
                ) from None


def _checkpointing(manager: PluginManager) -> list[str]:
    """The installed learners whose class declares ``checkpoints = True`` (named when
    ``evaluation.every > 0`` is refused)."""
    return [
        c.name
        for c in manager.components("learner")
        if getattr(c.factory, "checkpoints", False) is True
    ]


def build_components(config: Config, manager: PluginManager | None = None) -> Components:
    """Create one component of every plugin kind, and check the task space against the
    parametriser's parameters and ranges."""
    manager = manager or get_plugin_manager()
    made = {
        kind.name: create_component(
            manager,
            kind.name,
            config.component(kind.name).name,
            config.component(kind.name).options,
            config.path,
        )
        for kind in KINDS
        if kind.per_run
    }
    curricula = {
        c.method: create_component(
            manager, "curriculum", c.name, c.options, config.path, f"curricula.{c.method}"
        )
        for c in config.curricula
    }
    parametriser: Parametriser = made["parametriser"]
    space = typed_space(config, parametriser.parameters())
    params = parametriser.parameters()
    _check_dimensions(config, space, params)
    corners: tuple[Task, ...] = (space.initial, space.target)
    if space.is_box:  # any point is a task: the parametriser must take the box's corners too
        low = Task.of(list(zip(space.names, space.low, strict=True)))
        high = Task.of(list(zip(space.names, space.high, strict=True)))
        corners += (low, high)
    for task in corners:
        try:
            parametriser.validate(task)
        except OptionError as exc:
            where = ("space.initial", "space.target", "space.low", "space.high")
            raise exc.located(config.path, prefix=where[corners.index(task)]) from None
    check_evaluation(
        config.evaluation,
        made["learner"],
        file=config.path,
        learner_name=config.learner.name,
        checkpointing=_checkpointing(manager),
    )
    for method, curriculum in curricula.items():
        if space.grid is None and not curriculum.continuous:
            raise ConfigError(
                f"is a box without a grid, but curriculum method '{method}' chooses among a "
                "grid's tasks",
                file=config.path,
                key="space",
                value="kind = 'box'",
                accepted="space.n (a grid inside the box), or a continuous curriculum",
            )
        try:
            curriculum.check(space)
        except OptionError as exc:
            raise exc.located(config.path, prefix=f"curricula.{method}") from None
    return Components(
        config,
        space,
        parametriser,
        made["simulator"],
        made["learner"],
        made["cost"],
        made["strategy"],
        curricula,
    )
