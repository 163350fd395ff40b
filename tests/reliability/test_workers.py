"""Workers that die or hang (issue 12, item 5)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from acg_core.testing.kit import environment, labels, run_toy, toy_config


def _config(**learner):
    return toy_config(
        {"x": 0, "y": 0}, {"x": 2, "y": 2}, n=3, learner={"name": "faulty", **learner}
    )


@pytest.mark.slow
def test_a_killed_worker_is_retried_once_in_a_fresh_process(tmp_path, faulty_manager):
    fresh = run_toy(_config(), tmp_path / "fresh", faulty_manager, workers=2)
    marker = tmp_path / "died"
    result = run_toy(
        _config(die_on="1-1", die_marker=str(marker)), tmp_path / "run", faulty_manager, workers=2
    )
    assert marker.exists()  # the worker did die
    assert result["status"] == fresh["status"] and labels(result) == labels(fresh)
    assert result["iterations"] == fresh["iterations"]


def test_a_worker_that_always_dies_is_an_error_naming_the_task(tmp_path, faulty_manager):
    result = run_toy(
        _config(die_on="1-1", die_marker="always"),
        tmp_path / "run",
        faulty_manager,
        workers=2,
    )
    assert result["status"] == "failed"
    assert "attempt on 1-1 died, also when run again" in result["error"]


# the child's SIGINT is Python's default whatever the suite was started from (a background job
# or ``trap '' INT`` hands on an ignored SIGINT, and this script is not acg, which sets its own)
_HANG = """
import signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)
from tests.conftest import *  # noqa
import acg_costs, acg_strategies, acg_toy
from acg_core.plugin.manager import PluginManager
from tests.reliability import faulty
from acg_core.testing.kit import run_toy, toy_config
pm = PluginManager(autoload=False)
for m, n in ((acg_toy, "toy"), (acg_costs, "costs"), (acg_strategies, "s"), (faulty, "f")):
    pm.register(m, n)
cfg = toy_config({{"x": 0, "y": 0}}, {{"x": 2, "y": 2}}, n=3,
                 learner={{"name": "faulty", "hang_on": "1-1", "die_marker": {marker!r}}})
run_toy(cfg, {out!r}, pm, workers=2)
"""


def _hanging_run(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    marker = tmp_path / "hanging"
    script = _HANG.format(marker=str(marker), out=str(tmp_path / "r"))
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stderr=subprocess.PIPE, text=True, env=environment()
    )
    deadline = time.monotonic() + 120
    while not marker.exists():
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr
        time.sleep(0.2)
    return proc, marker


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}").exists() and "zombie" not in Path(f"/proc/{pid}/status").read_text()


@pytest.mark.slow
def test_ctrl_c_ends_within_seconds_whatever_the_learner_does(tmp_path):
    proc, marker = _hanging_run(tmp_path)
    worker = int(marker.read_text())
    started = time.monotonic()
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=30)
    assert time.monotonic() - started < 15
    time.sleep(1.0)
    assert not _alive(worker)


@pytest.mark.slow
def test_workers_exit_when_the_main_process_is_killed(tmp_path):
    proc, marker = _hanging_run(tmp_path)
    worker = int(marker.read_text())
    proc.kill()
    proc.wait(timeout=10)
    deadline = time.monotonic() + 10
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _alive(worker)
