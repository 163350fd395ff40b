"""``acg plugins list`` and ``acg plugins check``."""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Annotated, Any

import typer
from rich import box
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from acg_core.cli.common import user_errors
from acg_core.config.loader import MAX_INTEGER, PER_RUN
from acg_core.config.resolve import load_config
from acg_core.errors import OptionError, PluginError
from acg_core.plugin.manager import KINDS, get_plugin_manager
from acg_core.validate import integer

__all__ = ["app"]

app = typer.Typer(help="List and check installed plugins.", no_args_is_help=True)


@app.command("list")
@user_errors
def list_plugins(
    as_json: Annotated[bool, typer.Option("--json", help="machine-readable output")] = False,
) -> None:
    """Every component: kind, name, providing plugin, distribution and version."""
    pm = get_plugin_manager()
    comps = pm.components()
    if as_json:
        typer.echo(
            json.dumps(
                {
                    "components": [c.to_dict() for c in comps],
                    "failures": [
                        {"plugin": f.plugin, "distribution": f.distribution, "error": f.error}
                        for f in pm.failures
                    ],
                },
                indent=2,
            )
        )
        return
    console = Console()
    for table in components_tables(comps):
        console.print(table)
    for f in pm.failures:
        typer.echo(f"failed to load plugin '{f.plugin}' ({f.distribution}): {f.error}", err=True)


def components_tables(comps: Sequence[Any]) -> list[Table]:
    """The components, one table per kind (its title), whose names are never cut: name and
    plugin stay whole, in columns of the same width in every table, and the terminal's
    remaining width goes to the description, which wraps. Every cell is plain text: a
    description's ``[low, high]`` or ``acg[batched]`` is not rich markup."""
    widths = {
        field: max((len(getattr(c, field)) for c in comps), default=0)
        for field in ("name", "plugin")
    }
    tables = []
    for kind in dict.fromkeys(c.kind for c in comps):
        table = Table(
            title=escape(kind),
            title_justify="left",
            title_style="bold",
            box=box.SIMPLE_HEAD,
            pad_edge=False,
        )
        table.add_column("name", no_wrap=True, min_width=widths["name"])
        table.add_column("plugin", no_wrap=True, min_width=widths["plugin"])
        table.add_column("distribution", overflow="fold")
        table.add_column("description", ratio=1, min_width=16, overflow="fold")
        for c in comps:
            if c.kind == kind:
                cells = (c.name, c.plugin, f"{c.distribution} {c.version}", c.description)
                table.add_row(*(escape(str(cell)) for cell in cells))
        tables.append(table)
    return tables


def _physics_for(sim: Any, config: str | None, sim_name: str) -> tuple[Any, str]:
    if config:
        from acg_core.config.components import build_components

        cfg = load_config(config)
        comps = build_components(cfg)
        return comps.parametriser.physics(comps.space.initial), f"initial task of {config}"
    default = getattr(sim, "default_physics", None)
    if callable(default):
        physics = default()
        if physics is not None:
            return physics, "the simulator's default_physics()"
    pm = get_plugin_manager()
    if sim_name in pm.names("parametriser"):
        from acg_core.task import Task

        par = pm.create("parametriser", sim_name, {})
        params = par.parameters()
        task = Task.of({d: params[d].default for d in par.default_dimensions()})
        return par.physics(task), f"defaults of parametriser '{sim_name}'"
    return None, ""


#: one contract check, ready to run: (its name, a call without arguments)
Check = tuple[str, Callable[[], object]]


def _parametriser_checks(comp: Any, name: str, config: str | None, budget: int) -> list[Check]:
    from acg_core.testing import checks

    return [(c.__name__, partial(c, comp)) for c in checks.PARAMETRISER_CHECKS]


def _simulator_checks(comp: Any, name: str, config: str | None, budget: int) -> list[Check] | None:
    from acg_core.testing import checks

    physics, source = _physics_for(comp, config, name)
    if physics is None:
        typer.echo("  skipped: no physics to build an environment from; pass --config")
        return None
    typer.echo(f"  physics: {source}")
    return [(c.__name__, partial(c, comp, physics)) for c in checks.SIMULATOR_CHECKS]


