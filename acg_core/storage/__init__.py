"""What a run leaves on disk: the run and study directories (`directory`), the SQLite
store (`store`) and its format (`schema`), the one-process lock (`lock`).
"""

from __future__ import annotations

from acg_core.storage.directory import (
    LOGS,
    POLICIES,
    STORE_FILE,
    STUDY_FILE,
    RunDirectory,
    StudyDirectory,
    directory_kind,
    study_fingerprint,
    write_json,
)
from acg_core.storage.lock import (
    LOCK_FILE,
    RunLock,
    holder,
)
from acg_core.storage.store import (
    RunStore,
    attempt_key,
)

__all__ = [
    "LOCK_FILE",
    "LOGS",
    "POLICIES",
    "STORE_FILE",
    "STUDY_FILE",
    "RunDirectory",
    "RunLock",
    "RunStore",
    "StudyDirectory",
    "attempt_key",
    "directory_kind",
    "holder",
    "study_fingerprint",
    "write_json",
]
