"""The ``acg`` command line.

``acg plan``, ``acg baseline``, ``acg plugins list|check``, ``acg config check``, ``acg report``.
Every user error exits with code 2 and one line on stderr naming file, key, value and what is
accepted; nothing already stored is lost.

Exit codes: 0 done (``plan``: target solved), 1 the run failed or is stuck, 2 bad input,
130 interrupted (resume with ``--resume``).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from functools import wraps
from typing import Any, TypeVar

import typer

from ..errors import AcgError

__all__ = ["app", "main"]

F = TypeVar("F", bound=Callable[..., Any])


def user_errors(func: F) -> F:
    """Turn :class:`AcgError` into one line on stderr and exit code 2."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except AcgError as exc:
            typer.echo(f"acg: error: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            typer.echo("acg: interrupted; finished attempts are stored, continue with --resume",
                       err=True)
            raise typer.Exit(130) from None

    return wrapper  # type: ignore[return-value]


app = typer.Typer(
    name="acg",
    help="Autonomous curriculum generation: find a curriculum of intermediate tasks that makes "
    "learning a hard target task cheaper.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

from . import config_cmd, plan_cmd, plugins_cmd, report_cmd, study_cmd  # noqa: E402

app.add_typer(plugins_cmd.app, name="plugins")
app.add_typer(config_cmd.app, name="config")
plan_cmd.register(app)
report_cmd.register(app)
study_cmd.register(app)


def main() -> None:
    """Console-script entry point."""
    app(prog_name="acg")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
