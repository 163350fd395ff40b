"""Run and study directories: the one place their layout is written down.

A **run directory** (``acg plan``, ``acg baseline``, one seed of a study)::

    run.sqlite                  the store: configuration, attempts, events, results
    curriculum.json             Algorithm 1's result (acg.curriculum/1)
    scratch.json, direct.json   the baselines' results (acg.baseline/1)
    policies/<method>/          the policy files the learners wrote
    tensorboard/<attempt>_1/    training logs, when the learner writes them (``tensorboard``)

A **study directory** (``acg study``)::

    study.json                  every seed's summary (acg.study/1)
    seed-<s>/                   one run directory per seed
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

from acg_core.errors import StoreError
from acg_core.files import (
    FileDigest,
    check_folder,
    clear_way,
    make_folder,
    relative_inside,
    resolve_inside,
    sha256_of,
    write_file,
)
from acg_core.methods import result_file
from acg_core.task import Task

__all__ = [
    "LOGS",
    "POLICIES",
    "STORE_FILE",
    "STUDY_FILE",
    "RunDirectory",
    "StudyDirectory",
    "directory_kind",
    "study_fingerprint",
    "write_json",
]

STORE_FILE = "run.sqlite"
STUDY_FILE = "study.json"
POLICIES = "policies"
LOGS = "tensorboard"
_SEED_DIR = re.compile(r"^seed-(\d+)$")


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    """Write ``data`` atomically (a reader never sees half a file), indented, finite numbers
    only: through a new file of an unpredictable name in ``path``'s folder (the directory the
    user named), never through a link planted at either name
    (:func:`~acg_core.files.write_file`)."""
    write_file(path, json.dumps(data, indent=2, allow_nan=False) + "\n", follow_folder=True)


def study_fingerprint(config: Mapping[str, Any]) -> str:
    """A hash of a normalised configuration (``Config.to_dict()``) without its seed: every seed
    of one study shares it."""
    data = dict(config)
    data["run"] = {k: v for k, v in data["run"].items() if k != "seed"}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


class RunDirectory:
    """The paths of one run directory (nothing is created by constructing it)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunDirectory({str(self.path)!r})"

    @property
    def store(self) -> Path:
        return self.path / STORE_FILE

    def exists(self) -> bool:
        return self.store.exists()

    def result_file(self, method: str) -> Path:
        return self.path / result_file(method)

    def policy_folder(self, method: str) -> Path:
        return self.path / POLICIES / method

    def policy_path(self, method: str, iteration: int, task: Task, key: str) -> Path:
        """Where an attempt's learner writes its policy: an absolute path (the folder is
        created, a link in its place refused), so that neither the worker's nor the user's
        current directory matters."""
        folder = make_folder(self.path, f"{POLICIES}/{method}")
        return folder.resolve() / f"{iteration:02d}-{task.label}-{key[:8]}"

    def clear_way(self, policy_path: str) -> None:
        """Before a pending attempt's learner writes ``policy_path`` (and the files that extend
        its name): remove whatever is already there, a link planted to make the learner write
        elsewhere or a file of a try that was never recorded
        (:func:`~acg_core.files.clear_way`).

        :raises StoreError: when the policy folder is not a real directory inside this one.
        """
        path = Path(policy_path)
        folder = make_folder(self.path, path.parent.relative_to(self.path.resolve()).as_posix())
        clear_way(folder, path.name)

    def log_dir(self, method: str, iteration: int, task: Task, seed: int) -> Path:
        """The directory an attempt's learner may write its training logs to (not created):
        one per attempt, named by method, iteration, task label and attempt seed.

        :raises StoreError: when ``tensorboard/`` or this folder is a link (the learner would
            write through it): refused, not followed.
        """
        name = f"{method}-{iteration:02d}-{task.label}-s{seed}"
        check_folder(self.path, f"{LOGS}/{name}")
        return self.path.resolve() / LOGS / name

    def relative(self, policy: str | None) -> str | None:
        """A policy path as the result files write it: relative to this directory (stored
        paths already are)."""
        if not policy:
            return None
        if not Path(policy).is_absolute():
            return policy
        try:
            return relative_inside(self.path, policy)
        except ValueError:
            return policy

    def verified(self, files: Sequence[FileDigest]) -> None:
        """Check that each recorded file is inside this directory and still has its recorded
        SHA-256.

        :raises StoreError: naming the first file that is missing, outside, or different.
        """
        for f in files:
            path = resolve_inside(self.path, f.path)
            if not path.is_file():
                raise StoreError(
                    f"{path}: recorded in the store but missing; nothing was changed "
                    "(restore the file, or start a new run with another --out)"
                )
            found = sha256_of(path)
            if found != f.sha256:
                raise StoreError(
                    f"{path}: SHA-256 {found[:16]}… differs from the {f.sha256[:16]}… the store "
                    "recorded; the file was changed or replaced, refused (accepted: the file "
                    "the run wrote)"
                )

    def file(self, relative: str) -> Path:
        """The absolute path of a stored relative path, which must stay inside this
        directory (:func:`~acg_core.files.resolve_inside`); its checksum is not checked."""
        return resolve_inside(self.path, relative).resolve()

    def prior_policy(self, policy: str | None, files: Sequence[FileDigest]) -> str | None:
        """The absolute path a learner opens for a stored (relative) policy, after
        :meth:`verified`; ``None`` when there is no policy."""
        if policy is None:
            return None
        path = self.file(policy)
        if policy not in {f.path for f in files}:
            raise StoreError(
                f"{self.path / policy}: the store records no SHA-256 for this policy file; "
                "refused (accepted: a policy file whose checksum the store holds)"
            )
        self.verified(files)
        return str(path)

    def write_result(self, method: str, data: Mapping[str, Any]) -> Path:
        path = self.result_file(method)
        write_json(path, data)
        return path


class StudyDirectory:
    """The paths of one study directory."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    @property
    def record(self) -> Path:
        return self.path / STUDY_FILE

    def seed(self, seed: int) -> RunDirectory:
        """``DIR/seed-<s>``: one run directory per seed."""
        return RunDirectory(self.path / f"seed-{seed}")

    def seeds(self) -> list[tuple[int, RunDirectory]]:
        """The seeds whose run directory holds a store, in order."""
        if not self.path.is_dir():
            return []
        found = [
            (int(m.group(1)), RunDirectory(p))
            for p in self.path.iterdir()
            if (m := _SEED_DIR.match(p.name)) and (p / STORE_FILE).exists()
        ]
        return sorted(found, key=lambda pair: pair[0])

    def exists(self) -> bool:
        return self.record.exists() or bool(self.seeds())


def directory_kind(path: str | Path) -> Literal["study", "run"] | None:
    """``study`` (a ``study.json`` or ``seed-<s>/run.sqlite`` folders), ``run`` (a
    ``run.sqlite``), or ``None``."""
    if StudyDirectory(path).exists():
        return "study"
    if RunDirectory(path).exists():
        return "run"
    return None
