"""``acg report DIR``: a summary of a run or study directory and its figures and tables, read
from its files (no retraining).

The text summary of a run directory is unchanged; a study directory (``acg study``) gets the
per-method table instead. Either way :func:`acg_core.report.build_report` then writes the
figures (PNG, SVG or one HTML page) and the tables (CSV and ``report.json``) into
``--out`` (default ``DIR/report``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ConfigError, StoreError
from ..store import STORE_FILE
from ..study import STUDY_FILE
from ..tui import format_steps
from . import user_errors

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    @app.command()
    @user_errors
    def report(
        directory: Annotated[str, typer.Argument(help="a run directory or a study directory")],
        fmt: Annotated[str, typer.Option("--format", help="figures as png or svg files, or one html page")] = "png",
        out: Annotated[Optional[str], typer.Option("--out", help="report directory (default: DIR/report)")] = None,
        paper_style: Annotated[bool, typer.Option("--paper-style-curves", help="draw intermediate tasks "
                                                  "at j/(k+1) of the threshold, as the paper does (labelled)")] = False,
    ) -> None:
        """Summarise a run or study directory and write its figures and tables (no retraining).

        Figures: heatmaps of scratch and direct (Figs. 3-4), one map per Algorithm 1 iteration
        (Figs. 5-7), learning curves on the target (Figs. 8-9). Tables: methods.csv, seeds.csv,
        paired.csv and report.json.
        """
        from ..report import FORMATS, build_report, load, text_summary

        if fmt not in FORMATS:
            raise ConfigError("unknown report format", key="--format", value=fmt, accepted=", ".join(FORMATS))
        d = Path(directory)
        is_study = (d / STUDY_FILE).exists() or any(p.name.startswith("seed-") and (p / STORE_FILE).exists()
                                                    for p in (d.iterdir() if d.is_dir() else []))
        if not is_study and not (d / STORE_FILE).exists():
            raise StoreError(f"{directory}: not a run directory (no {STORE_FILE}) nor a study "
                             f"directory (no {STUDY_FILE}); accepted: the --out of acg plan, "
                             "acg baseline or acg study")
        study = load(d)  # a bad store is refused before anything is printed
        if is_study:
            for line in text_summary(study):
                typer.echo(line)
        else:
            _run_summary(d)
        written = build_report(d, out, fmt, paper_style=paper_style, study=study)
        for note in written.notes:
            typer.echo(f"note: {note}")
        typer.echo(f"wrote {len(written.files)} files to {written.directory}: "
                   + ", ".join(p.name for p in written.files))


def _run_summary(d: Path) -> None:
    """The text summary of one run directory (``acg plan`` / ``acg baseline``)."""
    found = False
    plan = d / "curriculum.json"
    if plan.exists():
        found = True
        r = json.loads(plan.read_text())
        typer.echo(f"plan: {r['status']}: " + " → ".join(s["label"] for s in r["curriculum"]))
        for it in r["iterations"]:
            solved = [a["label"] for a in it["attempts"] if a["solved"]]
            typer.echo(f"  iteration {it['iteration']} (prior {it['prior_label']}, budget "
                       f"{it['budget']}): {len(it['attempts'])} attempts, solved {len(solved)}, "
                       f"chosen {it['chosen_label'] or '-'}, pruned {len(it['pruned'])}, "
                       f"difficult {len(it['difficult'])}")
        t = r["totals"]
        typer.echo(f"  path timesteps {format_steps(t['path_timesteps'])}, search timesteps "
                   f"{format_steps(t['search_timesteps'])}, wall {t['wall_seconds']:.1f}s")
    for kind in ("scratch", "direct"):
        f = d / f"{kind}.json"
        if f.exists():
            found = True
            r = json.loads(f.read_text())
            target = next((x for x in r["tasks"] if x["params"] == r["target"]), None)
            solved = sum(1 for x in r["tasks"] if x["solved"])
            line = f"{kind}: {r['status']}, {solved}/{len(r['tasks'])} tasks solved"
            if target:
                line += (f"; target {'solved in ' + format_steps(target['timesteps']) if target['solved'] else 'not solved'}")
            typer.echo(line)
    if not found:
        typer.echo("no finished run in this directory yet (resume it with --resume)")
