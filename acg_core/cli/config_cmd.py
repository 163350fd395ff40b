"""``acg config check``."""

from __future__ import annotations

from typing import Annotated

import typer

from acg_core.cli.common import user_errors
from acg_core.config.components import build_components, probe_environments
from acg_core.config.loader import read_config
from acg_core.config.resolve import resolve_options
from acg_core.config.space_types import choice_lines
from acg_core.evaluation.testset import held_out_set
from acg_core.formatting import count
from acg_core.session.run import check_libraries
from acg_core.task import TaskSpace

__all__ = ["app"]

app = typer.Typer(help="Validate configurations.", no_args_is_help=True)


@app.command("check")
@user_errors
def check(
    config: Annotated[str, typer.Argument(help="the TOML configuration")],
    show: Annotated[
        bool,
        typer.Option(
            "--show",
            help="also print the learner's resolved options and where each came from "
            '(zoo, user, default: [learner] hyperparams = "zoo")',
        ),
    ] = False,
) -> None:
    """Validate CONFIG fully (plugins, options, ranges, and that the simulator builds the
    initial and the target task's environments) without training anything."""
    resolved = resolve_options(read_config(config))
    cfg = resolved.config
    comps = build_components(cfg)
    check_libraries(comps)  # as for Algorithm 1, which transfers
    environments = probe_environments(comps)
    space = comps.space
    typer.echo(f"{config}: ok")
    typer.echo(f"  space: {_space_line(space)}")
    for line in choice_lines(space, comps.parametriser.parameters()):
        typer.echo(f"  choices {line}")
    typer.echo(
        f"  budget {cfg.budget}, initial budget {cfg.initial_budget}, "
        f"threshold {cfg.threshold:g}, seed {cfg.seed}"
    )
    for kind, c in cfg.components.items():  # one table per plugin kind, in the kinds' order
        opts = ", ".join(f"{k}={v!r}" for k, v in c.options.items())
        typer.echo(f"  {kind}: {c.name}" + (f" ({opts})" if opts else ""))
    for line in environments:
        typer.echo(f"  environment {line}")
    if cfg.evaluation is not None:
        every = cfg.evaluation.every
        when = f"checkpoints every {every} timesteps" if every else "final policies only"
        test_set = held_out_set(cfg.evaluation, space)
        typer.echo(f"  held-out test set: {test_set.describe()} ({when})")
    typer.echo(f"  fingerprint {cfg.fingerprint()}")
    if show:
        _show(resolved.lines, cfg.learner.options)


def _show(lines: tuple[str, ...], options: dict[str, object]) -> None:
    """The resolution's own lines, else the learner's options as written (all the user's)."""
    if not lines:
        typer.echo("  learner options (as written; no hyperparams source):")
        lines = tuple(f"{k} = {v!r}  (user)" for k, v in options.items())
    for line in lines:
        typer.echo(f"    {line}")


def _space_line(space: TaskSpace) -> str:
    """``9 tasks (m 3 values 1…1.5, ...)``; a box: its ranges and its grid, if it has one."""
    ends = f"initial {space.initial.label}, target {space.target.label}"
    grid = ", ".join(
        f"{d.name} {count(len(d.values), 'value')} {d.values[0]:g}…{d.values[-1]:g}"
        for d in space.dimensions
    )
    if not space.is_box:
        return f"{count(len(space), 'task')} ({grid}); {ends}"
    ranges = ", ".join(f"{d.name} in [{d.bounds[0]:g}, {d.bounds[1]:g}]" for d in space.dimensions)
    on = f"a grid of {count(len(space), 'task')} ({grid})" if space.grid else "no grid"
    return f"a box ({ranges}), {on}; {ends}"
