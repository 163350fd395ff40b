"""``acg report DIR``: a summary of a run directory, read from its files (no retraining)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from ..errors import StoreError
from ..store import STORE_FILE
from ..tui import format_steps
from . import user_errors

__all__ = ["register"]


def register(app: typer.Typer) -> None:
    @app.command()
    @user_errors
    def report(directory: Annotated[str, typer.Argument(help="a run directory")]) -> None:
        """Summarise a run directory: the curriculum, its iterations and the baselines."""
        d = Path(directory)
        if not (d / STORE_FILE).exists():
            raise StoreError(f"{directory}: not a run directory (no {STORE_FILE}); "
                             "accepted: the --out of acg plan or acg baseline")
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
