"""The run store's file format: its tables, its identity, and the check every open makes.

An acg store is a SQLite file whose header carries ``PRAGMA application_id`` =
:data:`APPLICATION_ID` and ``PRAGMA user_version`` = :data:`VERSION`, holding the tables of
:data:`DDL` and the ``meta`` rows ``schema``, ``fingerprint`` and ``config``. A file that is
anything else -- empty, another program's database, a store with a table dropped or its
``meta`` rows deleted, a damaged page -- is refused with one line (:class:`StoreError`); it is
never adopted, repaired or recreated.

**Stores from before version 2** (no application id, ``user_version`` 0, ``meta.schema`` =
``acg.store/1``: e.g. the committed stores under ``docs/results/``) are read as they are. A
writable open (``--resume``) migrates one in place, once: the ``files`` column is added, the
stored policy paths are made relative to the run directory, and each policy file found is
hashed *as it is now* (trust on first use, said in a warning): such a store's files are only as
trustworthy as where the directory came from (``docs/security.md``).
"""

from __future__ import annotations

import json
import logging
import sqlite3
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Any

from acg_core.errors import StoreError
from acg_core.files import FileDigest, sha256_of

__all__ = [
    "APPLICATION_ID",
    "DDL",
    "HELD_OUT_DDL",
    "LEGACY_SCHEMA",
    "SCHEMA",
    "VERSION",
    "check",
    "config_of",
    "create",
]

log = logging.getLogger("acg")

SCHEMA = "acg.store/2"
LEGACY_SCHEMA = "acg.store/1"
#: ``acg1`` in ASCII: the SQLite header field that says "this file is an acg run store"
APPLICATION_ID = 0x61636731
VERSION = 2
TABLES = ("meta", "attempts", "events", "runs")
META_KEYS = ("schema", "fingerprint", "config")

