"""What a run leaves on disk: the run and study directories (`directory`), the SQLite
store (`store`) and its format (`schema`), an attempt's identity (`identity`), the
one-process lock (`lock`).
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
from acg_core.storage.identity import (
    AttemptIdentity,
    attempt_key,
)
from acg_core.storage.lock import (
    LOCK_FILE,
    RunLock,
    holder,
    refuse_if_held,
)
from acg_core.storage.store import (
    RunStore,
    check,
)

__all__ = [
    "LOCK_FILE",
    "LOGS",
    "POLICIES",
    "STORE_FILE",
    "STUDY_FILE",
    "AttemptIdentity",
    "RunDirectory",
    "RunLock",
    "RunStore",
    "StudyDirectory",
    "attempt_key",
    "check",
    "directory_kind",
    "holder",
    "refuse_if_held",
    "study_fingerprint",
    "write_json",
]
