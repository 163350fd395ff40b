"""The ``acg`` command line.

``acg plan``, ``acg baseline``, ``acg study``, ``acg train``, ``acg plugins list|check``,
``acg config check``, ``acg report``, ``acg render``.
Every user error exits with code 2 and one line on stderr naming file, key, value and what is
accepted; nothing already stored is lost.

Exit codes: 0 done (``plan``: target solved), 1 the run failed or is stuck, 2 bad input,
130 interrupted (Ctrl-C, SIGINT) and 143 terminated (SIGTERM, what ``kill`` and cluster
schedulers send); both stop the same orderly way, and the run resumes with ``--resume``.
"""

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
from acg_core.cli.common import OneLineErrors, Terminated, user_errors

__all__ = ["Terminated", "app", "main", "user_errors"]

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


if __name__ == "__main__":  # pragma: no cover
    main()
