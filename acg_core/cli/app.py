"""The ``acg`` application: the command groups composed into one ``typer.Typer``, and the
console-script entry point (the package's face hands both on)."""

from __future__ import annotations

import os
import sys
from importlib import metadata
from typing import Annotated, Any, TextIO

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


def version() -> str:
    """acg's installed version (``unknown`` when run from a tree that is not installed)."""
    try:
        return metadata.version("acg")
    except metadata.PackageNotFoundError:
        return "unknown"


def _print_version(wanted: bool) -> None:
    if wanted:
        typer.echo(f"acg {version()}")
        raise typer.Exit(0)


@app.callback()
def _options(
    show_version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_print_version, is_eager=True, help="print acg's version and exit"
        ),
    ] = False,
) -> None:
    """Options of acg itself, before the command."""


app.add_typer(plugins_cmd.app, name="plugins")
app.add_typer(config_cmd.app, name="config")
app.add_typer(plan_cmd.app)
app.add_typer(report_cmd.app)
app.add_typer(study_cmd.app)
app.add_typer(train_cmd.app)
app.add_typer(render_cmd.app)


class _ReaderGone:
    """``sys.stdout`` that, once its reader has gone (``acg ... | head``: EPIPE), sends what
    follows to the null device, so that the command finishes its work and exits with its own
    status instead of dying of a closed pipe."""

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream

    def _gone(self) -> None:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, self._stream.fileno())
        finally:
            os.close(devnull)

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._gone()
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._gone()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def main() -> None:
    """Console-script entry point. A reader of the output that closes early costs nothing:
    the rest of the output is dropped, quietly, and the exit status is the command's."""
    stdout = sys.stdout
    if stdout is not None and not isinstance(stdout, _ReaderGone):
        sys.stdout = _ReaderGone(stdout)
    try:
        app(prog_name="acg")
    except BrokenPipeError:  # output that bypassed sys.stdout: the usual recipe
        _ReaderGone(stdout)._gone()
        sys.exit(1)
