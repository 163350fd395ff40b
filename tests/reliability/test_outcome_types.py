"""Plugin outputs are normalised at the boundary (issue 24, findings 2 and 6): numpy scalars
from a learner become Python ``int``/``float``/``bool`` before anything is stored (the run is
the plain toy's, the store holds INTEGER and REAL, never BLOBs); any other type is refused
naming the plugin and the field; a plugin raising ``SystemExit`` is the attempt's error, not
the end of ``acg``."""

from __future__ import annotations

import json
import sqlite3

import pytest

from acg_core.events import AttemptStarted
from acg_core.testing.kit import labels, run_toy, toy_config


@pytest.fixture
def numpy_manager(toy_manager):
    from . import numpy_learner

    toy_manager.register(numpy_learner, "numpy")
    return toy_manager


def _config(**learner):
    return toy_config({"x": 0, "y": 0}, {"x": 2, "y": 2}, learner={"name": "numpy", **learner})


def _column_types(store):
    with sqlite3.connect(store) as db:
        rows = db.execute(
            "SELECT DISTINCT typeof(timesteps), typeof(eval_timesteps), typeof(solved) "
            "FROM attempts"
        ).fetchall()
    return set(rows)


ALL = ["solved", "timesteps", "eval_timesteps", "curve", "info"]


@pytest.mark.parametrize(
    ("workers", "fields"), [(1, ["timesteps"]), (1, ALL), (2, ["timesteps"]), (2, ALL)]
)
def test_numpy_scalars_from_a_learner_are_stored_as_python_numbers(
    tmp_path, numpy_manager, toy_manager, workers, fields
):
    plain = toy_config({"x": 0, "y": 0}, {"x": 2, "y": 2})
    expected = run_toy(plain, tmp_path / "plain", toy_manager)
    result = run_toy(_config(fields=fields), tmp_path / "run", numpy_manager, workers=workers)
    assert result["status"] == expected["status"] == "solved", result.get("error")
    assert labels(result) == labels(expected)
    assert result["iterations"] == expected["iterations"]
    assert _column_types(tmp_path / "run" / "run.sqlite") == {("integer", "integer", "integer")}
    written = json.loads((tmp_path / "run" / "curriculum.json").read_text())
    assert written["totals"] == result["totals"]


def test_numpy_timesteps_then_resume_reuses_every_attempt(tmp_path, numpy_manager):
    first = run_toy(_config(), tmp_path / "run", numpy_manager)
    started: list[AttemptStarted] = []
    again = run_toy(
        _config(),
        tmp_path / "run",
        numpy_manager,
        resume=True,
        listeners=[lambda e: started.append(e) if isinstance(e, AttemptStarted) else None],
    )
    assert again["status"] == first["status"] == "solved", again.get("error")
    assert again["iterations"] == first["iterations"] and not started


def test_a_number_of_another_type_is_refused_naming_plugin_and_field(tmp_path, numpy_manager):
    learner = _config(fields=["timesteps"], timesteps_as="fraction")
    result = run_toy(learner, tmp_path / "run", numpy_manager)
    assert result["status"] == "failed"
    assert "learner 'numpy' returned timesteps = Fraction(" in result["error"], result["error"]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_learner_raising_system_exit_is_the_attempts_error(tmp_path, numpy_manager, workers):
    learner = _config(fields=[], exit_on="1-1", exit_code=3)
    result = run_toy(learner, tmp_path / "run", numpy_manager, workers=workers)
    assert result["status"] == "failed"
    assert "1-1" in result["error"] and "SystemExit: 3" in result["error"], result["error"]
    assert (tmp_path / "run" / "curriculum.json").exists()
