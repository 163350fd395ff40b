"""``acg report DIR``: a summary of a run or study directory and its figures and tables, read
from its files (no retraining).

The text summary of a run directory is unchanged; a study directory (``acg study``) gets the
per-method table instead. Either way :func:`acg_core.report.build_report` then writes the
figures (PNG, SVG or one HTML page) and the tables (CSV and ``report.json``) into
``--out`` (default ``DIR/report``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from acg_core.cli.common import user_errors
from acg_core.errors import ConfigError, StoreError
from acg_core.formatting import count, format_steps
from acg_core.methods import Method
from acg_core.results import BaselineResult, Curriculum, parse_json, result_from_json
from acg_core.session.train import TRAIN_FILE, is_train_directory, load_train
from acg_core.storage.directory import STORE_FILE, STUDY_FILE, RunDirectory, directory_kind

__all__ = ["app"]

app = typer.Typer()

FormatOpt = Annotated[
    str, typer.Option("--format", help="figures as png or svg files, or one html page")
]
OutOpt = Annotated[str | None, typer.Option("--out", help="report directory (default: DIR/report)")]
PaperOpt = Annotated[
    bool,
    typer.Option(
        "--paper-style-curves",
        help="draw intermediate tasks at j/(k+1) of the threshold, as the paper does (labelled)",
    ),
]


@app.command()
@user_errors
def report(
    directory: Annotated[str, typer.Argument(help="a run directory or a study directory")],
    fmt: FormatOpt = "png",
    out: OutOpt = None,
    paper_style: PaperOpt = False,
) -> None:
    """Summarise a run or study directory and write its figures and tables (no retraining).

    Figures: heatmaps of scratch and direct (Figs. 3-4), one map per Algorithm 1 iteration
    (Figs. 5-7), learning curves on the target (Figs. 8-9). Tables: methods.csv, seeds.csv,
    paired.csv and report.json.
    """
    from acg_core.report import FORMATS, Tables, build_report, load, text_summary
    from acg_core.report.held_out import held_out_lines

    if fmt not in FORMATS:
        raise ConfigError(
            "unknown report format", key="--format", value=fmt, accepted=", ".join(FORMATS)
        )
    d = Path(directory)
    if is_train_directory(d):  # acg train's replay: its own table
        _train_report(d, out)
        return
    kind = directory_kind(d)
    if kind is None:
        raise StoreError(
            f"{directory}: not a run directory (no {STORE_FILE}) nor a study "
            f"directory (no {STUDY_FILE}); accepted: the --out of acg plan, "
            "acg baseline or acg study"
        )
    study = load(d)  # a bad store is refused before anything is printed
    tables = Tables.of(study)
    lines = text_summary(study, tables) if kind == "study" else run_summary(RunDirectory(d))
    if kind == "run" and tables.held_out is not None:
        lines.extend(held_out_lines(tables.held_out))
    if kind == "run" and study.runs[0].environment is not None:
        lines.append(f"environment: {study.runs[0].environment.summary()}")
    for line in lines:
        typer.echo(line)
    written = build_report(d, out, fmt, paper_style=paper_style, study=study, tables=tables)
    for note in written.notes:
        typer.echo(f"note: {note}")
    typer.echo(
        f"wrote {count(len(written.files), 'file')} to {written.directory}: "
        + ", ".join(p.name for p in written.files)
    )


def _train_report(directory: Path, out: str | None) -> None:
    """The report of an ``acg train`` directory: its table and ratios, train.csv and
    report.json."""
    from acg_core.report.train import train_lines, write_train_report

    result = load_train(directory / TRAIN_FILE)
    for line in train_lines(result):
        typer.echo(line)
    if result.environment is not None:
        typer.echo(f"environment: {result.environment.summary()}")
    target = Path(out) if out is not None else directory / "report"
    try:
        files = write_train_report(result, target)
    except OSError as exc:
        raise StoreError(
            f"{target}: report directory is not writable ({exc.strerror or exc}); "
            "choose another --out"
        ) from None
    names = ", ".join(p.name for p in files)
    typer.echo(f"wrote {count(len(files), 'file')} to {target}: {names}")


def _plan_lines(r: Curriculum) -> list[str]:
    lines = [f"plan: {r.status}: " + " → ".join(r.labels)]
    for it in r.iterations:
        lines.append(
            f"  iteration {it.iteration} (prior {it.prior_label}, budget {it.budget}): "
            f"{count(len(it.attempts), 'attempt')}, solved {len(it.solved_labels())}, "
            f"chosen {it.chosen_label or '-'}, pruned {len(it.pruned)}, "
            f"difficult {len(it.difficult)}"
        )
    t = r.totals
    lines.append(
        f"  path timesteps {format_steps(t.path_timesteps)}, search timesteps "
        f"{format_steps(t.search_timesteps)}, wall {t.wall_seconds:.1f}s"
    )
    return lines


def _baseline_line(r: BaselineResult) -> str:
    line = f"{r.method}: {r.status}, {r.solved_count}/{len(r.tasks)} tasks solved"
    target = r.target_row
    if target:
        line += "; target " + (
            f"solved in {format_steps(target.timesteps)}" if target.solved else "not solved"
        )
    return line


def run_summary(directory: RunDirectory) -> list[str]:
    """The text summary of one run directory (``acg plan`` / ``acg baseline``), from its
    result files."""
    lines: list[str] = []
    for method in (Method.PLAN, Method.SCRATCH, Method.DIRECT):
        path = directory.result_file(method)
        if not path.exists():
            continue
        try:
            result = result_from_json(parse_json(path.read_text()))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise StoreError(f"{path}: not a readable acg result ({exc})") from None
        if isinstance(result, Curriculum):
            lines += _plan_lines(result)
        else:
            lines.append(_baseline_line(result))
    return lines or ["no finished run in this directory yet (resume it with --resume)"]
