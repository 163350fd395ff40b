"""A replay (``--resume`` on a finished method) keeps what the first run recorded.

Issue 24, finding 8: ``acg plan ... --resume`` on a finished run rewrote its wall time (350 s as
0.19 s) in ``curriculum.json``, the store and the report, and counted every attempt as reused.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any

import pytest

from acg_core.testing.kit import Project

pytestmark = pytest.mark.slow

# evaluations that take time, so the first run's wall time is far from a replay's
SLOW_TOY = {"learner": {"seconds_per_eval": 0.001}}


def _stored(directory: Path) -> dict[str, dict[str, Any]]:
    with sqlite3.connect(directory / "run.sqlite") as db:
        rows = db.execute("SELECT method, result FROM runs ORDER BY finished_at").fetchall()
    return {method: json.loads(result) for method, result in rows}


def _ran(project: Project, *args: str) -> None:
    done = project.acg(*args)
    assert done.exit_code == 0, done.output


def test_plan_replay_keeps_the_first_runs_wall_time_execution_and_environment(
    tmp_path: Path,
) -> None:
    project = Project(tmp_path, "toy", **SLOW_TOY)
    _ran(project, "plan", "CONFIG", "--out", "r", "--plain")
    first = json.loads(project.path("r", "curriculum.json").read_text())
    assert first["totals"]["wall_seconds"] > 0.3  # the replay below takes a fraction of it

    _ran(project, "plan", "CONFIG", "--out", "r", "--plain", "--resume")
    again = json.loads(project.path("r", "curriculum.json").read_text())
    assert again["totals"] == first["totals"]
    assert again["execution"] == first["execution"]  # not "every attempt reused"
    assert again["environment"] == first["environment"]
    assert again == first
    assert _stored(project.path("r"))["plan"] == first


def test_baseline_replay_keeps_its_wall_time_and_the_methods_order(tmp_path: Path) -> None:
    project = Project(tmp_path, "toy", **SLOW_TOY)
    _ran(project, "plan", "CONFIG", "--out", "r", "--plain")
    _ran(project, "baseline", "scratch", "CONFIG", "--out", "r", "--plain")
    first = json.loads(project.path("r", "scratch.json").read_text())

    _ran(project, "baseline", "scratch", "CONFIG", "--out", "r", "--plain", "--resume")
    _ran(project, "plan", "CONFIG", "--out", "r", "--plain", "--resume")
    again = json.loads(project.path("r", "scratch.json").read_text())
    assert again["totals"]["wall_seconds"] == first["totals"]["wall_seconds"]
    assert again == first
    stored = _stored(project.path("r"))
    assert list(stored) == ["plan", "scratch"]  # the order the methods first finished
    assert stored["scratch"] == first
