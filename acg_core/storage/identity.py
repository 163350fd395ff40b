"""The identity of an attempt: what makes two attempts the same work.

Two attempts with the same method, iteration, task, prior task, budget and seed are the same
training run, so a finished one is reused (``--resume``) instead of trained again. Their
:attr:`AttemptIdentity.key` is the store's primary key; the job factory names the attempt's
files with it and the store records the attempt under it, so both must come from here. The key
is part of every stored run: its text and hash must never change.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

from acg_core.interfaces import Attempt
from acg_core.task import Task

__all__ = ["AttemptIdentity", "attempt_key"]


@dataclass(frozen=True)
class AttemptIdentity:
    """The fields that identify an attempt (:class:`~acg_core.interfaces.Attempt` has them
    all)."""

    method: str
    iteration: int
    task: Task
    prior: Task | None
    budget: int
    seed: int

    @classmethod
    def of(cls, attempt: Attempt) -> AttemptIdentity:
        """The identity of a finished attempt."""
        return cls(
            attempt.method,
            attempt.iteration,
            attempt.task,
            attempt.prior,
            attempt.budget,
            attempt.seed,
        )

    @property
    def key(self) -> str:
        """The attempt's key: the same key means the same work, so it can be reused."""
        prior = self.prior.key if self.prior else None
        text = json.dumps(
            [self.method, self.iteration, self.task.key, prior, self.budget, self.seed]
        )
        return hashlib.sha256(text.encode()).hexdigest()[:24]


def attempt_key(
    method: str, iteration: int, task: Task, prior: Task | None, budget: int, seed: int
) -> str:
    """:attr:`AttemptIdentity.key` of these fields (the store's older spelling)."""
    return AttemptIdentity(method, iteration, task, prior, budget, seed).key
