"""The typed result records read and write every result file exactly."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from acg_core.results import (
    BaselineResult,
    Curriculum,
    MethodSummary,
    StudyRecord,
    result_from_json,
)

ROOT = Path(__file__).resolve().parents[2]
#: the engine's result files (report.json and the benchmarks' JSON have schemas of their own)
RESULT_FILES = ("curriculum.json", "direct.json", "scratch.json", "study.json")
COMMITTED = sorted(p for p in (ROOT / "docs" / "results").rglob("*.json") if p.name in RESULT_FILES)


def test_there_are_committed_results() -> None:
    names = {p.name for p in COMMITTED}
    assert {"curriculum.json", "direct.json", "scratch.json", "study.json"} <= names


@pytest.mark.parametrize("path", COMMITTED, ids=lambda p: str(p.relative_to(ROOT)))
def test_committed_file_round_trips(path: Path) -> None:
    data = json.loads(path.read_text())
    record = StudyRecord.from_json(data) if path.name == "study.json" else result_from_json(data)
    assert record.to_json() == data
    # key order too: the files are written in the documented order
    assert list(record.to_json()) == list(data)


def test_toy_run_round_trips(tmp_path: Path, toy_manager) -> None:
    from acg_core.testing.kit import run_toy, toy_config

    data = toy_config({"x": 0.0, "y": 0.0}, {"x": 2.0, "y": 2.0}, budget=1500)
    plan = run_toy(data, tmp_path, toy_manager)
    text = (tmp_path / "curriculum.json").read_text()
    assert json.dumps(Curriculum.from_json(json.loads(text)).to_json(), indent=2) + "\n" == text
    assert plan == json.loads(text)
    direct = run_toy(data, tmp_path, toy_manager, method="direct")
    assert BaselineResult.from_json(direct).to_json() == json.loads(
        (tmp_path / "direct.json").read_text()
    )


def test_summary_of_a_stuck_plan_has_no_target_timesteps() -> None:
    data = json.loads(next(p for p in COMMITTED if p.name == "curriculum.json").read_text())
    stuck = Curriculum.from_json({**data, "status": "stuck"})
    summary = stuck.summary()
    assert summary.status == "stuck" and not summary.target_solved
    assert summary.target_timesteps is None and summary.path_timesteps is None
    assert summary.search_timesteps == data["totals"]["search_timesteps"]


def test_pending_summary_keeps_its_wall_time_when_updated() -> None:
    row = MethodSummary(status="interrupted", wall_seconds=12.5)
    done = row.updated(MethodSummary(status="solved", target_solved=True, target_timesteps=3))
    assert done.wall_seconds == 12.5 and done.target_timesteps == 3


def test_unknown_schema_is_refused() -> None:
    with pytest.raises(ValueError, match=r"acg\.curriculum/1"):
        result_from_json({"schema": "other/1"})
