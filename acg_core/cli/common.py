"""What every ``acg`` command shares: the user-error wrapper (exit codes 2, 130, 143), the
signal handlers it installs, and the choice between the live view and the plain log.

Signals: every command installs its own handlers for SIGINT and SIGTERM, so Ctrl-C means exit
130 (SIGTERM 143) however ``acg`` was started, also from a context that ignores SIGINT (a
background job of a script, ``trap '' INT``). The first signal stops the run in order
(workers told to stop and given a grace, the store closed, result files written); a second
one, while that is under way, kills the workers and exits at once with its own code.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import os
import signal
import sqlite3
import sys
import threading
from collections.abc import Callable, Sequence
from functools import wraps
from typing import Annotated, Any, TypeVar

import typer
from typer.core import TyperGroup

try:  # typer >= 0.22 carries its own copy of click
    from typer._click.exceptions import ClickException, NoArgsIsHelpError, UsageError
except ImportError:  # pragma: no cover - older typer on click itself
    from click.exceptions import (  # type: ignore[assignment]
        ClickException,
        NoArgsIsHelpError,
        UsageError,
    )

from acg_core.errors import AcgError
from acg_core.execution.api import FULL_ERRNOS, disk_full
from acg_core.execution.pool import kill_workers

__all__ = [
    "ExecutorOpt",
    "OneLineErrors",
    "RayAddressOpt",
    "Terminated",
    "live_output",
    "user_errors",
]

ExecutorOpt = Annotated[
    str | None,
    typer.Option(
        "--executor",
        help="where attempts run: local (this machine) or ray (override run.executor)",
    ),
]
RayAddressOpt = Annotated[
    str | None,
    typer.Option(
        "--ray-address",
        help="join this Ray cluster: auto or HOST:PORT (default: start a local Ray instance)",
    ),
]

F = TypeVar("F", bound=Callable[..., Any])


class _Echo(logging.Handler):
    """The ``acg`` logger's warnings as ``acg: warning: ...`` lines on (the current) stderr."""

    def emit(self, record: logging.LogRecord) -> None:
        typer.echo(f"acg: {record.levelname.lower()}: {record.getMessage()}", err=True)


def _log_to_stderr() -> None:
    log = logging.getLogger("acg")
    if not any(isinstance(h, _Echo) for h in log.handlers):
        log.addHandler(_Echo(logging.WARNING))


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be, so that it stops a run the same orderly way
    (workers told to stop, the store closed, ``study.json`` written)."""


#: the exit code of ``acg`` ended by each signal
_EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}


class _Signals:
    """The handlers of one command: the first SIGINT raises :class:`KeyboardInterrupt`, the
    first SIGTERM :class:`Terminated`; any signal after that (the orderly stop is under way:
    the workers' grace, the store closing) kills the workers and exits at once."""

    def __init__(self) -> None:
        self.stopping = False
        self.previous: dict[int, Any] = {}

    def install(self) -> None:
        for signum in _EXIT_CODES:
            self.previous[signum] = signal.signal(signum, self.handle)

    def restore(self) -> None:
        for signum, handler in self.previous.items():
            signal.signal(signum, handler)

    def handle(self, signum: int, frame: Any) -> None:
        if not self.stopping:
            self.stopping = True
            raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()
        kill_workers()
        with contextlib.suppress(Exception):  # a write may be under way: best effort
            sys.stdout.flush()
        what = "terminated" if signum == signal.SIGTERM else "interrupted"
        line = (
            f"acg: {what} again: workers stopped at once; finished attempts are stored, "
            "continue with --resume\n"
        )
        with contextlib.suppress(OSError):
            os.write(2, line.encode())
        os._exit(_EXIT_CODES[signal.Signals(signum)])


def user_errors(func: F) -> F:
    """Turn :class:`AcgError` and a full disk (no space, quota, ``ulimit -f``) into one line on
    stderr and exit code 2, Ctrl-C into 130 and SIGTERM into 143 (a second signal during the
    orderly stop: at once)."""

    @wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        _log_to_stderr()
        signals = None
        if threading.current_thread() is threading.main_thread():
            signals = _Signals()
            signals.install()
        try:
            return func(*args, **kwargs)
        except AcgError as exc:
            typer.echo(f"acg: error: {exc}", err=True)
            raise typer.Exit(exc.exit_code) from None
        except (OSError, sqlite3.Error) as exc:
            full = disk_full(exc)
            if full is None:
                raise
            typer.echo(f"acg: error: {_full_line(full)}", err=True)
            raise typer.Exit(2) from None
        except KeyboardInterrupt as exc:
            what, code = (
                ("terminated", 143) if isinstance(exc, Terminated) else ("interrupted", 130)
            )
            typer.echo(
                f"acg: {what}; finished attempts are stored, continue with --resume", err=True
            )
            raise typer.Exit(code) from None
        finally:
            if signals is not None:
                signals.restore()

    return wrapper  # type: ignore[return-value]


def _full_line(exc: BaseException) -> str:
    """The one line of a full disk: where, what, and what to do."""
    if isinstance(exc, OSError):
        where = f"{exc.filename}: " if exc.filename else "writing a file: "
        what = FULL_ERRNOS.get(exc.errno or 0, "no space left on device")
        if exc.errno == errno.EFBIG:
            what += " (over the file size limit: ulimit -f)"
    elif getattr(exc, "sqlite_errorname", "") == "SQLITE_FULL":
        where, what = "the run's store (run.sqlite): ", f"no space left on device ({exc})"
    else:  # SQLite's own I/O error: the errno is not handed on
        name = getattr(exc, "sqlite_errorname", "SQLITE_IOERR")
        where = "the run's store (run.sqlite): "
        what = (
            f"a write failed ({name}: {exc}; no space left on device, or over the file size "
            "limit: ulimit -f)"
        )
    return (
        f"{where}{what}; what was stored is kept (the store rolls back a change it could not "
        "finish): free some space and run the command again (--resume continues a run)"
    )


class OneLineErrors(TyperGroup):
    """The ``acg`` group: click's usage errors (an unknown option, a missing argument, a value
    of the wrong type) as the one documented line ``acg: error: ...`` with exit code 2, instead
    of a usage block and a boxed panel."""

    def main(
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        windows_expand_args: bool = True,
        **extra: Any,
    ) -> Any:
        def run(standalone: bool) -> Any:
            return super(OneLineErrors, self).main(
                args, prog_name, complete_var, standalone, windows_expand_args, **extra
            )

        if not standalone_mode:
            return run(False)
        try:
            code = run(False)
        except NoArgsIsHelpError as exc:
            exc.show()  # ``acg`` alone, or ``acg plugins``: the help, as before
            sys.exit(exc.exit_code)
        except UsageError as exc:
            where = f"{exc.ctx.command_path}: " if exc.ctx is not None else ""
            hint = f" (see {exc.ctx.command_path} --help)" if exc.ctx is not None else ""
            typer.echo(f"acg: error: {where}{exc.format_message()}{hint}", err=True)
            sys.exit(2)
        except ClickException as exc:
            typer.echo(f"acg: error: {exc.format_message()}", err=True)
            sys.exit(exc.exit_code)
        except typer.Abort:
            typer.echo("acg: aborted", err=True)
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


def live_output(plain: bool) -> bool:
    """The live view, unless ``--plain`` or stdout is not a terminal."""
    return not plain and sys.stdout.isatty() and os.environ.get("TERM") != "dumb"