DDL = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE attempts (
    key TEXT PRIMARY KEY,
    method TEXT NOT NULL,
    iteration INTEGER NOT NULL,
    label TEXT NOT NULL,
    params TEXT NOT NULL,
    prior TEXT,
    budget INTEGER NOT NULL,
    seed INTEGER NOT NULL,
    solved INTEGER NOT NULL,
    timesteps INTEGER NOT NULL,
    eval_timesteps INTEGER NOT NULL,
    curve TEXT NOT NULL,
    policy TEXT,
    prior_policy TEXT,
    wall_seconds REAL NOT NULL,
    error TEXT,
    cancelled INTEGER NOT NULL,
    speculative INTEGER NOT NULL,
    info TEXT NOT NULL,
    finished_at REAL NOT NULL,
    files TEXT NOT NULL DEFAULT '[]'
);
CREATE INDEX attempts_method ON attempts (method, iteration);
CREATE TABLE events (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    time REAL NOT NULL,
    method TEXT NOT NULL,
    kind TEXT NOT NULL,
    data TEXT NOT NULL
);
CREATE TABLE screenings (
    key TEXT PRIMARY KEY,
    method TEXT NOT NULL,
    iteration INTEGER NOT NULL,
    label TEXT NOT NULL,
    params TEXT NOT NULL,
    prior TEXT,
    seed INTEGER NOT NULL,
    mean_return REAL NOT NULL,
    eval_timesteps INTEGER NOT NULL,
    threshold REAL NOT NULL,
    wall_seconds REAL NOT NULL,
    finished_at REAL NOT NULL
);
CREATE TABLE runs (
    method TEXT PRIMARY KEY,
    status TEXT NOT NULL,
    result TEXT NOT NULL,
    finished_at REAL NOT NULL
);
"""


#: the held-out test set's evaluations (``acg_core.evaluation``): created by the first one
#: recorded, so a store of a run without ``[evaluation]`` stays as it was, and an older store
#: opened read only has none (:meth:`RunStore.held_out` gives no rows)
HELD_OUT_DDL = """
CREATE TABLE IF NOT EXISTS held_out (
    key TEXT PRIMARY KEY,
    method TEXT NOT NULL,
    timesteps INTEGER NOT NULL,
    policy TEXT NOT NULL,
    label TEXT NOT NULL,
    params TEXT NOT NULL,
    seed INTEGER NOT NULL,
    mean_return REAL NOT NULL,
    eval_timesteps INTEGER NOT NULL,
    threshold REAL NOT NULL,
    wall_seconds REAL NOT NULL,
    finished_at REAL NOT NULL
);
"""


#: a legacy store gains the (empty) screenings table when it is migrated
_SCREENINGS_IF_ABSENT = DDL[
    DDL.index("CREATE TABLE screenings") : DDL.index("CREATE TABLE runs")
].replace("CREATE TABLE", "CREATE TABLE IF NOT EXISTS")


def _refuse(path: Path, why: str) -> StoreError:
    return StoreError(
        f"{path}: not a readable acg run store ({why}); nothing was changed "
        "(accepted: the run.sqlite acg plan, acg baseline or acg study wrote; use another --out)"
    )


def create(db: sqlite3.Connection, meta: dict[str, str]) -> None:
    """Make an empty database a version-2 store holding ``meta``."""
    with db:
        db.executescript(DDL)
        db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        db.execute(f"PRAGMA user_version = {VERSION}")
        db.executemany("INSERT INTO meta VALUES (?, ?)", list(meta.items()))


def check(db: sqlite3.Connection, path: Path, *, quick: bool = True) -> dict[str, str]:
    """The ``meta`` rows of a complete acg store (version 2, or a legacy one).

    :raises StoreError: for anything else, or a damaged file.
    """
    try:
        app = db.execute("PRAGMA application_id").fetchone()[0]
        version = db.execute("PRAGMA user_version").fetchone()[0]
        if quick and db.execute("PRAGMA quick_check").fetchone()[0] != "ok":
            raise _refuse(path, "damaged: PRAGMA quick_check failed")
        names = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        missing = [t for t in TABLES if t not in names]
        if missing:
            raise _refuse(path, f"no table {missing[0]!r}")
        meta = dict(db.execute("SELECT key, value FROM meta").fetchall())
    except sqlite3.DatabaseError as exc:
        raise _refuse(path, f"unreadable: {exc}") from None
    absent = [k for k in META_KEYS if k not in meta]
    if absent:
        raise _refuse(path, f"no meta row {absent[0]!r}")
    wrong = [k for k in META_KEYS if not isinstance(meta[k], str)]
    if wrong:
        raise _refuse(path, f"meta row {wrong[0]!r} is not text")
    config_of(meta["config"], path)
    if (app, version) == (APPLICATION_ID, VERSION) and meta["schema"] == SCHEMA:
        return meta
    if (app, version) == (0, 0) and meta["schema"] == LEGACY_SCHEMA:
        return meta
    raise _refuse(
        path, f"application_id {app:#x}, user_version {version}, schema {meta['schema']!r}"
    )


def config_of(text: str, path: Path) -> dict[str, Any]:
    """The ``meta.config`` row as the JSON object it must be.

    :raises StoreError: for anything else (one line naming the store and the row).
    """
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as exc:
        raise _refuse(path, f"meta row 'config' is not JSON ({type(exc).__name__})") from None
    if not isinstance(data, dict):
        raise _refuse(path, f"meta row 'config' is a JSON {type(data).__name__}, not an object")
    return data


def is_legacy(db: sqlite3.Connection) -> bool:
    return bool(db.execute("PRAGMA application_id").fetchone()[0] == 0)


def migrate(db: sqlite3.Connection, directory: Path) -> None:
    """Bring a legacy store to version 2 in place (one transaction; see the module doc)."""
    rows = db.execute("SELECT key, policy, prior_policy FROM attempts").fetchall()
    with db:
        db.execute("ALTER TABLE attempts ADD COLUMN files TEXT NOT NULL DEFAULT '[]'")
        db.executescript(_SCREENINGS_IF_ABSENT)
        for key, policy, prior in rows:
            policy, prior = _legacy_relative(policy), _legacy_relative(prior)
            files = _hash_found(directory, policy)
            db.execute(
                "UPDATE attempts SET policy = ?, prior_policy = ?, files = ? WHERE key = ?",
                (policy, prior, json.dumps([f.to_json() for f in files]), key),
            )
        db.execute("UPDATE meta SET value = ? WHERE key = 'schema'", (SCHEMA,))
        db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        db.execute(f"PRAGMA user_version = {VERSION}")
    log.warning(
        "%s: a store from before checksums; migrated to %s: its %d policy paths are now "
        "relative to the run directory and the files found were hashed as they are now "
        "(trust them only as far as you trust where the directory came from)",
        directory,
        SCHEMA,
        len(rows),
    )


def _legacy_relative(path: str | None) -> str | None:
    """A legacy store's policy path (as the first run's ``--out`` was typed) as a path
    relative to the run directory: from its last ``policies`` component on."""
    if not path:
        return None
    parts = PureWindowsPath(path).parts if "\\" in path else PurePosixPath(path).parts
    if "policies" not in parts:
        return path
    last = len(parts) - 1 - parts[::-1].index("policies")
    return PurePosixPath(*parts[last:]).as_posix()


def _hash_found(directory: Path, policy: str | None) -> list[FileDigest]:
    if not policy or PurePosixPath(policy).is_absolute() or ".." in PurePosixPath(policy).parts:
        return []
    found = directory / policy
    return [FileDigest(policy, sha256_of(found))] if found.is_file() else []
