"""Cost functions are checked at the call (issue 12, item 4): a cost that raises or returns
NaN, inf or a non-number fails the run cleanly, naming the plugin, the task and the value,
and ``curriculum.json`` is still written."""

from __future__ import annotations

import json

import pytest

from acg_core.testing.kit import run_toy, toy_config


@pytest.mark.parametrize(
    ("value", "named"),
    [
        ("nan", "returned nan"),
        ("inf", "returned inf"),
        ("text", "returned 'cheap'"),
        ("raise", "raised in cost() for task"),
    ],
)
@pytest.mark.parametrize("workers", [1, 2])
def test_a_bad_cost_fails_the_run_naming_plugin_task_value(
    tmp_path, faulty_manager, value, named, workers
):
    data = toy_config(
        {"x": 0, "y": 0},
        {"x": 2, "y": 2},
        n=5,
        learner={"noise": 0.2},
        cost={"name": "faulty", "value": value},
    )
    data["cost"].pop("alpha", None)
    result = run_toy(data, tmp_path / "run", faulty_manager, workers=workers)
    assert result["status"] == "failed"
    assert "cost 'faulty'" in result["error"] and named in result["error"], result["error"]
    assert "for task" in result["error"]
    written = json.loads((tmp_path / "run" / "curriculum.json").read_text())
    assert written["status"] == "failed" and written["error"] == result["error"]
