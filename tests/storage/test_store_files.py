"""The store's own files are checked (issue 24, findings 6, 7 and 11): what is not a regular
file where ``run.sqlite`` or ``.acg-lock`` should be, a ``meta.config`` row that is not a JSON
object, a wrongly typed column, are one ``acg: error:`` line; a refused ``--resume`` writes
nothing; a hot journal left by ``kill -9`` does not stop ``acg report``; the lock file goes when
the run ends."""

from __future__ import annotations

import hashlib
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

from acg_core.errors import StoreError
from acg_core.storage import lock as lock_module
from acg_core.storage.lock import LOCK_FILE, RunLock, holder
from acg_core.testing.kit import Project


def _one_line(done: object, *words: str) -> str:
    output = done.output  # type: ignore[attr-defined]
    assert done.exit_code == 2, output  # type: ignore[attr-defined]
    assert "Traceback" not in output
    lines = [line for line in output.splitlines() if line.strip()]
    assert lines[-1].startswith("acg: error:"), output
    for word in words:
        assert word in lines[-1], output
    return lines[-1]


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def finished(tmp_path: Path) -> Project:
    """A project with a finished toy plan in ``r``."""
    project = Project(tmp_path, "toy")
    done = project.acg("plan", "CONFIG", "--out", "r")
    assert done.exit_code == 0, done.output
    return project


# -- the lock ---------------------------------------------------------------------------------
@pytest.mark.slow
def test_the_lock_file_goes_when_the_run_ends(finished: Project) -> None:
    assert not finished.path("r", LOCK_FILE).exists()
    done = finished.acg("plan", "CONFIG", "--out", "r", "--resume")
    assert done.exit_code == 0, done.output
    assert not finished.path("r", LOCK_FILE).exists()


def test_a_lock_removed_by_its_holder_is_taken_on_the_new_file(tmp_path: Path) -> None:
    first, second = RunLock(tmp_path), RunLock(tmp_path)
    first.acquire()
    with pytest.raises(StoreError, match=f"pid {os.getpid()}"):
        second.acquire()
    assert holder(tmp_path) == str(os.getpid())
    first.release()
    assert not (tmp_path / LOCK_FILE).exists()
    second.acquire()
    assert (tmp_path / LOCK_FILE).read_text() == f"{os.getpid()}\n"
    second.release()


def test_an_acquirer_that_locked_a_removed_file_tries_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The holder unlinked the file between our open and our flock: the lock we got is on a
    file nobody else will open, so acquire() opens the name again."""
    real = lock_module._same_file
    calls: list[int] = []

    def first_time_gone(fd: int, dir_fd: int) -> bool:
        calls.append(fd)
        if len(calls) == 1:
            os.unlink(LOCK_FILE, dir_fd=dir_fd)  # what a releasing holder does
            return real(fd, dir_fd)
        return real(fd, dir_fd)

    monkeypatch.setattr(lock_module, "_same_file", first_time_gone)
    lock = RunLock(tmp_path)
    lock.acquire()
    assert len(calls) == 2
    assert (tmp_path / LOCK_FILE).read_text() == f"{os.getpid()}\n"
    lock.release()


# -- run.sqlite --------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("kind", ["directory", "fifo"])
def test_a_store_that_is_not_a_regular_file_is_one_line(tmp_path: Path, kind: str) -> None:
    project = Project(tmp_path, "toy")
    store = project.path("r", "run.sqlite")
    store.parent.mkdir()
    if kind == "directory":
        store.mkdir()
    else:
        os.mkfifo(store)
    _one_line(project.acg("plan", "CONFIG", "--out", "r"), "run.sqlite")
    _one_line(project.acg("report", "r"), "run.sqlite")


@pytest.mark.slow
@pytest.mark.parametrize("value", ["[1, 2]", '"text"', "3", "not json"])
def test_a_config_row_that_is_not_a_json_object_is_one_line(finished: Project, value: str) -> None:
    with sqlite3.connect(finished.path("r", "run.sqlite")) as db:
        db.execute("UPDATE meta SET value = ? WHERE key = 'config'", (value,))
    before = _digest(finished.path("r", "run.sqlite"))
    _one_line(finished.acg("plan", "CONFIG", "--out", "r", "--resume"), "meta row 'config'")
    _one_line(finished.acg("report", "r"), "meta row 'config'")
    _one_line(finished.acg("render", "r"), "meta row 'config'")
    _one_line(finished.acg("train", "r/curriculum.json", "--seeds", "1", "--out", "t"))
    assert _digest(finished.path("r", "run.sqlite")) == before


@pytest.mark.slow
@pytest.mark.parametrize(
    ("column", "value"), [("timesteps", "many"), ("seed", b"\x00\x01"), ("wall_seconds", "fast")]
)
def test_a_wrongly_typed_column_is_one_line(finished: Project, column: str, value: object) -> None:
    with sqlite3.connect(finished.path("r", "run.sqlite")) as db:
        db.execute(f"UPDATE attempts SET {column} = ?", (value,))
    _one_line(finished.acg("report", "r"), f"column {column}")
    _one_line(finished.acg("plan", "CONFIG", "--out", "r", "--resume"), f"column {column}")


@pytest.mark.slow
def test_a_refused_resume_writes_nothing(finished: Project) -> None:
    store = finished.path("r", "run.sqlite")
    with sqlite3.connect(store) as db:
        prior = db.execute("SELECT policy FROM attempts WHERE iteration = 0").fetchone()[0]
    finished.path("r", prior).unlink()
    before = _digest(store)
    line = _one_line(finished.acg("plan", "CONFIG", "--out", "r", "--resume"), prior)
    assert "nothing was changed" in line
    assert _digest(store) == before
    assert not finished.path("r", LOCK_FILE).exists()


_KILLED_IN_A_TRANSACTION = """
import os, sqlite3, sys
db = sqlite3.connect(sys.argv[1], isolation_level=None)
db.execute("PRAGMA cache_size = 1")  # pages spill to the file before the commit
db.execute("BEGIN")
db.execute("UPDATE attempts SET info = ?", ("x" * 4000,))
db.execute("DELETE FROM runs")
os._exit(9)  # as kill -9 would: the journal stays, hot
"""


@pytest.mark.slow
def test_a_hot_journal_does_not_stop_the_report(finished: Project) -> None:
    store = finished.path("r", "run.sqlite")
    with sqlite3.connect(store) as db:
        committed = db.execute("SELECT key, info FROM attempts ORDER BY key").fetchall()
    subprocess.run([sys.executable, "-c", _KILLED_IN_A_TRANSACTION, str(store)], check=False)
    journal = finished.path("r", "run.sqlite-journal")
    assert journal.exists() and journal.stat().st_size > 0
    done = finished.acg("report", "r")
    assert done.exit_code == 0, done.output
    assert not journal.exists()
    with sqlite3.connect(store) as db:
        assert db.execute("SELECT key, info FROM attempts ORDER BY key").fetchall() == committed
        assert db.execute("SELECT count(*) FROM runs").fetchone()[0] == 1
