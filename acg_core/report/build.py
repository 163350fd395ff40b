"""The report build: :func:`build_report` writes a directory's figures (PNG, SVG or one HTML
page with GIFs), its tables as CSV and everything as ``report.json`` (schema ``acg.report/1``).

Here is decided which figures a report has, which note explains a missing one and what
``report.json`` holds; the reading, computing and drawing are the other modules' of
:mod:`acg_core.report`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acg_core.errors import ConfigError, StoreError
from acg_core.files import make_folder, write_file
from acg_core.plugin.manager import PluginManager
from acg_core.report.data import StudyData, load
from acg_core.report.figures import (
    Drawn,
    baseline_heatmap,
    figure_bytes,
    iteration_map,
    screening_map,
    solved_fraction,
    target_curves,
    transfer_heatmap,
)
from acg_core.report.headline import BASELINES, baselines_hint, curriculum_lines, plan_only
from acg_core.report.held_out import HeldOutData
from acg_core.report.held_out_figures import held_out_curve_figure, held_out_map_figure
from acg_core.report.html import render_html
from acg_core.report.samples import sample_map
from acg_core.report.tables import CONFIDENCE, Tables, write_csv
from acg_core.report.watch import Gifs, report_gifs

__all__ = ["FORMATS", "REPORT_SCHEMA", "Report", "build_report"]

FORMATS = ("png", "svg", "html")
REPORT_SCHEMA = "acg.report/1"


@dataclass
class Report:
    """What :func:`build_report` wrote."""

    directory: Path
    files: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    study: StudyData | None = None


def _figures(study: StudyData, paper_style: bool, notes: list[str]) -> list[Drawn]:
    """The figures, in the report's order; ``notes`` gets one line per figure left out (a
    report of Algorithm 1 alone leaves the baselines' out without a word: the one line of
    :func:`baselines_hint` says how to add them)."""
    quiet = plan_only(study)
    gridless = study.space.grid is None
    if gridless:
        drawn: list[Drawn] = []
        notes.append("heatmaps skipped: the space is a box without a grid")
    else:
        drawn = _grid_figures(study, quiet, notes)
    if study.space.is_box:
        drawn += _sample_maps(study, notes)
    if any(run.path(m) for run in study.runs for m in study.methods):
        drawn.append(target_curves(study, paper_style=paper_style))
    else:
        notes.append("learning curves skipped: no finished method")
    extra: list[tuple[Drawn | None, str]] = [
        (
            transfer_heatmap(study),
            "transfer map skipped: no direct baseline evaluated π₀ "
            "at t = 0, or the space has more than 2 dimensions",
        ),
        (solved_fraction(study), "solved-fraction figure skipped: no finished method"),
    ]
    for figure, note in extra:
        if figure is not None:
            drawn.append(figure)
        elif not quiet and not (gridless and note.startswith("transfer")):
            notes.append(note)
    return drawn


def _grid_figures(study: StudyData, quiet: bool, notes: list[str]) -> list[Drawn]:
    """The baselines' heatmaps and Algorithm 1's iteration maps (a space with a grid)."""
    drawn: list[Drawn] = []
    p = len(study.space.dimensions)
    for method in () if quiet else BASELINES:
        if p > 2:
            notes.append(
                f"{method} heatmap skipped: the space has {p} dimensions (drawn for 1 or 2)"
            )
            continue
        fig = baseline_heatmap(study, method)
        if fig is None:
            notes.append(f"{method} heatmap skipped: no seed has a finished {method} baseline")
        else:
            drawn.append(fig)
    if p > 2:
        notes.append(f"iteration maps skipped: the space has {p} dimensions (drawn for 1 or 2)")
    else:
        for run in study.runs:
            for view in run.iterations():
                if view.iteration >= 1:
                    drawn.append(iteration_map(run, view))
                    if (screened := screening_map(run, view)) is not None:
                        drawn.append(screened)
    if not any(run.results.get("plan") for run in study.runs):
        notes.append("iteration maps skipped: no seed has a finished Algorithm 1 run")
    return drawn


def _sample_maps(study: StudyData, notes: list[str]) -> list[Drawn]:
    """Each curriculum method's sample map (a box: :mod:`acg_core.report.samples`)."""
    drawn: list[Drawn] = []
    p = len(study.space.dimensions)
    for method in study.curricula:
        figure = sample_map(study, method)
        if figure is not None:
            drawn.append(figure)
        elif p > 2:
            notes.append(
                f"{method} sample map skipped: the space has {p} dimensions (drawn for 1 or 2)"
            )
        else:
            notes.append(f"{method} sample map skipped: no seed recorded samples")
    return drawn


def _held_out(study: StudyData, held: HeldOutData | None, notes: list[str]) -> list[Drawn]:
    """The held-out test set's two figures, and a note per missing evaluation (none of either
    for a study without a test set)."""
    if held is None:
        return []
    notes += [f"held-out test set: {line}" for line in held.missing]
    return [held_out_curve_figure(held), held_out_map_figure(held, study.space)]


