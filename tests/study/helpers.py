"""A small, fast toy study (the kit's ``toy-study`` preset): 3 x 3 tasks from 0-0 to 2-2, noisy
so seeds differ.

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

from acg_core.testing.kit import config, to_toml


def write_config(
    folder: Path,
    *,
    seed: int = 0,
    seconds: float = 0.0,
    initial: dict[str, float] | None = None,
    target: dict[str, float] | None = None,
    n: int = 3,
    name: str = "toy.toml",
) -> Path:
    """The kit's ``toy-study`` preset in ``folder/name``: ``seed`` the run's, ``seconds`` the
    learner's ``seconds_per_eval``, ``initial`` / ``target`` / ``n`` the space (default
    0-0 to 2-2, 3 x 3)."""
    data = config("toy-study", run={"seed": seed}, learner={"seconds_per_eval": seconds})
    space = data["space"]
    data["space"] = {
        "initial": space["initial"] if initial is None else initial,
        "target": space["target"] if target is None else target,
        "n": n,
    }
    path = folder / name
    path.write_text(to_toml(data))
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
