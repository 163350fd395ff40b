"""Deprecated path, kept for one release: `run_method` lives in `acg_core.session`."""

from __future__ import annotations

from acg_core.session.run import open_store, run_method

__all__ = ["open_store", "run_method"]
