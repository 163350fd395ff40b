"""The record of one zero-shot screening evaluation and its identity in the store.

What a screening is and when it runs: ``acg_core.execution.screening`` and
``docs/algorithm.md`` ("Zero-shot screening").
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

from acg_core.task import Task

__all__ = ["Screening", "screening_key"]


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
