"""``acg plan`` and ``acg baseline``."""

from __future__ import annotations

import os
import sys
from contextlib import ExitStack
from enum import Enum
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from ..components import build_components, probe_environments
from ..config import Config, load_config
from ..engine import Engine
from ..executor import make_executor
from ..store import RunStore
from ..tui import LiveView, PlainLog, format_steps
from . import user_errors

__all__ = ["register", "run_method"]

ConfigArg = Annotated[str, typer.Argument(help="the run's TOML configuration", show_default=False)]
OutOpt = Annotated[Optional[str], typer.Option("--out", help="run directory (default: runs/<config name>)")]
SeedOpt = Annotated[Optional[int], typer.Option("--seed", help="override run.seed")]
WorkersOpt = Annotated[Optional[int], typer.Option("--workers", help="attempts run concurrently (override run.workers)")]
ResumeOpt = Annotated[bool, typer.Option("--resume", help="continue the run in --out, reusing finished attempts")]
PlainOpt = Annotated[bool, typer.Option("--plain", help="one plain line per event instead of the live view")]


class Baseline(str, Enum):
    scratch = "scratch"
    direct = "direct"


def default_out(config_path: str) -> str:
    return str(Path("runs") / Path(config_path).stem)


def run_method(method: str, config: str, out: str | None, seed: int | None, workers: int | None,
               resume: bool, plain: bool) -> tuple[dict[str, Any], Config, str]:
    """Load, build, open the store and run ``method``; return (result, config, out)."""
    cfg = load_config(config).with_overrides(seed=seed, workers=workers)
    components = build_components(cfg)
    probe_environments(components)
    out = out or default_out(config)
    store = RunStore(out, cfg.fingerprint(), cfg.to_dict(), resume=resume, method=method)
    live = not plain and sys.stdout.isatty() and os.environ.get("TERM") != "dumb"
    with ExitStack() as stack:
        executor = stack.enter_context(make_executor(cfg.workers))
        view = stack.enter_context(LiveView() if live else PlainLog())
        engine = Engine(components, store, executor, [view])
        result = engine.plan() if method == "plan" else engine.baseline(method)
    store.close()
    return result, cfg, out


def register(app: typer.Typer) -> None:
    @app.command()
    @user_errors
    def plan(config: ConfigArg, out: OutOpt = None, seed: SeedOpt = None, workers: WorkersOpt = None,
             resume: ResumeOpt = False, plain: PlainOpt = False) -> None:
        """Run Algorithm 1: learn the initial task, then iterate until the target is solved.

        Writes DIR/curriculum.json (schema acg.curriculum/1) and DIR/run.sqlite.
        """
        result, _, out_dir = run_method("plan", config, out, seed, workers, resume, plain)
        status = result["status"]
        labels = " → ".join(step["label"] for step in result["curriculum"]) or "-"
        totals = result["totals"]
        typer.echo(f"status: {status}")
        typer.echo(f"curriculum: {labels}")
        typer.echo(f"path timesteps: {totals['path_timesteps']} ({format_steps(totals['path_timesteps'])}); "
                   f"search timesteps: {totals['search_timesteps']} ({format_steps(totals['search_timesteps'])}); "
                   f"wall: {totals['wall_seconds']:.1f}s")
        if "error" in result:
            typer.echo(f"reason: {result['error']}", err=True)
        typer.echo(f"wrote {Path(out_dir) / 'curriculum.json'}")
        raise typer.Exit(0 if status == "solved" else 1)

    @app.command()
    @user_errors
    def baseline(kind: Annotated[Baseline, typer.Argument(help="scratch: every task from scratch; "
                                                          "direct: every task from π_0")],
                 config: ConfigArg, out: OutOpt = None, seed: SeedOpt = None,
                 workers: WorkersOpt = None, resume: ResumeOpt = False,
                 plain: PlainOpt = False) -> None:
        """Run a baseline on every task of the space; writes DIR/scratch.json or DIR/direct.json."""
        result, _, out_dir = run_method(kind.value, config, out, seed, workers, resume, plain)
        solved = sum(1 for t in result["tasks"] if t["solved"])
        target = next((t for t in result["tasks"] if t["params"] == result["target"]), None)
        typer.echo(f"status: {result['status']}; {solved}/{len(result['tasks'])} tasks solved")
        if target is not None:
            typer.echo(f"target {target['label']}: {'solved' if target['solved'] else 'not solved'} "
                       f"in {target['timesteps']} timesteps")
        if "error" in result:
            typer.echo(f"reason: {result['error']}", err=True)
        typer.echo(f"wrote {Path(out_dir) / (kind.value + '.json')}")
        raise typer.Exit(1 if result["status"] == "failed" else 0)
