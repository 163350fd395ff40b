"""Deprecated path, kept for one release: the run and study directories live in
`acg_core.storage`."""

from __future__ import annotations

from acg_core.storage.directory import RunDirectory, StudyDirectory, directory_kind

__all__ = ["RunDirectory", "StudyDirectory", "directory_kind"]
