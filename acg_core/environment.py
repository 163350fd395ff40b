"""Deprecated path, kept for one release: the environment record lives in `acg_core.results`."""

from __future__ import annotations

from acg_core.results.environment import Environment, capture, differences

__all__ = ["Environment", "capture", "differences"]
