"""The files an attempt leaves in its run directory, and how they are trusted.

A run directory may come from someone else (``docs/security.md``). The store therefore keeps
each policy file's path *relative to the run directory* and its SHA-256; before a policy is
handed to a learner as a prior its path is resolved inside the directory (absolute paths,
``..`` and symbolic links that leave it are refused) and its digest compared with the recorded
one. :class:`FileDigest` is that record; :func:`relative_inside` and :func:`resolve_inside` are
the only path rules for reading.

Writing: :func:`make_folder`, :func:`write_file`, :func:`replacing`, :func:`write_at`,
:func:`open_new` and :func:`clear_way` are the only way acg writes inside a directory that may
come from someone else (see the comment above them, and ``docs/security.md``).
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import io
import os
import secrets
import stat
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import IO

from acg_core.errors import StoreError

__all__ = [
    "FileDigest",
    "check_folder",
    "clear_way",
    "digest",
    "folder",
    "make_folder",
    "open_folder",
    "open_new",
    "relative_inside",
    "replacing",
    "resolve_inside",
    "sha256_of",
    "write_at",
    "write_file",
]

_CHUNK = 1 << 20


@dataclass(frozen=True)
class FileDigest:
    """A file of an attempt: its path relative to the run directory (POSIX form) and the
    SHA-256 of its bytes (hex)."""

    path: str
    sha256: str

    def to_json(self) -> list[str]:
        return [self.path, self.sha256]

    @classmethod
    def from_json(cls, data: object) -> FileDigest:
        if not (
            isinstance(data, list) and len(data) == 2 and all(isinstance(x, str) for x in data)
        ):
            raise ValueError(f"a file digest is [path, sha256], not {data!r}")
        return cls(data[0], data[1])


def sha256_of(path: Path) -> str:
    """The SHA-256 (hex) of a file's bytes."""
    h = hashlib.sha256()
    with path.open("rb") as f:
        while chunk := f.read(_CHUNK):
            h.update(chunk)
    return h.hexdigest()


def relative_inside(directory: Path, path: str | Path) -> str:
    """``path`` (absolute, or relative to the current directory) as a POSIX path relative to
    ``directory``.

    :raises ValueError: when it does not lie inside ``directory``.
    """
    resolved, root = Path(path).resolve(), directory.resolve()
    try:
        return resolved.relative_to(root).as_posix()
    except ValueError:
        raise ValueError(f"{path} is not inside the run directory {directory}") from None


def resolve_inside(directory: Path, relative: str) -> Path:
    """The file a stored relative path names, checked to stay inside ``directory``.

    :raises StoreError: for an absolute path, a ``..`` component, or a path (a symbolic link)
        that resolves outside the directory.
    """
    pure = PurePosixPath(relative)
    if not relative or pure.is_absolute() or Path(relative).is_absolute() or ".." in pure.parts:
        raise StoreError(
            f"{directory}: the store names the file {relative!r}, which is not a path inside "
            "the run directory; refused (accepted: a relative path without '..')"
        )
    path = directory / pure
    try:
        path.resolve().relative_to(directory.resolve())
    except ValueError:
        raise StoreError(
            f"{path}: resolves outside the run directory {directory}; refused "
            "(accepted: files inside the run directory)"
        ) from None
    return path


def digest(directory: Path, relative: str) -> FileDigest:
    """The :class:`FileDigest` of a file inside ``directory``."""
    return FileDigest(relative, sha256_of(resolve_inside(directory, relative)))


# -- writing inside a directory that may come from someone else ----------------------------
#
# Reads are guarded by :func:`resolve_inside`; writes by the functions below. A directory acg
# writes into (a run, study, train, report or render directory) may hold links planted to make
# acg overwrite files elsewhere. The rules:
#
# * the directory the user named (``--out``, the run directory) is opened as typed: a link
#   *there* is the user's own choice;
# * every folder below it that acg makes (``policies/<method>``, ``seed-<s>``, ``report``,
#   ``render``) is opened component by component with ``O_NOFOLLOW`` through directory
#   descriptors: a link (or a file) in its place is refused, never followed;
# * every file is written through the folder's descriptor: a new file under an unpredictable
#   name opened ``O_CREAT | O_EXCL | O_NOFOLLOW``, then ``os.replace``d onto its name, which
#   replaces a planted link rather than writing through it.

_DIR_FLAGS = os.O_RDONLY | os.O_DIRECTORY | getattr(os, "O_CLOEXEC", 0)
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NEW_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | getattr(os, "O_CLOEXEC", 0)


def _not_a_folder(path: Path, root: Path) -> StoreError:
    return StoreError(
        f"{path}: a symbolic link or a file where acg keeps a folder; refused, nothing was "
        f"written through it (accepted: a real directory inside {root}; remove {path.name})"
    )


def _plain_name(name: str) -> str:
    if not name or "/" in name or name in (".", ".."):
        raise ValueError(f"{name!r} is not a file name inside a folder")
    return name


def _parts(relative: str | PurePosixPath) -> tuple[str, ...]:
    pure = PurePosixPath(relative)
    if pure.is_absolute() or ".." in pure.parts:
        raise ValueError(f"{relative!r} is not a path inside a folder")
    return tuple(p for p in pure.parts if p != ".")


