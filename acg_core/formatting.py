"""Numbers as the live views, the logs, the CLI summaries and the report print them."""

from __future__ import annotations

__all__ = ["count", "format_seconds", "format_steps"]


def format_steps(n: float | None) -> str:
    """``950``, ``12.3k``, ``1.20M``; ``-`` for ``None``."""
    if n is None:
        return "-"
    n = float(n)
    if n < 1000:
        return f"{n:.0f}"
    if n < 1_000_000:
        return f"{n / 1000:.1f}k"
    return f"{n / 1e6:.2f}M"


def format_seconds(s: float) -> str:
    """``0:07``, ``12:34``, ``1:02:03``."""
    s = max(0, round(s))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


#: plurals that are not the singular + "s"
_PLURALS = {"curriculum": "curricula"}


def count(n: int, singular: str, plural: str | None = None) -> str:
    """``1 candidate``, ``2 candidates``, ``0 attempts``: ``n`` and the noun in the form it
    takes (``plural`` when it is not ``singular + "s"`` nor in the table: ``count(2,
    "curriculum")`` is ``2 curricula``)."""
    if n == 1:
        return f"{n} {singular}"
    return f"{n} {plural or _PLURALS.get(singular, singular + 's')}"
