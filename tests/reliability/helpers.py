"""Shared by the reliability tests: the toy config as a file (from the kit's preset) and what
they read of a refused command, a result and a store."""

from __future__ import annotations

import json
import sqlite3
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from acg_core.testing.kit import config, to_toml, write_config

#: the reliability toy: the kit's ``toy-study`` preset (0-0 to 2-2, noise 0.2) on 5 x 5 tasks
#: with B = 1500 and the run's and learner's defaults otherwise
TOY_RUN: dict[str, Any] = {"budget": 1500, "initial_budget": None, "scratch_budget": None}
TOY_OVERRIDES: dict[str, Any] = {
    "run": TOY_RUN,
    "space": {"n": 5},
    "learner": {"seconds_per_eval": None},
}
#: its configuration file's text (the bad-input table edits it)
TOY = to_toml(config("toy-study", **TOY_OVERRIDES))


def write_toy(
    folder: Path,
    *,
    run: Mapping[str, Any] | None = None,
    learner: Mapping[str, Any] | None = None,
    name: str = "toy.toml",
) -> Path:
    """The reliability toy in ``folder/name``, with ``run`` / ``learner`` keys added."""
    return write_config(
        folder,
        "toy-study",
        name=name,
        **{
            **TOY_OVERRIDES,
            "run": {**TOY_RUN, **(run or {})},
            "learner": {"seconds_per_eval": None, **(learner or {})},
        },
    )


def one_error_line(done: subprocess.CompletedProcess) -> str:
    """The single ``acg: error:`` line of a refused command (exit 2, no traceback)."""
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert len(lines) == 1 and lines[0].startswith("acg: error: "), done.stderr
    assert "Traceback" not in done.stderr
    return lines[0]


def curriculum(directory: Path) -> dict[str, Any]:
    """``curriculum.json`` without what depends on wall time or the execution."""
    data = json.loads((directory / "curriculum.json").read_text())
    data.pop("execution", None)
    data.pop("environment", None)
    data["totals"].pop("wall_seconds", None)
    for step in data["curriculum"]:
        step.pop("policy", None)
    return data


def dump(store: Path) -> list[tuple]:
    """Every attempt row of a store, for 'nothing stored was changed'."""
    with sqlite3.connect(store) as db:
        return db.execute("SELECT * FROM attempts ORDER BY key").fetchall()


def sql(store: Path, statement: str, *args: Any) -> None:
    with sqlite3.connect(store) as db:
        db.execute(statement, args)
