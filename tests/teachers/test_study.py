"""``alp-gmm`` as a study method, end to end on the toy family: ``acg study`` runs it with its
``[curricula.alp-gmm]`` options and records the teacher's state with the attempt."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acg_core.cli import app

from ..study.helpers import write_config

pytest.importorskip("sklearn")

STUDY = """
[study]
methods = ["alp-gmm"]
curriculum_budget = 8000

[curricula.alp-gmm]
fit_rate = 10
max_k = 4
random_task_ratio = 0.3
"""


def run_status(record: dict) -> str:
    return record["runs"][0]["methods"]["alp-gmm"]["status"]


@pytest.mark.slow
def test_a_study_runs_alp_gmm_with_its_options(tmp_path: Path):
    cfg = write_config(tmp_path)
    cfg.write_text(cfg.read_text() + STUDY)
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["study", str(cfg), "--seeds", "1", "--out", str(out), "--plain"])
    assert res.exit_code == 0, res.output
    record = json.loads((out / "study.json").read_text())
    # a study always runs the three (scratch gives the curriculum its seed), then alp-gmm
    assert record["methods"] == ["scratch", "direct", "plan", "alp-gmm"]
    assert run_status(record) in ("solved", "unsolved")
    (run,) = record["runs"]
    folder = out / run["directory"]
    with sqlite3.connect(folder / "run.sqlite") as db:
        ((budget, info),) = db.execute(
            "SELECT budget, info FROM attempts WHERE method = 'alp-gmm'"
        ).fetchall()
    assert budget == 8000
    curriculum = json.loads(info)["curriculum"]
    assert curriculum["task_mapping"] == "a grid: snap to the nearest task"
    summary = curriculum["alp_gmm"]
    episodes = sum(curriculum["episodes"].values())
    assert summary["episodes"] == episodes > 10
    # fitted every 10 episodes, with at most 4 components
    assert summary["fits"] == episodes // 10 and max(summary["ks"]) <= 4
    assert summary["random_samples"] + summary["gmm_samples"] >= episodes


def test_a_bad_option_is_one_line_with_exit_2(tmp_path: Path):
    cfg = write_config(tmp_path)
    cfg.write_text(cfg.read_text() + STUDY.replace("fit_rate = 10", "fit_rate = 1"))
    res = CliRunner().invoke(app, ["study", str(cfg), "--seeds", "1", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2, res.output
    assert "curricula.alp-gmm.fit_rate" in res.output and "Traceback" not in res.output
