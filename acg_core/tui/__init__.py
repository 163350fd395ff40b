"""Terminal output: the live views (rich) and the plain event logs.

``run_view`` is ``acg plan``/``acg baseline``'s screen, ``study_view`` is ``acg study``'s. Each view
folds events into a state object and draws it with a pure ``render`` function.
"""

from __future__ import annotations

from acg_core.tui.run_view import (
    LiveState,
    LiveView,
    PlainLog,
    format_seconds,
    format_steps,
    render,
)
from acg_core.tui.study_view import StudyLog, StudyState, StudyView, render_study

__all__ = [
    "LiveState",
    "LiveView",
    "PlainLog",
    "StudyLog",
    "StudyState",
    "StudyView",
    "format_seconds",
    "format_steps",
    "render",
    "render_study",
]
