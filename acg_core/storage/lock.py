"""One process per run directory: an exclusive lock held for the run's lifetime.

Two processes writing one run directory would train the same attempts twice and interleave
their events. :class:`RunLock` takes ``flock(LOCK_EX | LOCK_NB)`` on ``DIR/.acg-lock`` and
writes its pid there; a second process is refused with the holder's pid. The kernel releases
the lock when the holder exits, however it exits (``kill -9`` included), so a stale lock file
never blocks a resume. Where ``fcntl`` is missing (Windows) no lock is taken.

The lock file is opened through the directory's descriptor with ``O_NOFOLLOW``: a symbolic
link, a directory or a FIFO in its place is refused, never followed or waited on. It is removed
when the run ends, while the lock is still held; a process that took the lock checks afterwards
that the name still denotes the file it locked (a holder may have removed it in between) and
tries again otherwise, so two processes never hold "the" lock on two different files.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
from pathlib import Path

from acg_core.errors import StoreError

__all__ = ["LOCK_FILE", "RunLock", "holder", "refuse_if_held"]

LOCK_FILE = ".acg-lock"

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

_FLAGS = getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
_TRIES = 20


def _not_a_lock(path: Path, what: str) -> StoreError:
    return StoreError(
        f"{path}: {what} where acg keeps its lock file; refused, nothing was changed "
        f"(accepted: a regular file or none; remove {path.name})"
    )


def _open(directory: Path, dir_fd: int, flags: int) -> int:
    """The lock file's descriptor (never through a link; a regular file only)."""
    path = directory / LOCK_FILE
    try:
        fd = os.open(LOCK_FILE, flags | _FLAGS, 0o666, dir_fd=dir_fd)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise _not_a_lock(path, "a symbolic link") from None
        if exc.errno == errno.EISDIR:
            raise _not_a_lock(path, "a directory") from None
        raise
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise _not_a_lock(path, "a directory" if stat.S_ISDIR(mode) else "a special file")
    return fd


def _same_file(fd: int, dir_fd: int) -> bool:
    """Whether ``.acg-lock`` still names the file open as ``fd``."""
    try:
        now = os.stat(LOCK_FILE, dir_fd=dir_fd, follow_symlinks=False)
    except FileNotFoundError:
        return False
    mine = os.fstat(fd)
    return (now.st_dev, now.st_ino) == (mine.st_dev, mine.st_ino)


def _read_pid(fd: int) -> str:
    os.lseek(fd, 0, os.SEEK_SET)
    return os.read(fd, 64).decode(errors="replace").strip() or "unknown"


class RunLock:
    """The lock on one run directory (taken by :meth:`acquire`, dropped by :meth:`release`)."""

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        self.path = directory / LOCK_FILE
        self._fd: int | None = None
        self._dir_fd: int | None = None

    def acquire(self) -> None:
        """Take the lock.

        :raises StoreError: naming the pid of the process that holds it, or the lock path when
            it is a link, a directory or a special file.
        """
        if fcntl is None or self._fd is not None:  # pragma: no cover - Windows
            return
        dir_fd = os.open(self.directory, os.O_RDONLY | os.O_DIRECTORY)
        try:
            fd = self._locked(dir_fd)
        except BaseException:
            os.close(dir_fd)
            raise
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd, self._dir_fd = fd, dir_fd

    def _locked(self, dir_fd: int) -> int:
        for _ in range(_TRIES):
            fd = _open(self.directory, dir_fd, os.O_RDWR | os.O_CREAT)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                pid = _read_pid(fd)
                os.close(fd)
                raise _in_use(self.directory, pid) from None
            if _same_file(fd, dir_fd):
                return fd
            os.close(fd)  # its holder removed it as we locked it: lock the new one
        raise _in_use(self.directory, "unknown")  # pragma: no cover - a livelock

    def release(self) -> None:
        """Remove the lock file, then drop the lock (in that order: a process waiting for it
        finds the name gone, or naming a new file, and locks that)."""
        fd, dir_fd = self._fd, self._dir_fd
        self._fd = self._dir_fd = None
        if fd is None or dir_fd is None:
            return
        try:
            if _same_file(fd, dir_fd):
                with contextlib.suppress(OSError):
                    os.unlink(LOCK_FILE, dir_fd=dir_fd)
        finally:
            os.close(fd)  # closing the descriptor drops the flock
            os.close(dir_fd)


def _in_use(directory: Path, pid: str) -> StoreError:
    return StoreError(
        f"{directory}: in use by another acg process (pid {pid}); nothing "
        "was changed: wait for it to end, or use another --out"
    )


def refuse_if_held(directory: Path) -> None:
    """Refuse, taking nothing, a directory whose lock another process holds (the refusal
    :meth:`RunLock.acquire` gives), or whose lock file is a link or not a regular file.

    :raises StoreError: naming the holder's pid, or the lock file.
    """
    pid = holder(directory, strict=True)
    if pid is not None:
        raise _in_use(directory, pid)


def holder(directory: Path, *, strict: bool = False) -> str | None:
    """The pid of the process holding ``directory``'s lock (as its lock file says), or ``None``
    when no process holds it. Takes nothing: a shared lock is tried and dropped at once. A
    lock file that is a link or not a regular file is held by nobody (``strict``: refused).

    :raises StoreError: with ``strict``, for a lock file that is a link or not a regular file.
    """
    if fcntl is None:  # pragma: no cover - Windows
        return None
    try:
        dir_fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return None
    try:
        fd = _open(directory, dir_fd, os.O_RDONLY)
    except StoreError:
        if strict:
            raise
        return None
    except OSError:
        return None
    finally:
        os.close(dir_fd)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return _read_pid(fd)
    finally:
        os.close(fd)
    return None
