"""The files an attempt leaves in its run directory, and how they are trusted.

A run directory may come from someone else (``docs/security.md``). The store therefore keeps
each policy file's path *relative to the run directory* and its SHA-256; before a policy is
handed to a learner as a prior its path is resolved inside the directory (absolute paths,
``..`` and symbolic links that leave it are refused) and its digest compared with the recorded
one. :class:`FileDigest` is that record; :func:`relative_inside` and :func:`resolve_inside` are
the only path rules.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from acg_core.errors import StoreError

__all__ = ["FileDigest", "digest", "relative_inside", "resolve_inside", "sha256_of"]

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
