"""Resume, the store's refusals, and --workers 2 against --workers 1."""

from __future__ import annotations

import sqlite3

import pytest

from acg_core.errors import StoreError
from acg_core.events import AttemptFinished, AttemptStarted
from acg_core.testing.kit import labels, run_toy, toy_config


def _strip(result):
    """Everything but what depends on wall time or on the executor."""
    out = {k: v for k, v in result.items() if k != "execution"}
    out["totals"] = {k: v for k, v in result["totals"].items() if k != "wall_seconds"}
    return out


class Interrupt(Exception):
    pass


def _config():
    return toy_config({"x": 0, "y": 0}, {"x": 2, "y": 2}, n=5, learner={"noise": 0.2})


def test_resume_redoes_no_finished_attempt(tmp_path, toy_manager):
    fresh = run_toy(_config(), tmp_path / "fresh", toy_manager)
    total = 1 + sum(len(it["attempts"]) for it in fresh["iterations"])
    assert len(fresh["iterations"]) >= 2

    finished = []

    def kill_after_seven(event):
        if isinstance(event, AttemptFinished):
            finished.append((event.attempt.iteration, event.attempt.label))
            if len(finished) == 7:
                raise Interrupt

    with pytest.raises(Interrupt):
        run_toy(_config(), tmp_path / "run", toy_manager, listeners=[kill_after_seven])
    with sqlite3.connect(tmp_path / "run" / "run.sqlite") as db:
        assert db.execute("SELECT COUNT(*) FROM attempts").fetchone()[0] == 7  # committed

    started = []
    resumed = run_toy(
        _config(),
        tmp_path / "run",
        toy_manager,
        resume=True,
        listeners=[
            lambda e: isinstance(e, AttemptStarted) and started.append((e.iteration, e.task.label))
        ],
    )
    assert resumed["execution"]["reused_attempts"] == 7
    assert len(started) == total - 7
    assert not set(started) & set(finished)  # no finished attempt redone
    assert _strip(resumed) == _strip(fresh)


def test_store_refuses_rerun_and_other_config_and_keeps_what_it_has(tmp_path, toy_manager):
    first = run_toy(_config(), tmp_path, toy_manager)
    db = tmp_path / "run.sqlite"
    before = db.read_bytes()
    with pytest.raises(StoreError, match=r"already holds a 'plan' run.*--resume"):
        run_toy(_config(), tmp_path, toy_manager)
    other = _config()
    other["run"]["budget"] = 1400
    with pytest.raises(StoreError, match="different configuration"):
        run_toy(other, tmp_path, toy_manager, resume=True)
    assert db.read_bytes() == before
    # resuming a finished run reproduces it from the store alone, as the first run recorded
    # it (its execution and wall time: tests/session/test_replay.py)
    started: list[object] = []
    again = run_toy(
        _config(),
        tmp_path,
        toy_manager,
        resume=True,
        listeners=[lambda e: isinstance(e, AttemptStarted) and started.append(e)],
    )
    assert not started
    assert again == first


@pytest.mark.slow
def test_two_workers_give_the_same_curriculum(tmp_path, toy_manager):
    cfg = _config()
    cfg["learner"]["seconds_per_eval"] = 0.001
    one = run_toy(cfg, tmp_path / "one", toy_manager, workers=1)
    two = run_toy(cfg, tmp_path / "two", toy_manager, workers=2)
    assert two["execution"]["workers"] == 2
    assert _strip(two) == _strip(one)
    assert (tmp_path / "two" / "curriculum.json").exists()


@pytest.mark.slow
def test_parallel_attempts_are_cancelled_when_the_target_is_solved(tmp_path, toy_manager):
    # the target (d=1: 1200 timesteps) is solved while the others, unsolvable, still run
    cfg = toy_config(
        {"x": 0},
        {"x": 1},
        n=5,
        budget=3000,
        learner={"unsolvable": ["0.25", "0.5", "0.75"], "seconds_per_eval": 0.02},
    )
    serial = run_toy(cfg, tmp_path / "one", toy_manager, workers=1)
    parallel = run_toy(cfg, tmp_path / "two", toy_manager, workers=2)
    assert labels(parallel) == labels(serial) == ["0", "1"]
    assert _strip(parallel) == _strip(serial)
    assert serial["execution"]["speculative_timesteps"] == 0
    assert 0 < parallel["execution"]["speculative_timesteps"] < 3000
    with sqlite3.connect(tmp_path / "two" / "run.sqlite") as db:
        rows = db.execute(
            "SELECT label, cancelled, speculative, timesteps FROM attempts WHERE speculative = 1"
        ).fetchall()
    assert rows and all(cancelled == 1 and t < 3000 for _, cancelled, _, t in rows)
