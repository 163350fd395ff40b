"""One process per run directory: an exclusive lock held for the run's lifetime.

Two processes writing one run directory would train the same attempts twice and interleave
their events. :class:`RunLock` takes ``flock(LOCK_EX | LOCK_NB)`` on ``DIR/.acg-lock`` and
writes its pid there; a second process is refused with the holder's pid. The kernel releases
the lock when the holder exits, however it exits (``kill -9`` included), so a stale lock file
never blocks a resume. Where ``fcntl`` is missing (Windows) no lock is taken.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import IO

from acg_core.errors import StoreError

__all__ = ["LOCK_FILE", "RunLock", "holder", "refuse_if_held"]

LOCK_FILE = ".acg-lock"

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]


class RunLock:
    """The lock on one run directory (taken by :meth:`acquire`, dropped by :meth:`release`)."""

    def __init__(self, directory: Path) -> None:
        self.path = directory / LOCK_FILE
        self._file: IO[str] | None = None

    def acquire(self) -> None:
        """Take the lock.

        :raises StoreError: naming the pid of the process that holds it.
        """
        if fcntl is None or self._file is not None:  # pragma: no cover - Windows
            return
        f = self.path.open("a+")
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.seek(0)
            pid = f.read().strip() or "unknown"
            f.close()
            raise _in_use(self.path.parent, pid) from None
        f.seek(0)
        f.truncate()
        f.write(f"{os.getpid()}\n")
        f.flush()
        self._file = f

    def release(self) -> None:
        if self._file is not None:
            self._file.close()  # closing the descriptor drops the flock
            self._file = None


def _in_use(directory: Path, pid: str) -> StoreError:
    return StoreError(
        f"{directory}: in use by another acg process (pid {pid}); nothing "
        "was changed: wait for it to end, or use another --out"
    )


def refuse_if_held(directory: Path) -> None:
    """Refuse, taking nothing, a directory whose lock another process holds (the refusal
    :meth:`RunLock.acquire` gives).

    :raises StoreError: naming the holder's pid.
    """
    pid = holder(directory)
    if pid is not None:
        raise _in_use(directory, pid)


def holder(directory: Path) -> str | None:
    """The pid of the process holding ``directory``'s lock (as its lock file says), or ``None``
    when no process holds it. Takes nothing: a shared lock is tried and dropped at once."""
    path = directory / LOCK_FILE
    if fcntl is None or not path.exists():  # pragma: no cover - Windows
        return None
    try:
        with path.open() as f:
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_SH | fcntl.LOCK_NB)
            except OSError:
                return f.read().strip() or "unknown"
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)
    except OSError:
        return None
    return None
