"""The report of a replay (``acg train``): per seed, each curriculum's path against direct
transfer's and learning the target from scratch, and the headline ratios.

A path not solved within its budgets has no timesteps, only a lower bound: what it spent
(direct: more than π₀ + B; scratch: more than ``scratch_budget``). A ratio over such a path
is an upper bound (:class:`~acg_core.report.headline.Ratio` with ``<``), kept and left out of
the median, as in the study's headline (``docs/study.md``). A seed whose curriculum did not
reach the target has no ratio.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from acg_core.files import make_folder, replacing, write_file
from acg_core.formatting import count, format_steps
from acg_core.report.headline import Headline, Ratio
from acg_core.results import TrainPath, TrainResult, TrainSeed

__all__ = [
    "TRAIN_REPORT_SCHEMA",
    "TrainRatios",
    "ratio",
    "seed_row",
    "train_lines",
    "write_train_report",
]

TRAIN_REPORT_SCHEMA = "acg.train-report/1"


def ratio(path: TrainPath | None, other: TrainPath | None) -> Ratio | None:
    """``path ÷ other`` on one seed: exact, an upper bound when ``other`` did not solve within
    its budgets, ``None`` when ``path`` did not reach the target or ``other`` has not run."""
    if path is None or path.path_timesteps is None or other is None:
        return None
    if other.path_timesteps is not None:
        return Ratio(path.path_timesteps / other.path_timesteps) if other.path_timesteps else None
    if other.status == "unsolved" and other.spent > 0:
        return Ratio(path.path_timesteps / other.spent, "<")
    return None


@dataclass(frozen=True)
class TrainRatios:
    """One curriculum's ratios over the seeds: path ÷ direct's path, path ÷ scratch's."""

    method: str
    vs_direct: dict[int, Ratio | None]
    vs_scratch: dict[int, Ratio | None]

    @classmethod
    def of(cls, result: TrainResult, method: str) -> TrainRatios:
        def per_seed(other: str) -> dict[int, Ratio | None]:
            return {r.seed: ratio(r.path(method), r.path(other)) for r in result.runs}

        return cls(method, per_seed("direct"), per_seed("scratch"))

    def to_json(self) -> dict[str, Any]:
        def block(values: dict[int, Ratio | None]) -> dict[str, Any]:
            return {
                "median_of_exact": Headline.median(values),
                "per_seed": {str(s): r.to_json() if r else None for s, r in values.items()},
            }

        return {
            "method": self.method,
            "path_vs_direct": block(self.vs_direct),
            "path_vs_scratch": block(self.vs_scratch),
        }


def _cell(path: TrainPath | None) -> str:
    if path is None or path.status == "pending":
        return "pending"
    if path.solved:
        return format_steps(path.path_timesteps)
    if path.status == "failed":
        return "failed"
    last = path.steps[-1].label if path.steps else "?"
    return f"> {format_steps(path.spent)} ({last} not solved)"


def _describe(values: dict[int, Ratio | None]) -> str:
    median = Headline.median(values)
    shown = ", ".join(f"{s}: {r.text()}" if r else f"{s}: -" for s, r in values.items())
    head = f"median {median:.2f} of the exact ones" if median is not None else "no exact ratio"
    return f"{head} ({shown})"


def _solved(result: TrainResult, method: str) -> str:
    paths = [r.path(method) for r in result.runs]
    finished = [p for p in paths if p is not None and p.finished]
    return f"{sum(p.solved for p in finished)}/{len(finished)}"


def train_lines(result: TrainResult) -> list[str]:
    """The text report: the curricula, a per-seed table and the headline."""
    cfg = result.config
    lines = [
        f"replay ({result.status}) of {count(len(result.sources), 'curriculum')} with seeds "
        f"{', '.join(map(str, result.seeds))}; learner {cfg.learner}, budgets: π₀ "
        f"{format_steps(cfg.initial_budget)}, each later task and direct "
        f"{format_steps(cfg.budget)}, scratch {format_steps(cfg.scratch_budget)}",
    ]
    for s in result.sources:
        found = f"seed {s.found_seed}" if s.found_seed is not None else "unknown seed"
        lines.append(f"  {s.method}: {' → '.join(s.labels)} (found with {found}; {s.path})")
    methods = result.methods
    lines.append("path timesteps per seed (π₀ included; > : not solved, what was spent)")
    lines.append("  " + " | ".join(["seed", *methods]))
    for run in result.runs:
        lines.append("  " + " | ".join([str(run.seed), *seed_row(run, methods)]))
    lines.append(
        "solved within budgets: " + ", ".join(f"{m} {_solved(result, m)}" for m in methods)
    )
    for s in result.sources:
        r = TrainRatios.of(result, s.method)
        lines.append(f"  {s.method} ÷ direct: {_describe(r.vs_direct)}")
        lines.append(f"  {s.method} ÷ scratch: {_describe(r.vs_scratch)}")
    return lines


def _csv_rows(result: TrainResult) -> list[list[Any]]:
    rows: list[list[Any]] = [["seed", "method", "tasks", "status", "path_timesteps", "spent"]]
    for run in result.runs:
        for path in run.paths:
            rows.append(
                [
                    run.seed,
                    path.method,
                    " > ".join(path.tasks),
                    path.status,
                    "" if path.path_timesteps is None else path.path_timesteps,
                    path.spent,
                ]
            )
    return rows


def write_train_report(result: TrainResult, out: str | Path) -> list[Path]:
    """``train.csv`` (one row per seed and method) and ``report.json`` into ``out``."""
    target = make_folder(Path(out))
    table = target / "train.csv"
    with replacing(table, newline="") as f:
        csv.writer(f).writerows(_csv_rows(result))
    data = {
        "schema": TRAIN_REPORT_SCHEMA,
        "status": result.status,
        "seeds": list(result.seeds),
        "sources": [s.to_json() for s in result.sources],
        "solved": {m: _solved(result, m) for m in result.methods},
        "ratios": [TrainRatios.of(result, s.method).to_json() for s in result.sources],
        "lines": train_lines(result),
    }
    summary = target / "report.json"
    write_file(summary, json.dumps(data, indent=2, allow_nan=False) + "\n")
    return [table, summary]


def seed_row(run: TrainSeed, methods: tuple[str, ...]) -> list[str]:
    """One seed's cells, in ``methods``' order."""
    return [_cell(run.path(m)) for m in methods]
