"""What every job an executor runs names: where it belongs (method, iteration), what to run
(the attempt's spec, the learner, the task's environment) and its key in the store."""

from __future__ import annotations

from dataclasses import dataclass

from acg_core.interfaces import AttemptSpec, EnvFactory, Learner

__all__ = ["Job"]


@dataclass(frozen=True)
class Job:
    """The fields an attempt and a screening evaluation share
    (:class:`~acg_core.execution.executor.AttemptJob`,
    :class:`~acg_core.execution.screening.ScreeningJob`)."""

    method: str
    iteration: int
    spec: AttemptSpec
    learner: Learner
    make_env: EnvFactory
    key: str
