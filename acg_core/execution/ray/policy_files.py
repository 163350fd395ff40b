"""Policies as bytes: what travels between the driver and a worker that shares no filesystem
with it (:mod:`acg_core.execution.ray.executor`).

A policy is the file a learner returned in :attr:`~acg_core.interfaces.AttemptOutcome.policy`
plus the files beside it whose names start with that file's name (a replay buffer saved as
``NAME.zip.replay.pkl``) and, coming back from an attempt, every other file beside it that the
attempt recorded (its checkpoints, ``NAME.ckpt-<t>.zip``: ``AttemptOutcome.files``).
:class:`PolicyFiles` holds them by name; it does not know the run directory's layout: the
driver reads a prior wherever it is and writes a new policy at the job's ``policy_path``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from acg_core.files import make_folder, write_file

__all__ = ["PolicyFiles"]


def _checked(name: str) -> PurePosixPath:
    """A relative path that stays inside its folder (no ``..``, not absolute)."""
    path = PurePosixPath(name)
    if path.is_absolute() or not path.parts or ".." in path.parts:
        raise ValueError(f"policy file name {name!r} would leave its folder")
    return path


@dataclass(frozen=True)
class PolicyFiles:
    """A policy file (``name``) and its companions, each ``(relative name, bytes)``."""

    name: str
    files: tuple[tuple[str, bytes], ...]

    @property
    def size(self) -> int:
        return sum(len(data) for _, data in self.files)

    @classmethod
    def read(cls, policy: str | Path, companions: Iterable[str] = ()) -> PolicyFiles:
        """The policy file at ``policy``, the files beside it whose names extend its name, and
        the files beside it named in ``companions`` (file names, no folders)."""
        path = Path(policy)
        if not path.is_file():
            raise FileNotFoundError(f"policy file {path} does not exist")
        wanted = set(companions)
        names = sorted(
            p.name
            for p in path.parent.iterdir()
            if p.is_file() and (p.name.startswith(path.name) or p.name in wanted)
        )
        return cls(path.name, tuple((n, (path.parent / n).read_bytes()) for n in names))

    def write(self, folder: Path) -> Path:
        """Write the files into ``folder`` (created); return the policy file's path. Each file
        is written atomically under its name, never through a link planted there, and a folder
        below ``folder`` that is a link is refused (:mod:`acg_core.files`)."""
        folder.mkdir(parents=True, exist_ok=True)
        for name, data in self.files:
            relative = _checked(name)
            write_file(make_folder(folder, relative.parent.as_posix()) / relative.name, data)
        return folder / _checked(self.name)
