"""The ``acg`` command line.

``acg plan``, ``acg baseline``, ``acg plugins list|check``, ``acg config check``, ``acg report``.
Every user error exits with code 2 and one line on stderr naming file, key, value and what is
accepted; nothing already stored is lost.

Exit codes: 0 done (``plan``: target solved), 1 the run failed or is stuck, 2 bad input,
130 interrupted (Ctrl-C, SIGINT) and 143 terminated (SIGTERM, what ``kill`` and cluster
schedulers send); both stop the same orderly way, and the run resumes with ``--resume``.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable
from functools import wraps
from typing import Any, TypeVar

import typer

from ..errors import AcgError

__all__ = ["app", "main"]

F = TypeVar("F", bound=Callable[..., Any])


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be, so that it stops a run the same orderly way
    (workers told to stop, the store closed, ``study.json`` written)."""


def _terminate(signum: int, frame: Any) -> None:
    raise Terminated()


def user_errors(func: F) -> F:
    """Turn :class:`AcgError` into one line on stderr and exit code 2, Ctrl-C into 130 and
    SIGTERM into 143."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        previous = None
        if threading.current_thread() is threading.main_thread():
            previous = signal.signal(signal.SIGTERM, _terminate)
        try:
            return func(*args, **kwargs)
        except AcgError as exc:
            typer.echo(f"acg: error: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt as exc:
            what, code = ("terminated", 143) if isinstance(exc, Terminated) else ("interrupted", 130)
            typer.echo(f"acg: {what}; finished attempts are stored, continue with --resume",
                       err=True)
            raise typer.Exit(code) from None
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)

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
