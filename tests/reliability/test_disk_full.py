"""A full disk (issue 24, finding 6): every command that writes ends with one line
``acg: error: ...: no space left on device ...`` and exit 2, no traceback, and the store
stays whole (SQLite rolls back the change it could not finish), so ``--resume`` goes on.

Two honest ways to fill a disk: a small ``tmpfs`` mounted for the test (a real ``ENOSPC``;
needs root, skipped otherwise) and a file size limit (``RLIMIT_FSIZE``, ``ulimit -f``) set
in the child process, which needs nothing (``EFBIG``, which SQLite reports as
``SQLITE_IOERR_WRITE``).
"""

from __future__ import annotations

import os
import resource
import shutil
import sqlite3
import subprocess
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from acg_core.testing.kit import acg_process, environment, write_config

from .helpers import curriculum, dump, one_error_line


def _mount(folder: Path, size: str) -> None:
    folder.mkdir(parents=True)
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", f"acg-test-{uuid.uuid4().hex[:8]}", folder],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")


@pytest.fixture
def small_disk(tmp_path: Path) -> Iterator[Path]:
    """A 2 MB tmpfs (root only)."""
    if os.geteuid() != 0 or not shutil.which("mount"):
        pytest.skip("mounting a small tmpfs needs root")
    disk = tmp_path / "disk"
    _mount(disk, "2m")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", disk], check=False)


def _fill(disk: Path, leave: int) -> None:
    """Fill ``disk`` until ``leave`` bytes are free."""
    free = shutil.disk_usage(disk).free
    with open(disk / "filler", "wb") as f:
        f.write(b"\0" * max(0, free - leave))


def _whole(store: Path) -> int:
    """The number of attempts of a store that passes SQLite's integrity check."""
    with sqlite3.connect(store) as db:
        assert db.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
        return int(db.execute("SELECT count(*) FROM attempts").fetchone()[0])


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> tuple[Path, Path]:
    """A configuration and a finished run of it (outside any small disk)."""
    folder = tmp_path_factory.mktemp("finished")
    cfg = write_config(folder, "toy")
    done = acg_process("plan", cfg, "--out", folder / "run", "--plain")
    assert done.returncode == 0, done.stderr
    return cfg, folder / "run"


@pytest.mark.slow
def test_a_run_filling_the_disk_is_one_line_and_resumes_to_the_same_curriculum(tmp_path, finished):
    cfg, uninterrupted = finished
    disk = tmp_path / "tiny"
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    _mount(disk, "300k")  # the toy's store grows past it half-way through the run
    try:
        out = disk / "run"
        line = one_error_line(acg_process("plan", cfg, "--out", out, "--plain"))
        assert "no space left on device" in line, line
        stored = _whole(out / "run.sqlite")
        assert stored > 0
        before = dump(out / "run.sqlite")
        roomy = tmp_path / "roomy"
        shutil.copytree(out, roomy)
    finally:
        subprocess.run(["umount", "-l", disk], check=False)
    done = acg_process("plan", cfg, "--out", roomy, "--resume", "--plain")
    assert done.returncode == 0, done.stderr
    assert curriculum(roomy) == curriculum(uninterrupted)
    after = {row[0]: row for row in dump(roomy / "run.sqlite")}
    assert all(after[row[0]] == row for row in before)  # nothing stored was redone or lost


#: each command that writes, and the bytes left free for it (the study gets room to start:
#: it fills the disk mid-run, not at its check that the directory is writable)
COMMANDS: dict[str, tuple[list[str], int]] = {
    "plan": (["plan", "{cfg}", "--out", "{disk}/new", "--plain"], 4096),
    "plan --workers 2": (["plan", "{cfg}", "--out", "{disk}/new", "--workers", "2"], 4096),
    "plan --resume (replay)": (["plan", "{cfg}", "--out", "{disk}/run", "--resume"], 4096),
    "baseline": (["baseline", "scratch", "{cfg}", "--out", "{disk}/run", "--plain"], 4096),
    "study": (["study", "{cfg}", "--out", "{disk}/study", "--seeds", "2", "--plain"], 30_000),
    "train": (["train", "{disk}/run/curriculum.json", "--out", "{disk}/train"], 4096),
    "report": (["report", "{disk}/run"], 4096),
    "report --format html": (["report", "{disk}/run", "--format", "html"], 4096),
}


@pytest.mark.slow
@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_command_on_a_full_disk_is_one_line(small_disk, finished, command):
    cfg, run = finished
    shutil.copytree(run, small_disk / "run")
    before = dump(small_disk / "run" / "run.sqlite")
    args, leave = COMMANDS[command]
    _fill(small_disk, leave)
    done = acg_process(*[a.format(cfg=cfg, disk=small_disk) for a in args], timeout=300)
    line = one_error_line(done)
    assert "no space left on device" in line, line
    assert dump(small_disk / "run" / "run.sqlite") == before
    _whole(small_disk / "run" / "run.sqlite")


def test_a_run_over_the_file_size_limit_is_one_line_and_keeps_its_store(tmp_path):
    """``ulimit -f``: writes past the limit fail with EFBIG (Python ignores SIGXFSZ)."""
    cfg = write_config(tmp_path, "toy")
    out = tmp_path / "run"
    limit = 60_000

    def capped() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    done = subprocess.run(
        [sys.executable, "-m", "acg_core.cli", "plan", str(cfg), "--out", str(out), "--plain"],
        capture_output=True,
        text=True,
        timeout=300,
        env=environment(),
        preexec_fn=capped,
    )
    line = one_error_line(done)
    assert "file size limit" in line and "run.sqlite" in line, line
    assert _whole(out / "run.sqlite") >= 0