def _clean(value: Any) -> Any:
    """JSON without NaN: non-finite floats become null; dict keys become strings."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def _environment_line(study: StudyData) -> str:
    env = next((r.environment for r in study.runs if r.environment is not None), None)
    return env.summary() if env else "not recorded (a store older than acg 0.2)"


def build_report(
    directory: str | Path,
    out: str | Path | None = None,
    fmt: str = "png",
    *,
    paper_style: bool = False,
    study: StudyData | None = None,
    manager: PluginManager | None = None,
    tables: Tables | None = None,
) -> Report:
    """Write the report of ``directory`` into ``out`` (default ``DIR/report``).

    :param fmt: ``png`` or ``svg`` (one file per figure) or ``html`` (one self-contained page).
    :param paper_style: draw the curves with the paper's 1/3-2/3 rescaling of intermediate
        tasks (labelled as such).
    :param study: the directory already read by :func:`load` (read again when ``None``).
    :param tables: ``Tables.of(study)``, if computed already.
    :param manager: the plugin manager that builds the learner and simulator of the HTML
        report's GIFs (default: the installed plugins).
    """
    if fmt not in FORMATS:
        raise ConfigError(
            "unknown report format", key="--format", value=fmt, accepted=", ".join(FORMATS)
        )
    study = study if study is not None else load(directory)
    try:  # a link planted as DIR/report is refused, not followed (docs/security.md)
        target = (
            make_folder(Path(out)) if out is not None else make_folder(Path(directory), "report")
        )
    except OSError as exc:
        target = Path(out) if out is not None else Path(directory) / "report"
        raise StoreError(
            f"{target}: report directory is not writable ({exc.strerror or exc}); "
            "choose another --out"
        ) from None
    report = Report(target, notes=list(study.notes), study=study)
    lead = curriculum_lines(study)
    quiet = plan_only(study)
    if quiet:
        report.notes.insert(0, baselines_hint(study))
    for run in study.runs:
        for m, s in run.summaries.items():
            if s.status == "pending" and not (quiet and m in BASELINES):
                report.notes.append(
                    f"seed {run.seed}: {m} has no finished result (excluded from its means)"
                )
    drawn = _figures(study, paper_style, report.notes)
    tables = Tables.of(study) if tables is None else tables
    drawn += _held_out(study, tables.held_out, report.notes)
    methods, paired, seeds = tables.methods, tables.paired, tables.seeds
    figure_files: dict[str, str] = {}
    gifs = Gifs((), ())
    if fmt == "html":
        gifs = report_gifs(study, manager)
        report.notes += [f"GIFs: {line}" for line in gifs.missing]
        page = target / "report.html"
        title = f"acg report: {Path(directory).resolve().name}"
        summary = {
            "directory": str(directory),
            "kind": study.kind,
            "seeds": ", ".join(map(str, study.seeds)),
            "tasks": len(study.space.tasks),
            "initial": study.space.initial.label,
            "target": study.space.target.label,
            "budget B": study.runs[0].config["run"]["budget"],
            "threshold": study.threshold,
            "environment": _environment_line(study),
            "headline": " · ".join(line.strip() for line in tables.headline.lines()[1:]),
        }
        if tables.held_out is not None:
            summary["held-out test set"] = tables.held_out.test_set.describe()
        write_file(
            page,
            render_html(
                title,
                summary,
                methods,
                paired,
                seeds,
                drawn,
                report.notes,
                gifs.gifs,
                gifs.why_none,
                lead=lead,
                compare=not quiet,
                held_out=tables.held_out,
            ),
        )
        report.files.append(page)
        figure_files = {d.name: "report.html" for d in drawn}
    else:
        for d in drawn:
            path = target / f"{d.name}.{fmt}"
            write_file(path, figure_bytes(d.figure, fmt))
            report.files.append(path)
            figure_files[d.name] = path.name
    report.files += write_csv(tables, target)
    data = {
        "schema": REPORT_SCHEMA,
        "directory": str(directory),
        "kind": study.kind,
        "seeds": study.seeds,
        "space": study.space.to_dict(),
        "threshold": study.threshold,
        "curriculum": lead,
        "confidence": CONFIDENCE,
        "interval": "mean ± t(0.975, n-1)·s/√n over the seeds whose target was solved",
        "curves": "paper-style (intermediate tasks rescaled)"
        if paper_style
        else "real evaluation returns",
        "methods": methods,
        "paired": paired,
        "per_seed": seeds,
        "headline": tables.headline.to_json(),
        "figures": [
            {"name": d.name, "file": figure_files[d.name], "caption": d.caption} for d in drawn
        ],
        "gifs": [g.to_json() for g in gifs.gifs],
        "environments": {
            str(r.seed): r.environment.to_json() if r.environment else None for r in study.runs
        },
        "notes": report.notes,
    }
    if tables.held_out is not None:  # a study without a test set: report.json as before
        data["held_out"] = tables.held_out.to_json()
    json_path = target / "report.json"
    write_file(json_path, json.dumps(_clean(data), indent=2, allow_nan=False) + "\n")
    report.files.append(json_path)
    return report
