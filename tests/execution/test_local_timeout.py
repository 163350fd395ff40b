"""``run.attempt_timeout`` on the local executors (issue 24, finding 4): an attempt whose
learner hangs and ignores ``context.cancelled()`` is ended by force after its timeout and the
grace (its worker killed), recorded as the timeout's error naming the task, and the run fails
cleanly; ``--resume`` runs it again. On one worker a run with a timeout runs its attempts in a
worker process, since one in the engine's own process could not be ended."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from acg_core.execution import ProcessExecutor, SerialExecutor, make_executor, pool
from acg_core.testing.kit import labels, run_toy, toy_config


@pytest.fixture
def hanging_manager(toy_manager):
    from . import hanging

    toy_manager.register(hanging, "hanging")
    return toy_manager


def _alive(pid: int) -> bool:
    try:
        return "zombie" not in Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False


def _config(marker: Path, timeout: float = 1.0):
    learner = {"name": "hanging", "on": "1-1", "marker": str(marker)}
    return toy_config(
        {"x": 0, "y": 0}, {"x": 2, "y": 2}, learner=learner, run={"attempt_timeout": timeout}
    )


def test_one_worker_with_a_timeout_runs_attempts_in_a_worker_process():
    with make_executor(1, attempt_timeout=5.0) as timed:
        assert isinstance(timed, ProcessExecutor) and timed.workers == 1
    assert isinstance(make_executor(1), SerialExecutor)


@pytest.mark.slow
@pytest.mark.timeout(120)
@pytest.mark.parametrize("workers", [1, 2])
def test_a_hung_attempt_is_killed_after_timeout_and_grace_then_resumed(
    tmp_path, hanging_manager, toy_manager, monkeypatch, workers
):
    monkeypatch.setattr(pool, "GRACE_SECONDS", 1.0)
    marker = tmp_path / "hung"
    started = time.monotonic()
    result = run_toy(_config(marker), tmp_path / "run", hanging_manager, workers=workers)
    assert time.monotonic() - started < 60
    assert result["status"] == "failed"
    error = result["error"]
    assert (
        "1-1" in error and "TimeoutError: the attempt exceeded run.attempt_timeout = 1 s" in error
    )
    assert "Traceback" not in error
    hung = int(marker.read_text())
    deadline = time.monotonic() + 5
    while _alive(hung) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(hung)  # its worker was killed, not left to hang
    plain = run_toy(toy_config({"x": 0, "y": 0}, {"x": 2, "y": 2}), tmp_path / "plain", toy_manager)
    again = run_toy(
        _config(marker), tmp_path / "run", hanging_manager, workers=workers, resume=True
    )
    assert again["status"] == plain["status"] == "solved", again.get("error")
    assert labels(again) == labels(plain)
