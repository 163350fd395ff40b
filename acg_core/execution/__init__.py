"""Running attempts.

* ``job``: what an executor runs (:class:`Job`, :class:`AttemptJob`);
* ``api``: the base every executor builds on (the :class:`Executor` ABC, an attempt's context,
  deadline and the functions that turn a learner's run into an attempt);
* ``local``: the executors of this machine (serial, and the process pool of ``pool``);
* ``batching``: the batch seam, for learners that offer ``learn_batch``;
* ``factory``: the one place that chooses by ``run.executor``;
* ``screening``: zero-shot screening;
* ``ray/``: the Ray executor, imported only when chosen;
* ``executor``: the old address of the executors' names, re-exported.
"""

from __future__ import annotations

from acg_core.execution.api import Executor
from acg_core.execution.batching import batchable, batches_of, run_batch
from acg_core.execution.factory import executor_for, make_executor
from acg_core.execution.job import AttemptJob, Job
from acg_core.execution.local import ProcessExecutor, SerialExecutor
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
