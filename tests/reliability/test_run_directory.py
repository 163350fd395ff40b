"""Run directories that move, and the trust rules for their files (issue 12, items 1 and 2)."""

from __future__ import annotations

import hashlib
import json
import shutil
import sqlite3
from pathlib import Path

import pytest

from acg_core.testing.kit import acg_process

from .helpers import curriculum, dump, one_error_line, sql, write_toy


def _interrupted(tmp_path: Path, out: str, cwd: Path) -> Path:
    """A plan of the toy config stopped after its first iterations: run it fully, then delete
    the later attempts and the result, as a kill would have left it."""
    cfg = write_toy(tmp_path)
    done = acg_process("plan", str(cfg), "--out", out, "--plain", cwd=cwd)
    assert done.returncode == 0, done.stderr
    run = cwd / out
    with sqlite3.connect(run / "run.sqlite") as db:
        db.execute("DELETE FROM attempts WHERE iteration >= 2")
        db.execute("DELETE FROM runs")
    (run / "curriculum.json").unlink()
    return run


@pytest.mark.slow
def test_stored_policy_paths_are_relative_to_the_run_directory(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    run = _interrupted(tmp_path, "runs/a", work)
    with sqlite3.connect(run / "run.sqlite") as db:
        paths = [p for (p,) in db.execute("SELECT policy FROM attempts") if p]
    assert paths and all(p.startswith("policies/") for p in paths), paths


@pytest.mark.slow
def test_a_moved_run_directory_resumes_from_another_cwd(tmp_path):
    """Rename the run directory, put another run at its old name, resume from another cwd:
    the result is the uninterrupted one and the other run's files are never opened."""
    cfg = write_toy(tmp_path)
    fresh = tmp_path / "fresh"
    assert acg_process("plan", str(cfg), "--out", str(fresh), "--plain").returncode == 0
    work = tmp_path / "work"
    work.mkdir()
    old = _interrupted(tmp_path, "runs/a", work)
    moved = tmp_path / "elsewhere" / "b"
    moved.parent.mkdir()
    shutil.move(str(old), str(moved))
    shutil.copytree(moved, old)  # another run at the old name, its policies garbage
    for policy in (old / "policies").rglob("*.json"):
        policy.write_text("not the prior you are looking for")
    other_cwd = tmp_path / "other"
    other_cwd.mkdir()
    done = acg_process(
        "plan", str(cfg), "--out", "../elsewhere/b", "--resume", "--plain", cwd=other_cwd
    )
    assert done.returncode == 0, done.stderr
    assert curriculum(moved) == curriculum(fresh)


@pytest.mark.slow
def test_a_changed_policy_file_is_refused_naming_it(tmp_path):
    run = _interrupted(tmp_path, "run", tmp_path)
    before = dump(run / "run.sqlite")
    prior = next((run / "policies" / "initial").glob("*.json"))
    data = json.loads(prior.read_text())
    data["trained_timesteps"] += 1
    prior.write_text(json.dumps(data))
    line = one_error_line(
        acg_process("plan", str(tmp_path / "toy.toml"), "--out", str(run), "--resume", "--plain")
    )
    assert prior.name in line and "SHA-256" in line
    assert dump(run / "run.sqlite") == before


@pytest.mark.slow
def test_a_stored_path_outside_the_run_directory_is_refused(tmp_path):
    outside = tmp_path / "outside.toy.json"
    for bad in (str(outside), "../outside.toy.json"):
        run = _interrupted(tmp_path, f"run-{len(bad)}", tmp_path)
        shutil.copy(next((run / "policies" / "initial").glob("*.json")), outside)
        digest = json.dumps([[bad, hashlib.sha256(outside.read_bytes()).hexdigest()]])
        sql(
            run / "run.sqlite",
            "UPDATE attempts SET policy = ?, files = ? WHERE method = 'initial'",
            bad,
            digest,
        )
        sql(run / "run.sqlite", "DELETE FROM attempts WHERE method != 'initial'")
        line = one_error_line(
            acg_process(
                "plan", str(tmp_path / "toy.toml"), "--out", str(run), "--resume", "--plain"
            )
        )
        assert bad in line and "inside the run directory" in line


@pytest.mark.slow
def test_a_missing_policy_file_is_refused_naming_it(tmp_path):
    run = _interrupted(tmp_path, "run", tmp_path)
    prior = next((run / "policies" / "initial").glob("*.json"))
    prior.unlink()
    line = one_error_line(
        acg_process("plan", str(tmp_path / "toy.toml"), "--out", str(run), "--resume", "--plain")
    )
    assert prior.name in line and "missing" in line
