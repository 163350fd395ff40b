"""Damaged stores are refused with one line, never adopted (issue 12, items 6 and 7)."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from acg_core.errors import StoreError
from acg_core.storage.directory import RunDirectory
from acg_core.storage.store import RunStore
from acg_core.testing.kit import acg_process

from .helpers import dump, one_error_line, sql, write_toy


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """One finished toy plan, copied by each test that damages it."""
    folder = tmp_path_factory.mktemp("finished")
    cfg = write_toy(folder)
    done = acg_process("plan", str(cfg), "--out", str(folder / "run"), "--plain")
    assert done.returncode == 0, done.stderr
    return folder


def _copy(finished: Path, tmp_path: Path) -> Path:
    import shutil

    shutil.copytree(finished, tmp_path / "c")
    return tmp_path / "c"


def _empty(store: Path) -> None:
    store.write_bytes(b"")


def _foreign(store: Path) -> None:
    store.unlink()
    with sqlite3.connect(store) as db:
        db.execute("CREATE TABLE photos (id INTEGER)")


def _drop_attempts(store: Path) -> None:
    sql(store, "DROP TABLE attempts")


def _delete_meta(store: Path) -> None:
    sql(store, "DELETE FROM meta")


def _bad_page(store: Path) -> None:
    data = bytearray(store.read_bytes())
    page = 4096
    for i in range(page * 2, min(len(data), page * 3)):
        data[i] = 0xAB
    store.write_bytes(bytes(data))


def _bad_json(store: Path) -> None:
    sql(store, "UPDATE attempts SET curve = '[[1, ' WHERE iteration = 1")


def _wrong_app_id(store: Path) -> None:
    sql(store, "PRAGMA application_id = 12345")


DAMAGE = {
    "empty file": (_empty, "not a readable acg run store"),
    "foreign sqlite": (_foreign, "no table"),
    "dropped attempts": (_drop_attempts, "no table 'attempts'"),
    "deleted meta rows": (_delete_meta, "no meta row"),
    "damaged page": (_bad_page, "not a readable acg run store"),
    "bad json in a row": (_bad_json, "not readable"),
    "another application id": (_wrong_app_id, "application_id"),
}


@pytest.mark.slow
@pytest.mark.parametrize("kind", DAMAGE)
def test_resume_refuses_a_damaged_store_in_one_line(finished, tmp_path, kind):
    folder = _copy(finished, tmp_path)
    store = folder / "run" / "run.sqlite"
    damage, named = DAMAGE[kind]
    damage(store)
    before = _contents(store)
    line = one_error_line(
        acg_process(
            "plan", str(folder / "toy.toml"), "--out", str(folder / "run"), "--resume", "--plain"
        )
    )
    assert named in line and "run.sqlite" in line, line
    assert _contents(store) == before  # nothing adopted, repaired, recreated or lost


def _contents(store: Path) -> object:
    """The attempt rows when SQLite can read them, else the file's bytes."""
    try:
        return dump(store)
    except sqlite3.DatabaseError:
        return store.read_bytes()


@pytest.mark.parametrize("kind", DAMAGE)
def test_report_of_a_damaged_store_is_one_line(finished, tmp_path, kind):
    folder = _copy(finished, tmp_path)
    damage, _ = DAMAGE[kind]
    damage(folder / "run" / "run.sqlite")
    (folder / "run" / "curriculum.json").unlink()
    one_error_line(acg_process("report", str(folder / "run"), "--out", str(tmp_path / "rep")))


@pytest.mark.slow
def test_non_finite_values_in_a_stored_curve_do_not_crash_the_report(finished, tmp_path):
    folder = _copy(finished, tmp_path)
    sql(
        folder / "run" / "run.sqlite", "UPDATE attempts SET curve = '[[100, NaN], [200, Infinity]]'"
    )
    done = acg_process("report", str(folder / "run"), "--out", str(tmp_path / "rep"))
    assert done.returncode in (0, 2) and "Traceback" not in done.stderr, done.stderr


def test_a_second_process_on_one_run_directory_is_refused_naming_the_holder(finished, tmp_path):
    import os

    folder = _copy(finished, tmp_path)
    store = folder / "run" / "run.sqlite"
    before = dump(store)
    from acg_core.config.resolve import load_config

    cfg = load_config(folder / "toy.toml")
    run = RunDirectory(folder / "run")
    holder = RunStore(run, cfg.fingerprint(), cfg.to_dict(), resume=True)
    try:
        line = one_error_line(
            acg_process("plan", str(folder / "toy.toml"), "--out", str(folder / "run"), "--resume")
        )
        assert f"pid {os.getpid()}" in line
        with pytest.raises(StoreError, match="in use by another acg process"):
            RunStore(run, cfg.fingerprint(), cfg.to_dict(), resume=True)
    finally:
        holder.close()
    assert dump(store) == before
    RunStore(run, cfg.fingerprint(), cfg.to_dict(), resume=True).close()  # released


@pytest.mark.slow
def test_a_legacy_store_without_checksums_is_read_and_migrated_on_resume(finished, tmp_path):
    """Stores from before version 2 (the committed ones under docs/results) keep working: read
    as they are, migrated on a writable open with a warning."""
    folder = _copy(finished, tmp_path)
    store = folder / "run" / "run.sqlite"
    run = str((folder / "run").resolve())
    with sqlite3.connect(store) as db:
        db.execute("PRAGMA application_id = 0")
        db.execute("PRAGMA user_version = 0")
        db.execute("UPDATE meta SET value = 'acg.store/1' WHERE key = 'schema'")
        db.execute("UPDATE attempts SET policy = ? || '/' || policy", (run,))
        db.execute("ALTER TABLE attempts DROP COLUMN files")
    RunStore.read_only(folder / "run").close()
    done = acg_process(
        "plan", str(folder / "toy.toml"), "--out", str(folder / "run"), "--resume", "--plain"
    )
    assert done.returncode == 0, done.stderr
    assert "before checksums" in done.stderr
    with sqlite3.connect(store) as db:
        assert db.execute("PRAGMA user_version").fetchone()[0] == 2
        rows = db.execute("SELECT policy, files FROM attempts WHERE policy IS NOT NULL").fetchall()
    assert all(p.startswith("policies/") and p in f for p, f in rows)