def _learner_checks(comp: Any, name: str, config: str | None, budget: int) -> list[Check]:
    from acg_core import testing
    from acg_core.testing import learner_checks

    factory = testing.point_mass_factory()
    env = factory()
    try:
        comp.check_spaces(env.observation_space, env.action_space, "point mass")
    except OptionError:  # a learner for discrete actions (dqn)
        factory = testing.point_mass_factory(discrete=True)
    finally:
        env.close()
    workdir = Path(tempfile.mkdtemp(prefix="acg-check-"))
    return [
        (c.__name__, partial(c, comp, factory, workdir, budget, 0.0))
        for c in learner_checks.LEARNER_CHECKS
    ]


def _cost_checks(comp: Any, name: str, config: str | None, budget: int) -> list[Check]:
    from acg_core.testing import learner_checks

    return [(c.__name__, partial(c, comp)) for c in learner_checks.COST_CHECKS]


def _strategy_checks(comp: Any, name: str, config: str | None, budget: int) -> list[Check]:
    from acg_core.testing import strategy_checks

    return [(c.__name__, partial(c, comp)) for c in strategy_checks.STRATEGY_CHECKS]


def _curriculum_checks(comp: Any, name: str, config: str | None, budget: int) -> list[Check]:
    from acg_core.testing import curriculum_checks

    return [(c.__name__, partial(c, comp)) for c in curriculum_checks.CURRICULUM_CHECKS]


#: plugin kind -> the contract checks of ``acg_core.testing`` for one of its components
#: (``None``: skipped, and the reason said)
_CHECKS: dict[str, Callable[[Any, str, str | None, int], list[Check] | None]] = {
    "parametriser": _parametriser_checks,
    "simulator": _simulator_checks,
    "learner": _learner_checks,
    "cost": _cost_checks,
    "strategy": _strategy_checks,
    "curriculum": _curriculum_checks,
}


def _run(checks: list[Check]) -> int:
    """Run ``checks``, one line each; the number that failed."""
    failures = 0
    for check_name, run in checks:
        try:
            run()
        except AssertionError as exc:
            failures += 1
            typer.echo(f"  FAIL {check_name}: {exc}")
        except Exception as exc:  # a crash is a failed check too, reported, not a traceback
            failures += 1
            typer.echo(f"  FAIL {check_name}: {type(exc).__name__}: {exc}")
        else:
            typer.echo(f"  ok   {check_name}")
    return failures


@app.command("check")
@user_errors
def check(
    name: Annotated[str, typer.Argument(help="component name (every kind that has it is checked)")],
    kind: Annotated[
        str | None, typer.Option("--kind", help=f"only this kind: {', '.join(KINDS)}")
    ] = None,
    config: Annotated[
        str | None, typer.Option("--config", help="take options and physics from this config")
    ] = None,
    budget: Annotated[
        int, typer.Option("--budget", help="timesteps per learner check attempt")
    ] = 300,
) -> None:
    """Run the contract checks of acg_core.testing on an installed component."""
    integer("--budget", budget, low=1, high=MAX_INTEGER, accepted="an integer >= 1 (timesteps)")
    pm = get_plugin_manager()
    kinds = [kind] if kind else [k for k in KINDS if name in pm.names(k)]
    if kind and kind not in KINDS:
        raise PluginError(f"unknown kind {kind!r} (accepted: {', '.join(KINDS)})")
    if not kinds:
        every = sorted({c.name for c in pm.components()})
        raise PluginError(f"no component named {name!r} (available: {', '.join(every)})")
    options: dict[str, dict[str, Any]] = {}
    if config:
        cfg = load_config(config)
        options = {k: cfg.component(k).options for k in PER_RUN if cfg.component(k).name == name}
        configured = [c.options for c in cfg.curricula if c.name == name]
        if configured:
            options["curriculum"] = configured[0]
    failures = 0
    for k in kinds:
        comp = pm.create(k, name, options.get(k, {}))
        typer.echo(f"{k} '{name}' ({pm.get(k, name).plugin}, {pm.get(k, name).distribution}):")
        make = _CHECKS.get(k)
        if make is None:
            typer.echo(f"  skipped: acg_core.testing has no contract checks for a {k}")
            continue
        checks = make(comp, name, config, budget)
        if checks is not None:
            failures += _run(checks)
    typer.echo(f"{failures} failed" if failures else "all checks passed")
    raise typer.Exit(1 if failures else 0)
