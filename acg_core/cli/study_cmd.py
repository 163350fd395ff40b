"""``acg study``: the scratch baseline, the direct baseline and Algorithm 1 for K seeds."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from acg_core.cli.common import ExecutorOpt, RayAddressOpt, live_output, user_errors
from acg_core.cli.plan_cmd import ScratchTasksOpt
from acg_core.config.components import build_components, probe_environments
from acg_core.config.resolve import load_config
from acg_core.execution import executor_for
from acg_core.formatting import count, format_seconds, format_steps
from acg_core.results import MethodSummary
from acg_core.seeding import MAX_SEEDS, check_seeds
from acg_core.session.study import Study, parse_methods
from acg_core.tui import StudyLog, StudyView

__all__ = ["app", "default_study_out"]

app = typer.Typer()

SeedsOpt = Annotated[
    int,
    typer.Option("--seeds", help=f"number of seeds K (1 to {MAX_SEEDS}): run.seed + 0..K-1"),
]
WorkersOpt = Annotated[
    int | None, typer.Option("--workers", help="attempts run concurrently (override run.workers)")
]
OutOpt = Annotated[
    str | None, typer.Option("--out", help="study directory (default: runs/<config name>-study)")
]
ResumeOpt = Annotated[
    bool, typer.Option("--resume", help="continue the study in --out, reusing finished attempts")
]
MethodsOpt = Annotated[
    str | None,
    typer.Option(
        "--methods",
        help="run only these, comma-separated (plan, direct, scratch, curriculum methods); "
        "the rest stay pending",
    ),
]
PlainOpt = Annotated[
    bool, typer.Option("--plain", help="one plain line per event instead of the live view")
]


def default_study_out(config_path: str) -> str:
    """``runs/<config stem>-study``: beside, not inside, ``acg plan``'s default directory."""
    return str(Path("runs") / f"{Path(config_path).stem}-study")


def _cell(m: MethodSummary) -> str:
    if m.status in ("pending", "interrupted"):
        return m.status
    if not m.target_solved:
        return f"{m.status} (target not solved)"
    return (
        f"{m.status}, target {format_steps(m.target_timesteps)}, "
        f"path {format_steps(m.path_timesteps)}"
    )


@app.command()
@user_errors
def study(
    config: Annotated[
        str, typer.Argument(help="the study's TOML configuration", show_default=False)
    ],
    seeds: SeedsOpt = 3,
    workers: WorkersOpt = None,
    out: OutOpt = None,
    resume: ResumeOpt = False,
    methods: MethodsOpt = None,
    scratch_tasks: ScratchTasksOpt = None,
    plain: PlainOpt = False,
    executor: ExecutorOpt = None,
    ray_address: RayAddressOpt = None,
) -> None:
    """Run the paper's study: for each seed the scratch baseline, the direct baseline and
    Algorithm 1, each seed in DIR/seed-<s>/; writes DIR/study.json (schema acg.study/1).

    Exit 0 when every run finished (whatever it found), 1 when a run failed, 2 for bad
    input, 130 when interrupted (continue with --resume). Then: acg report DIR.
    """
    cfg = load_config(config).with_overrides(
        workers=workers, executor=executor, ray_address=ray_address, scratch_tasks=scratch_tasks
    )
    check_seeds(cfg.seed, seeds, first_key="run.seed")
    probe_environments(build_components(cfg))  # a learner that cannot act here: exit 2 now
    out_dir = out or default_study_out(config)
    chosen = parse_methods(methods, cfg) if methods is not None else None
    runner = Study(cfg, seeds, out_dir, resume=resume, config_path=config, methods=chosen)
    with (
        executor_for(cfg) as pool,
        StudyView() if live_output(plain) else StudyLog() as view,
    ):
        runner.listeners.append(view)
        record = runner.run(pool)
    failed = 0
    for run in record.runs:
        cells = "; ".join(f"{m}: {_cell(run.methods[m])}" for m in record.methods)
        failed += sum(run.methods[m].status == "failed" for m in record.methods)
        typer.echo(f"seed {run.seed} ({format_seconds(run.wall_seconds)}): {cells}")
    typer.echo(
        f"study {record.status}: {count(len(record.runs), 'seed')}, wall "
        f"{format_seconds(record.wall_seconds)}"
    )
    if record.status == "incomplete":
        typer.echo(
            f"pending methods remain: continue with acg study {config} --out {out_dir} --resume"
        )
    typer.echo(f"wrote {runner.path}; figures and tables: acg report {out_dir}")
    raise typer.Exit(1 if failed else 0)
