"""The executors' old address, kept so that ``from acg_core.execution.executor import ...``
goes on working: every name here lives in another module of ``acg_core/execution/`` and is
only re-exported (nothing inside ``acg_core.execution`` imports this module).

* the base: :class:`Executor`, :data:`Skip`, :func:`run_job`, :func:`finish_attempt`,
  :func:`unfinished`, :func:`checked_outcome`, :func:`timeout_error`
  (``acg_core/execution/api.py``); :class:`AttemptJob` (``acg_core/execution/job.py``);
* the local executors: :class:`SerialExecutor`, :class:`ProcessExecutor`
  (``acg_core/execution/local.py``), their workers' :data:`GRACE_SECONDS` and :data:`RETRIES`
  (``acg_core/execution/pool.py``);
* the choice: :func:`make_executor`, :func:`executor_for` (``acg_core/execution/factory.py``).
"""

from __future__ import annotations

from acg_core.execution.api import (
    Executor,
    Skip,
    checked_outcome,
    finish_attempt,
    run_job,
    timeout_error,
    unfinished,
)
from acg_core.execution.factory import executor_for, make_executor
from acg_core.execution.job import AttemptJob
from acg_core.execution.local import ProcessExecutor, SerialExecutor
from acg_core.execution.pool import GRACE_SECONDS, RETRIES

__all__ = [
    "GRACE_SECONDS",
    "RETRIES",
    "AttemptJob",
    "Executor",
    "ProcessExecutor",
    "SerialExecutor",
    "Skip",
    "checked_outcome",
    "executor_for",
    "finish_attempt",
    "make_executor",
    "run_job",
    "timeout_error",
    "unfinished",
]
