"""``acg train CURRICULUM_JSON...``: replay found curricula with new seeds, beside the direct
and scratch baselines on their target (:mod:`acg_core.session.train`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from acg_core.cli.common import user_errors
from acg_core.config.resolve import load_config
from acg_core.execution import make_executor
from acg_core.seeding import MAX_SEEDS, check_seeds
from acg_core.session.train import DEFAULT_FIRST_SEED, Trainer, prepare, stored_config
from acg_core.tui import PlainLog

__all__ = ["app"]

app = typer.Typer()


@app.command()
@user_errors
def train(
    curricula: Annotated[
        list[str],
        typer.Argument(
            help="curriculum.json files (acg plan); several share π₀, direct and scratch",
            show_default=False,
        ),
    ],
    seeds: Annotated[
        int, typer.Option("--seeds", help=f"number of new seeds K (1 to {MAX_SEEDS})")
    ] = 5,
    first_seed: Annotated[
        int, typer.Option("--first-seed", help="the new seeds are first-seed + 0..K-1")
    ] = DEFAULT_FIRST_SEED,
    learner_config: Annotated[
        str | None,
        typer.Option(
            "--learner-config",
            help="train with this TOML configuration (learner, budgets, threshold; its space "
            "must hold the curriculum's tasks); default: the one the curriculum was found with",
        ),
    ] = None,
    out: Annotated[
        str | None, typer.Option("--out", help="replay directory (default: runs/train)")
    ] = None,
    budget: Annotated[
        int | None,
        typer.Option(
            "--budget",
            help="each curriculum step's and direct transfer's budget (run.budget); an attempt "
            "stops when solved, so this is 'until solved, up to N'",
        ),
    ] = None,
    scratch_budget: Annotated[
        int | None,
        typer.Option("--scratch-budget", help="the scratch baseline's budget (run.scratch_budget)"),
    ] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="attempts run concurrently (run.workers)")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="continue the replay in --out, reusing attempts")
    ] = False,
) -> None:
    """Train along saved curricula with new seeds, and direct transfer and scratch on the same
    seeds; writes DIR/train.json (schema acg.train/1). Then: acg report DIR.

    Exit 0 when every path finished (solved or not), 1 when an attempt failed, 2 for bad input.
    """
    new_seeds = check_seeds(first_seed, seeds, first_key="--first-seed")
    config = load_config(learner_config) if learner_config else None
    if budget is not None or scratch_budget is not None:
        config = (config or stored_config(curricula[0])).with_budgets(
            budget=budget, scratch_budget=scratch_budget
        )
    replay, components = prepare(curricula, config)
    cfg = replay.config.with_overrides(workers=workers)
    out_dir = Path(out or Path("runs") / "train")
    with PlainLog() as log:
        trainer = Trainer(
            replay,
            components,
            out_dir,
            new_seeds,
            resume=resume,
            config_path=learner_config,
            listeners=[log],
        )
        with make_executor(cfg.workers) as executor:
            result = trainer.run(executor)
    # imported here: the report's figures load matplotlib, which every other command (and
    # the live view's first frame) would otherwise wait for
    from acg_core.report.train import train_lines

    for line in train_lines(result):
        typer.echo(line)
    typer.echo(f"wrote {trainer.path}; the report: acg report {out_dir}")
    raise typer.Exit(1 if result.status == "failed" else 0)
