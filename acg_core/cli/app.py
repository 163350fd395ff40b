"""The ``acg`` application: the command groups composed into one ``typer.Typer``, and the
console-script entry point (the package's face hands both on)."""

from __future__ import annotations

import typer

from acg_core.cli import (
    config_cmd,
    plan_cmd,
    plugins_cmd,
    render_cmd,
    report_cmd,
    study_cmd,
    train_cmd,
)
from acg_core.cli.common import OneLineErrors

__all__ = ["app", "main"]

app = typer.Typer(
    name="acg",
    cls=OneLineErrors,
    help="Autonomous curriculum generation: find a curriculum of intermediate tasks that makes "
    "learning a hard target task cheaper.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)
app.add_typer(plugins_cmd.app, name="plugins")
app.add_typer(config_cmd.app, name="config")
app.add_typer(plan_cmd.app)
app.add_typer(report_cmd.app)
app.add_typer(study_cmd.app)
app.add_typer(train_cmd.app)
app.add_typer(render_cmd.app)


def main() -> None:
    """Console-script entry point."""
    app(prog_name="acg")
