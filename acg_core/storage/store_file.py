"""How ``run.sqlite`` is opened: never through a link, never a special file, the same file
after SQLite opened it as before, and read-only opens that roll back a hot journal.

SQLite opens by name and follows symbolic links, so :class:`~acg_core.storage.store.RunStore`
checks the name first (:func:`store_file`), creates a new store itself without following a
link (:func:`new_store_file`) and checks after connecting that the name still names the file
it checked (:func:`unchanged`).
"""

from __future__ import annotations

import contextlib
import logging
import os
import sqlite3
import stat
from pathlib import Path

from acg_core.errors import StoreError
from acg_core.files import folder

__all__ = ["connect_read_only", "new_store_file", "not_a_store_file", "store_file", "unchanged"]

log = logging.getLogger("acg")


def not_a_store_file(path: Path, what: str) -> StoreError:
    return StoreError(
        f"{path}: {what} where acg keeps its store; refused, nothing was changed (accepted: "
        "the regular file run.sqlite acg plan, acg baseline or acg study wrote; use another "
        "--out)"
    )


def store_file(path: Path) -> os.stat_result | None:
    """``run.sqlite``'s status (``None``: absent), after checking that it and SQLite's
    companion files (``-journal``, ``-wal``, ``-shm``) are regular files, not links: SQLite
    follows a link, so a linked store or journal would read or write a file elsewhere.

    :raises StoreError: for a link or anything but a regular file.
    """
    for companion in ("-journal", "-wal", "-shm"):
        other = path.with_name(path.name + companion)
        with contextlib.suppress(FileNotFoundError):
            st = other.lstat()
            if not stat.S_ISREG(st.st_mode):
                raise not_a_store_file(other, "a symbolic link or special file")
    try:
        st = path.lstat()
    except FileNotFoundError:
        return None
    if stat.S_ISLNK(st.st_mode):
        raise not_a_store_file(path, "a symbolic link")
    if not stat.S_ISREG(st.st_mode):
        what = "a directory" if stat.S_ISDIR(st.st_mode) else "a special file"
        raise not_a_store_file(path, what)
    return st


def new_store_file(path: Path) -> os.stat_result:
    """Create an empty ``run.sqlite`` (an empty SQLite database) without following a link,
    so SQLite opens the file acg made."""
    with folder(path.parent, create=False) as fd:
        try:
            flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
            new = os.open(path.name, flags, 0o666, dir_fd=fd)
        except FileExistsError:
            raise not_a_store_file(path, "a file that appeared while acg opened it") from None
        try:
            return os.fstat(new)
        finally:
            os.close(new)


def unchanged(path: Path, found: os.stat_result) -> None:
    """Refuse a store whose name was changed to another file (or a link) while SQLite opened
    it."""
    try:
        now = path.lstat()
    except FileNotFoundError:
        raise not_a_store_file(path, "a file removed while acg opened it") from None
    if (now.st_dev, now.st_ino) != (found.st_dev, found.st_ino) or not stat.S_ISREG(now.st_mode):
        raise not_a_store_file(path, "a file replaced while acg opened it")


def connect_read_only(path: Path) -> sqlite3.Connection:
    """A read-only connection. A *hot journal* (``run.sqlite-journal`` left by a process killed
    inside a transaction) is rolled back first, as SQLite does on any writable open: the store
    then holds exactly what was committed. Where the store cannot be written (a read-only
    copy), that is one line naming the fix."""
    uri = f"{path.resolve().as_uri()}?mode=ro"
    db = sqlite3.connect(uri, uri=True)
    try:
        db.execute("SELECT count(*) FROM sqlite_master").fetchone()
        return db
    except sqlite3.DatabaseError as exc:
        db.close()
        if getattr(exc, "sqlite_errorname", "") != "SQLITE_READONLY_ROLLBACK":
            return sqlite3.connect(uri, uri=True)  # schema.check names what is wrong
    try:
        writable = sqlite3.connect(path)
        try:
            writable.execute("SELECT count(*) FROM sqlite_master").fetchone()
        finally:
            writable.close()
    except sqlite3.DatabaseError as exc:
        raise StoreError(
            f"{path}: holds an unfinished transaction of an interrupted run "
            f"({path.name}-journal) that cannot be rolled back here ({exc}); nothing was "
            "changed: make the directory writable and run acg report again, or continue the "
            "run with --resume"
        ) from None
    log.warning("%s: rolled back the unfinished transaction of an interrupted run", path)
    return sqlite3.connect(uri, uri=True)
