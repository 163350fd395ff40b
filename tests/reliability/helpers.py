"""Shared by the reliability tests: the toy config as a file and the CLI in-process."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]

TOY = """\
[run]
seed = 0
budget = 1500
threshold = 100.0
{run}
[space]
initial = {{ x = 0.0, y = 0.0 }}
target = {{ x = 2.0, y = 2.0 }}
n = 5

[parametriser]
name = "toy"

[simulator]
name = "toy"

[learner]
name = "toy"
noise = 0.2
{learner}
[cost]
name = "linear"
"""


def write_toy(folder: Path, *, run: str = "", learner: str = "", name: str = "toy.toml") -> Path:
    path = folder / name
    path.write_text(TOY.format(run=run, learner=learner))
    return path


def cli_env() -> dict[str, str]:
    """The environment of a subprocess running this tree's code (the installed entry points)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT), str(ROOT / "plugins"), env.get("PYTHONPATH", "")]
    )
    return env


def acg(*args: str, cwd: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m acg_core.cli ARGS`` in a subprocess (the installed entry points, this tree's
    code)."""
    return subprocess.run(
        [sys.executable, "-m", "acg_core.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env=cli_env(),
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
