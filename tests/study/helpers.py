"""A small, fast toy study: 3 x 3 tasks from 0-0 to 2-2, noisy so seeds differ.

Without noise the toy learner needs ``1000 + 1000 * (x + y)`` timesteps from scratch (the
target 2-2: 5000, around ``scratch_budget`` = 5000, so some seeds do not solve it) and
``200 + 1000 * d^2`` from a prior (0-0 → 2-2: 8200 > B, so direct transfer fails, while
0-0 → 1-1 → 2-2 takes 2200 + 2200).
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any

TOY_STUDY = """\
[run]
seed = {seed}
budget = 3000
initial_budget = 6000
scratch_budget = 5000
threshold = 100.0

[space]
initial = {initial}
target = {target}
n = {n}

[parametriser]
name = "toy"

[simulator]
name = "toy"

[learner]
name = "toy"
noise = 0.2
seconds_per_eval = {seconds}

[cost]
name = "linear"
"""


def write_config(
    folder: Path,
    *,
    seed: int = 0,
    seconds: float = 0.0,
    initial: str = "{ x = 0.0, y = 0.0 }",
    target: str = "{ x = 2.0, y = 2.0 }",
    n: int = 3,
    name: str = "toy.toml",
) -> Path:
    path = folder / name
    path.write_text(
        TOY_STUDY.format(seed=seed, seconds=seconds, initial=initial, target=target, n=n)
    )
    return path


def store_rows(run_dir: Path, sql: str, args: tuple = ()) -> list[tuple]:
    """Rows read straight from a run store, not through acg."""
    with sqlite3.connect(run_dir / "run.sqlite") as db:
        return db.execute(sql, args).fetchall()


def stored_result(run_dir: Path, method: str) -> dict[str, Any] | None:
    rows = store_rows(run_dir, "SELECT result FROM runs WHERE method = ?", (method,))
    return json.loads(rows[0][0]) if rows else None


def stored_keys(study_dir: Path) -> dict[str, float]:
    """Every stored attempt of a study: key -> finished_at."""
    out = {}
    for run_dir in sorted(study_dir.glob("seed-*")):
        if (run_dir / "run.sqlite").exists():
            out.update(dict(store_rows(run_dir, "SELECT key, finished_at FROM attempts")))
    return out
