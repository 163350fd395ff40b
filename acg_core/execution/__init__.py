"""Running attempts: the job (`job`), the executors (`executor`: serial and the process pool,
and the one factory that chooses by `run.executor`), zero-shot screening (`screening`), the
batch seam (`batching`); the Ray executor above them (`ray/`, imported only when chosen).
"""

from __future__ import annotations

from acg_core.execution.batching import batchable, batches_of, run_batch
from acg_core.execution.executor import (
    AttemptJob,
    Executor,
    ProcessExecutor,
    SerialExecutor,
    executor_for,
    make_executor,
)
from acg_core.execution.job import Job
from acg_core.execution.screening import ScreeningJob, run_screening

__all__ = [
    "AttemptJob",
    "Executor",
    "Job",
    "ProcessExecutor",
    "ScreeningJob",
    "SerialExecutor",
    "batchable",
    "batches_of",
    "executor_for",
    "make_executor",
    "run_batch",
    "run_screening",
]
