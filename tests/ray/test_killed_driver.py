"""A driver killed with SIGKILL takes the local Ray instance it started with it (issue 24,
finding 7): Ray's own services die with their parent (fate sharing), but a worker in the
middle of a task used to notice its raylet was gone only a minute later; acg's Ray workers
watch their parent and leave within seconds."""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from acg_core.testing.kit import environment, write_config

pytest.importorskip("ray")


def _children() -> dict[int, list[int]]:
    out: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError, IndexError):
            continue
        out.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    return out


def _descendants(pid: int) -> set[int]:
    children, found, todo = _children(), set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            if "zombie" not in Path(f"/proc/{pid}/status").read_text():
                alive.add(pid)
        except FileNotFoundError:
            pass
    return alive


def _tasks(pids: set[int]) -> set[int]:
    """Those of ``pids`` that are Ray workers running one of acg's tasks."""
    found = set()
    for pid in pids:
        try:
            if b"ray::attempt_task" in Path(f"/proc/{pid}/cmdline").read_bytes():
                found.add(pid)
        except FileNotFoundError:
            pass
    return found


def _commands(pids: set[int]) -> list[str]:
    out = []
    for pid in pids:
        with contextlib.suppress(FileNotFoundError):
            out.append(Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")[0].decode()[-60:])
    return out


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_a_killed_driver_leaves_no_ray_process_behind(tmp_path):
    # each attempt sleeps 0.5 s per evaluation: the workers are in the middle of a task
    cfg = write_config(tmp_path, "toy", learner={"seconds_per_eval": 0.5})
    args = ["plan", str(cfg), "--out", str(tmp_path / "run"), "--plain", "--executor", "ray"]
    driver = subprocess.Popen(
        [sys.executable, "-m", "acg_core.cli", *args],
        env=environment(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    family: set[int] = set()
    try:
        deadline = time.monotonic() + 180
        while not _tasks(family):
            assert driver.poll() is None and time.monotonic() < deadline, "no attempt started"
            time.sleep(0.5)
            family |= _descendants(driver.pid)
        time.sleep(1.0)
        family |= _descendants(driver.pid)
    finally:
        driver.send_signal(signal.SIGKILL)  # no clean-up at all
        driver.wait(timeout=60)
    killed = time.monotonic()
    while _alive(family) and time.monotonic() - killed < 60:
        time.sleep(0.5)
    left = time.monotonic() - killed
    assert not _alive(family), f"Ray processes left after 60 s: {_commands(_alive(family))}"
    assert left < 15, f"Ray processes left for {left:.0f} s"
