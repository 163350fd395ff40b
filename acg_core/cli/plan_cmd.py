"""``acg plan`` and ``acg baseline``."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from acg_core.cli.common import ExecutorOpt, RayAddressOpt, live_output, user_errors
from acg_core.config.resolve import load_config
from acg_core.errors import ConfigError
from acg_core.formatting import format_steps
from acg_core.results import BaselineResult, Curriculum, MethodResult
from acg_core.session.run import run_method
from acg_core.storage.directory import RunDirectory
from acg_core.tui import LiveView, PlainLog

__all__ = ["app", "default_out", "run_from_cli"]

app = typer.Typer()

ConfigArg = Annotated[str, typer.Argument(help="the run's TOML configuration", show_default=False)]
OutOpt = Annotated[
    str | None, typer.Option("--out", help="run directory (default: runs/<config name>)")
]
SeedOpt = Annotated[int | None, typer.Option("--seed", help="override run.seed")]
WorkersOpt = Annotated[
    int | None, typer.Option("--workers", help="attempts run concurrently (override run.workers)")
]
ResumeOpt = Annotated[
    bool, typer.Option("--resume", help="continue the run in --out, reusing finished attempts")
]
PlainOpt = Annotated[
    bool, typer.Option("--plain", help="one plain line per event instead of the live view")
]


ScratchTasksOpt = Annotated[
    str | None,
    typer.Option(
        "--scratch-tasks",
        help="the scratch baseline's tasks: all (Fig. 3) or target (override run.scratch_tasks)",
    ),
]


class Baseline(StrEnum):
    scratch = "scratch"
    direct = "direct"


def default_out(config_path: str) -> str:
    return str(Path("runs") / Path(config_path).stem)


@dataclass(frozen=True)
class Where:
    """Where attempts run: the command line's ``--workers``, ``--executor``, ``--ray-address``."""

    workers: int | None = None
    executor: str | None = None
    ray_address: str | None = None


def run_from_cli(
    method: str,
    config: str,
    out: str | None,
    seed: int | None,
    where: Where,
    resume: bool,
    plain: bool,
    scratch_tasks: str | None = None,
) -> tuple[MethodResult, Path]:
    """Load the configuration with the command line's overrides and
    :func:`~acg_core.session.run.run_method` it (which refuses what cannot run before anything
    is started) with the live view or the plain log; return the result and where its file
    was written. With ``[evaluation]`` the method's policies are then evaluated on the
    held-out test set (``docs/evaluation.md``)."""
    cfg = load_config(config).with_overrides(
        seed=seed,
        workers=where.workers,
        executor=where.executor,
        ray_address=where.ray_address,
        scratch_tasks=scratch_tasks,
    )
    if out is not None and not out.strip():
        raise ConfigError("must not be empty", key="--out", value=out, accepted="a directory path")
    directory = RunDirectory(out if out is not None else default_out(config))
    view = LiveView(title=f"acg {method}") if live_output(plain) else PlainLog()
    # open at once: the live view says "starting…" while the run is put together, and erases
    # it when the run is refused before its first event
    with view:
        result = run_method(
            cfg, directory, method, resume=resume, listeners=[view], probe=True, held_out=True
        )
    return result, directory.result_file(method)


@app.command()
@user_errors
def plan(
    config: ConfigArg,
    out: OutOpt = None,
    seed: SeedOpt = None,
    workers: WorkersOpt = None,
    resume: ResumeOpt = False,
    plain: PlainOpt = False,
    executor: ExecutorOpt = None,
    ray_address: RayAddressOpt = None,
) -> None:
    """Run Algorithm 1: learn the initial task, then iterate until the target is solved.

    Writes DIR/curriculum.json (schema acg.curriculum/1) and DIR/run.sqlite.
    """
    result, written = run_from_cli(
        "plan", config, out, seed, Where(workers, executor, ray_address), resume, plain
    )
    assert isinstance(result, Curriculum)
    totals = result.totals
    typer.echo(f"status: {result.status}")
    typer.echo(f"curriculum: {' → '.join(result.labels) or '-'}")
    typer.echo(
        f"path timesteps: {totals.path_timesteps} ({format_steps(totals.path_timesteps)}); "
        f"search timesteps: {totals.search_timesteps} "
        f"({format_steps(totals.search_timesteps)}); wall: {totals.wall_seconds:.1f}s"
    )
    if result.error is not None:
        typer.echo(f"reason: {result.error}", err=True)
    typer.echo(f"wrote {written}")
    raise typer.Exit(0 if result.solved else 1)


@app.command()
@user_errors
def baseline(
    kind: Annotated[
        Baseline,
        typer.Argument(help="scratch: every task from scratch; direct: every task from π_0"),
    ],
    config: ConfigArg,
    out: OutOpt = None,
    seed: SeedOpt = None,
    workers: WorkersOpt = None,
    resume: ResumeOpt = False,
    plain: PlainOpt = False,
    scratch_tasks: ScratchTasksOpt = None,
    executor: ExecutorOpt = None,
    ray_address: RayAddressOpt = None,
) -> None:
    """Run a baseline on every task of the space; writes DIR/scratch.json or DIR/direct.json."""
    result, written = run_from_cli(
        kind.value,
        config,
        out,
        seed,
        Where(workers, executor, ray_address),
        resume,
        plain,
        scratch_tasks,
    )
    assert isinstance(result, BaselineResult)
    typer.echo(f"status: {result.status}; {result.solved_count}/{len(result.tasks)} tasks solved")
    target = result.target_row
    if target is not None:
        typer.echo(
            f"target {target.label}: {'solved' if target.solved else 'not solved'} "
            f"in {target.timesteps} timesteps"
        )
    if result.error is not None:
        typer.echo(f"reason: {result.error}", err=True)
    typer.echo(f"wrote {written}")
    raise typer.Exit(1 if result.status == "failed" else 0)
