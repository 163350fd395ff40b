"""The ``acg`` command line.

``acg plan``, ``acg baseline``, ``acg study``, ``acg train``, ``acg plugins list|check``,
``acg config check``, ``acg report``, ``acg render``.
Every user error exits with code 2 and one line on stderr naming file, key, value and what is
accepted; nothing already stored is lost.

Exit codes: 0 done (``plan``: target solved), 1 the run failed or is stuck, 2 bad input,
130 interrupted (Ctrl-C, SIGINT) and 143 terminated (SIGTERM, what ``kill`` and cluster
schedulers send); both stop the same orderly way, and the run resumes with ``--resume``.
"""

from __future__ import annotations

from acg_core.cli.app import app, main
from acg_core.cli.common import Terminated, user_errors

__all__ = ["Terminated", "app", "main", "user_errors"]
