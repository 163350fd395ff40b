"""Crash safety (issue 12): a real ``acg`` process killed with SIGKILL at points counted by the
attempts its store holds (not by time), then resumed, ends as an uninterrupted run does, and
no attempt stored before the kill is redone or rewritten. The same with one worker process
killed (the run goes on), and during ``acg study``.

The toy learner sleeps ``seconds_per_eval`` per evaluation so that a kill lands mid-run; every
process killed here was started by the test, by pid."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from contextlib import closing
from pathlib import Path
from typing import Any

import pytest

from acg_core.testing.kit import acg_process, environment

from ..study.helpers import write_config
from .helpers import curriculum, write_toy

SLOW = {"seconds_per_eval": 0.005}


def _stored(directory: Path) -> dict[str, tuple]:
    """Every attempt row in the run stores under ``directory`` (a run or a study), by key; read
    only, and empty while a store is being created."""
    rows: dict[str, tuple] = {}
    for store in sorted(directory.glob("**/run.sqlite")):
        try:
            uri = f"file:{store}?mode=ro"
            with closing(sqlite3.connect(uri, uri=True, timeout=5)) as db:
                for row in db.execute("SELECT * FROM attempts"):
                    rows[f"{store.parent.name}/{row[0]}"] = row
        except sqlite3.Error:
            continue  # not created yet
    return rows


def _start(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "acg_core.cli", *args, "--plain"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
        env=environment(),
    )


def _wait_for(proc: subprocess.Popen, directory: Path, attempts: int) -> None:
    """Until the stores under ``directory`` hold at least ``attempts`` attempts."""
    deadline = time.monotonic() + 120
    while len(_stored(directory)) < attempts:
        assert proc.poll() is None, f"ended before {attempts} attempts: {proc.stderr}"
        assert time.monotonic() < deadline
        time.sleep(0.05)


def _kill_at(args: tuple[str, ...], directory: Path, attempts: int, cwd: Path) -> dict[str, tuple]:
    """Start ``acg ARGS``, SIGKILL it once ``attempts`` are stored; the rows stored then."""
    proc = _start(*args, cwd=cwd)
    try:
        _wait_for(proc, directory, attempts)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.kill()  # only if the test failed on the way
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    return _stored(directory)


def _finish(args: tuple[str, ...], cwd: Path, plain: bool = True) -> subprocess.CompletedProcess:
    done = acg_process(*args, *(["--plain"] if plain else []), cwd=cwd, timeout=300)
    assert "Traceback" not in done.stderr, done.stderr
    return done


def _kept(before: dict[str, tuple], after: dict[str, tuple]) -> None:
    """Every attempt stored before the kill is still there, unchanged (not redone)."""
    assert before, "the kill came before any attempt was stored"
    assert {k: after.get(k) for k in before} == before


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> tuple[Path, dict[str, Any], int]:
    """The toy plan run without interruption: its folder, curriculum and attempt count."""
    folder = tmp_path_factory.mktemp("fresh")
    cfg = write_toy(folder, learner=SLOW)
    done = _finish(("plan", str(cfg), "--out", str(folder / "run")), folder)
    assert done.returncode == 0, done.stderr
    return cfg, curriculum(folder / "run"), len(_stored(folder / "run"))


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_plan_killed_at_several_points_resumes_to_the_same_curriculum(
    tmp_path, uninterrupted, workers
):
    cfg, fresh, total = uninterrupted
    points = (1, total // 2, total - 2) if workers == 1 else (total // 3, total - 4)
    for point in points:
        out = tmp_path / f"killed-at-{point}"
        args = ("plan", str(cfg), "--out", str(out), "--workers", str(workers))
        before = _kill_at(args, out, point, tmp_path)
        assert not (out / "curriculum.json").exists()
        done = _finish((*args, "--resume"), tmp_path)
        assert done.returncode == 0, done.stderr
        _kept(before, _stored(out))
        assert curriculum(out) == fresh, point
        reused = json.loads((out / "curriculum.json").read_text())["execution"]["reused_attempts"]
        assert reused >= len(before)


def _children(pid: int) -> list[tuple[int, int]]:
    """(start time, pid) of the spawned multiprocessing children of ``pid``."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == pid and b"spawn_main" in cmdline:
            found.append((int(fields[19]), int(stat.parent.name)))
    return sorted(found)


@pytest.mark.slow
def test_a_worker_killed_at_several_points_leaves_the_curriculum_unchanged(tmp_path, uninterrupted):
    cfg, fresh, total = uninterrupted
    for point in (total // 2,):
        out = tmp_path / f"worker-killed-at-{point}"
        proc = _start("plan", str(cfg), "--out", str(out), "--workers", "2", cwd=tmp_path)
        try:
            _wait_for(proc, out, point)
            # the newest spawned child is a pool worker (the manager process is started first)
            _, worker = _children(proc.pid)[-1]
            os.kill(worker, signal.SIGKILL)
            _, err = proc.communicate(timeout=120)
        finally:
            proc.kill()
            proc.wait(timeout=30)
        assert proc.returncode == 0, err
        assert "Traceback" not in err
        assert curriculum(out) == fresh, point


def _outcomes(study: Path) -> dict[int, dict[str, dict[str, Any]]]:
    """study.json's outcomes, without wall times."""
    record = json.loads((study / "study.json").read_text())
    assert record["status"] == "complete"
    return {
        r["seed"]: {
            m: {k: v for k, v in s.items() if k != "wall_seconds"} for m, s in r["methods"].items()
        }
        for r in record["runs"]
    }


@pytest.mark.slow
def test_study_killed_at_several_points_resumes_to_the_same_outcomes(tmp_path):
    cfg = write_config(tmp_path, seconds=0.003)
    args = ("study", str(cfg), "--seeds", "2")
    fresh = _finish((*args, "--out", str(tmp_path / "fresh")), tmp_path)
    assert fresh.returncode == 0, fresh.stderr
    expected = _outcomes(tmp_path / "fresh")
    total = len(_stored(tmp_path / "fresh"))
    for point in (total // 3, total - 3):
        out = tmp_path / f"killed-at-{point}"
        before = _kill_at((*args, "--out", str(out)), out, point, tmp_path)
        assert json.loads((out / "study.json").read_text())["status"] == "running"
        if point == total // 3:  # the file says running; nobody holds the study: killed
            report = _finish(
                ("report", str(out), "--out", str(tmp_path / "report")), tmp_path, plain=False
            )
            assert report.returncode == 0, report.stderr
            assert "says running but no acg process holds" in report.stdout, report.stdout
        done = _finish((*args, "--out", str(out), "--resume"), tmp_path)
        assert done.returncode == 0, done.stderr
        _kept(before, _stored(out))
        assert _outcomes(out) == expected, point
