"""Learner outcomes are input (issue 12, item 3): each broken field becomes the attempt's
error, naming the plugin, the field and the value; the run fails cleanly, serial or not."""

from __future__ import annotations

import pytest

from acg_core.testing.kit import run_toy, toy_config

CASES = [
    ("timesteps", "nan", "timesteps = nan"),
    ("timesteps", "inf", "timesteps = inf"),
    ("timesteps", None, "timesteps = None"),
    ("timesteps", -5, "timesteps = -5"),
    ("timesteps", 10**6, "timesteps = 1000000"),
    ("timesteps", 1.5, "timesteps = 1.5"),
    ("solved", "no", "solved = 'no'"),
    ("solved", 1, "solved = 1"),
    ("eval_timesteps", -1, "eval_timesteps = -1"),
    ("curve_value", "nan", "curve[0] = (100, nan)"),
    ("curve", [[200, 1.0], [100, 2.0]], "curve[1] = [100, 2.0]"),
    ("policy", "/etc/hostname", "not inside the run directory"),
    ("policy", "missing.json", "policy = 'missing.json'"),
    ("info", 3, "info = 3"),
    ("return", None, "returned NoneType, not AttemptOutcome"),
]


def _config(learner):
    return toy_config({"x": 0, "y": 0}, {"x": 2, "y": 2}, learner={"name": "faulty", **learner})


@pytest.mark.parametrize(("field", "value", "named"), CASES)
def test_a_broken_outcome_fails_the_run_naming_plugin_field_value(
    tmp_path, faulty_manager, field, value, named
):
    learner = {"field": field, "on": ["1-1"]}
    if value is not None:
        learner["value"] = value
    result = run_toy(_config(learner), tmp_path / "run", faulty_manager)
    assert result["status"] == "failed"
    assert "learner 'faulty'" in result["error"] and named in result["error"], result["error"]
    assert "Traceback" not in result["error"]


def test_a_broken_outcome_in_a_worker_process_is_the_same_error(tmp_path, faulty_manager):
    learner = {"field": "solved", "value": "no", "on": ["1-1"]}
    result = run_toy(_config(learner), tmp_path / "run", faulty_manager, workers=2)
    assert result["status"] == "failed"
    assert "learner 'faulty' returned solved = 'no'" in result["error"]


def test_a_learner_raising_on_one_task_fails_the_run_naming_the_task(tmp_path, faulty_manager):
    result = run_toy(_config({"raise_on": "1-1"}), tmp_path / "run", faulty_manager)
    assert result["status"] == "failed"
    assert "1-1" in result["error"] and "faulty learner raised" in result["error"]
