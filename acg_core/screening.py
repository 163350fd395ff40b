"""Zero-shot screening: the prior's return on every candidate before an iteration trains.

At the start of an iteration (``[search] screen = true``) the engine asks the learner to
evaluate the prior on every remaining candidate with the attempt's own spec (same seed), through
the executor. The result is shown (live view, plain log, report) and recorded (store,
``curriculum.json``); it never changes what Algorithm 1 does: a task the prior already solves is
still solved by its attempt, at timestep 0 (``docs/algorithm.md``, "Zero-shot screening").

This module holds the job, the record and the one function that runs a job; the engine builds
the jobs and the executors run them (serially, or in their worker processes).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import traceback
from dataclasses import dataclass

from .interfaces import Evaluation
from .job import Job
from .task import Task

__all__ = ["Screening", "ScreeningJob", "run_screening", "screening_key"]


def screening_key(iteration: int, task: Task, prior: Task | None, seed: int) -> str:
    """The identity of a screening evaluation: the same key means the same evaluation (the
    prior's policy file is fixed by the run directory, the iteration and the prior task)."""
    text = json.dumps(["screen", iteration, task.key, prior.key if prior else None, seed])
    return hashlib.sha256(text.encode()).hexdigest()[:24]


@dataclass(frozen=True)
class Screening:
    """The prior's zero-shot return on one candidate of one iteration.

    ``reaches_threshold``: the return is at or above the run's threshold (the attempt on the
    task will report it solved at timestep 0 when its learner evaluates the prior first).
    ``error``: the learner raised; such a screening is shown as missing and not stored.
    """

    method: str
    iteration: int
    task: Task
    prior: Task | None
    seed: int
    mean_return: float
    eval_timesteps: int
    threshold: float
    wall_seconds: float = 0.0
    error: str | None = None

    @property
    def label(self) -> str:
        return self.task.label

    @property
    def reaches_threshold(self) -> bool:
        return self.error is None and self.mean_return >= self.threshold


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
    except Exception:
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