def open_folder(root: Path, relative: str | PurePosixPath = "", *, create: bool = True) -> int:
    """A descriptor of ``root/relative`` (the caller closes it): ``root`` opened as typed
    (made, with its parents, when missing and ``create``), each component of ``relative``
    opened without following a link (made when missing and ``create``).

    :raises StoreError: for a component that is a symbolic link or not a directory.
    :raises OSError: when a folder cannot be made or opened (not writable, missing).
    """
    parts = _parts(relative)
    if create:
        root.mkdir(parents=True, exist_ok=True)
    fd = os.open(root, _DIR_FLAGS)
    here = root
    try:
        for part in parts:
            here = here / part
            if create:
                with contextlib.suppress(FileExistsError):
                    os.mkdir(part, 0o777, dir_fd=fd)
            try:
                child = os.open(part, _DIR_FLAGS | _NOFOLLOW, dir_fd=fd)
            except OSError as exc:
                if exc.errno in (errno.ELOOP, errno.ENOTDIR, errno.EMLINK):
                    raise _not_a_folder(here, root) from None
                raise
            os.close(fd)
            fd = child
    except BaseException:
        os.close(fd)
        raise
    return fd


@contextlib.contextmanager
def folder(root: Path, relative: str | PurePosixPath = "", *, create: bool = True) -> Iterator[int]:
    """:func:`open_folder` for a ``with`` block (the descriptor is closed after it)."""
    fd = open_folder(root, relative, create=create)
    try:
        yield fd
    finally:
        os.close(fd)


def make_folder(root: Path, relative: str | PurePosixPath = "") -> Path:
    """Make ``root/relative`` (:func:`open_folder`'s rules) and return its path."""
    with folder(root, relative):
        pass
    return root.joinpath(*_parts(relative))


def check_folder(root: Path, relative: str | PurePosixPath) -> None:
    """Refuse, creating nothing, a component of ``root/relative`` that exists and is a link or
    not a directory (what :func:`make_folder` would refuse); a missing one passes, and so does
    a ``root`` that is not a directory (what writes there will say)."""
    if not root.is_dir():
        return
    with contextlib.suppress(FileNotFoundError):
        os.close(open_folder(root, relative, create=False))


def _folder_of(path: Path) -> int:
    """The descriptor of the folder ``path`` names, its last component not followed (its
    parents are the user's path, or were made by :func:`make_folder`)."""
    return open_folder(path.parent, path.name, create=False) if path.name else open_folder(path)


def write_at(dir_fd: int, name: str, data: bytes | str) -> None:
    """Write ``data`` atomically to ``name`` in the folder ``dir_fd``: a new file under an
    unpredictable name (never following a link), then renamed onto ``name``."""
    _plain_name(name)
    payload = data.encode() if isinstance(data, str) else data
    tmp = f".{name}.{secrets.token_hex(8)}.tmp"
    fd = os.open(tmp, _NEW_FLAGS, 0o666, dir_fd=dir_fd)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(payload)
        os.replace(tmp, name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp, dir_fd=dir_fd)
        raise


def write_file(path: Path, data: bytes | str, *, follow_folder: bool = False) -> Path:
    """Write ``data`` atomically to ``path`` (:func:`write_at`). Its folder is opened without
    following a link in its last component, unless ``follow_folder`` (the folder is the one
    the user named, e.g. a run directory's ``--out``).

    :raises StoreError: when the folder is a symbolic link.
    """
    fd = os.open(path.parent, _DIR_FLAGS) if follow_folder else _folder_of(path.parent)
    try:
        write_at(fd, path.name, data)
    finally:
        os.close(fd)
    return path


@contextlib.contextmanager
def replacing(path: Path, *, newline: str | None = None) -> Iterator[IO[str]]:
    """A text file to write that replaces ``path`` atomically when the block ends
    (:func:`write_file`'s rules; nothing is replaced when the block raises)."""
    buffer = io.StringIO(newline=newline)
    yield buffer
    write_file(path, buffer.getvalue())


def open_new(dir_fd: int, prefix: str) -> tuple[int, str]:
    """A new, empty file in the folder ``dir_fd`` whose name starts with ``prefix`` and ends
    unpredictably, opened for writing without following a link: ``(descriptor, name)``."""
    name = f"{_plain_name(prefix)}{secrets.token_hex(8)}"
    return os.open(name, _NEW_FLAGS, 0o666, dir_fd=dir_fd), name


def clear_way(folder_path: Path, prefix: str) -> None:
    """Make room for the files a plugin will write as ``folder_path/prefix*`` (a pending
    attempt's policy, which the learner writes itself): a link or a file already named so
    (planted, or left by a try that was killed and never recorded) is removed, never
    followed; ``folder_path``'s last component must be a real directory.

    :raises StoreError: for a link where the folder should be, or a directory named so.
    """
    with contextlib.ExitStack() as stack:
        fd = _folder_of(folder_path)
        stack.callback(os.close, fd)
        for name in os.listdir(fd):
            if not name.startswith(prefix):
                continue
            st = os.stat(name, dir_fd=fd, follow_symlinks=False)
            if stat.S_ISDIR(st.st_mode):
                raise StoreError(
                    f"{folder_path / name}: a directory where a pending attempt's policy file "
                    "goes; refused (accepted: nothing there, the learner writes it; remove it)"
                )
            os.unlink(name, dir_fd=fd)
