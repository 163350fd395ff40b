"""The teachers' end-to-end study: the toy family on a box (``x`` in [0, 3], ``y`` in [0, 2],
target 2-2), one teacher as the only curriculum method, through ``acg study``; what its one
attempt recorded (the curriculum's summary and the points it sampled)."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any

from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.testing.kit import to_toml


def box_config(folder: Path, method: str, /, **options: Any) -> Path:
    """The study's configuration, ``[curricula.<method>]`` holding ``options``."""
    data = {
        "run": {"seed": 3, "budget": 3000, "initial_budget": 6000, "threshold": 100.0},
        "space": {
            "kind": "box",
            "initial": {"x": 0.0, "y": 0.0},
            "target": {"x": 2.0, "y": 2.0},
            "high": {"x": 3.0},
        },
        "parametriser": {"name": "toy"},
        "simulator": {"name": "toy", "max_steps": 25},
        "learner": {"name": "toy", "eval_every": 100},
        "study": {"methods": [method], "curriculum_budget": 6000},
        "curricula": {method: options},
    }
    path = folder / "box.toml"
    path.write_text(to_toml(data))
    return path


def study(folder: Path, method: str, /, **options: Any) -> tuple[Any, dict[str, Any]]:
    """``acg study`` of :func:`box_config` (one seed): the CLI's result and, when it ran, the
    method's attempt's ``info["curriculum"]`` (empty otherwise)."""
    out = folder / "out"
    config = str(box_config(folder, method, **options))
    res = CliRunner().invoke(app, ["study", config, "--seeds", "1", "--out", str(out), "--plain"])
    if res.exit_code != 0:
        return res, {}
    record = json.loads((out / "study.json").read_text())
    assert record["methods"] == ["scratch", method]
    assert record["runs"][0]["methods"][method]["status"] in ("solved", "unsolved")
    with sqlite3.connect(out / record["runs"][0]["directory"] / "run.sqlite") as db:
        ((info,),) = db.execute("SELECT info FROM attempts WHERE method = ?", (method,)).fetchall()
    return res, json.loads(info)["curriculum"]
