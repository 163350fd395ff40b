"""Zero-shot screening: the prior's return on every candidate before an iteration trains.

At the start of an iteration (``[search] screen = true``) the engine asks the learner to
evaluate the prior on every remaining candidate with the attempt's own spec (same seed), through
the executor. The result is shown (live view, plain log, report) and recorded (store,
``curriculum.json``); it never changes what Algorithm 1 does: a task the prior already solves is
still solved by its attempt, at timestep 0 (``docs/algorithm.md``, "Zero-shot screening").

This module holds the job and the one function that runs a job (the record is
``acg_core.results.screening``); the engine builds
the jobs and the executors run them (serially, or in their worker processes).
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass

from acg_core.execution.job import Job
from acg_core.interfaces import Evaluation
from acg_core.results.screening import Screening

__all__ = ["ScreeningJob", "run_screening"]


@dataclass(frozen=True)
class ScreeningJob(Job):
    """One evaluation to run: the attempt's spec, the learner and the task's environment."""

    def failed(self, error: str) -> Screening:
        s = self.spec
        return Screening(
            self.method,
            self.iteration,
            s.task,
            s.prior_task,
            s.seed,
            math.nan,
            0,
            s.threshold,
            error=error,
        )


def run_screening(job: ScreeningJob) -> Screening:
    """Run one screening evaluation; a learner that raises or returns something that is not a
    valid :class:`Evaluation` gives a screening with ``error`` set (the run goes on)."""
    started = time.perf_counter()
    try:
        out = job.learner.evaluate(job.spec, job.make_env)
        if not isinstance(out, Evaluation):
            raise TypeError(f"evaluate() returned {type(out).__name__}, not Evaluation")
        if not math.isfinite(out.mean_return) or out.eval_timesteps < 0:
            raise ValueError(
                f"evaluate() returned mean_return={out.mean_return}, "
                f"eval_timesteps={out.eval_timesteps}"
            )
    except KeyboardInterrupt:
        raise
    except BaseException:  # SystemExit too: a plugin never ends acg
        return job.failed(traceback.format_exc(limit=-4).strip().splitlines()[-1])
    s = job.spec
    return Screening(
        method=job.method,
        iteration=job.iteration,
        task=s.task,
        prior=s.prior_task,
        seed=s.seed,
        mean_return=float(out.mean_return),
        eval_timesteps=int(out.eval_timesteps),
        threshold=s.threshold,
        wall_seconds=time.perf_counter() - started,
    )
