"""What an executor runs: a :class:`Job` names where it belongs (method, iteration), what to run
(the attempt's spec, the learner, the task's environment) and its key in the store; an
:class:`AttemptJob` adds the run directory its files must stay in, and builds the events that
announce it (started, progressed), so every executor announces an attempt the same way."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from acg_core.events import AttemptProgressed, AttemptStarted
from acg_core.files import FileDigest, relative_inside, sha256_of
from acg_core.interfaces import AttemptOutcome, AttemptSpec, EnvFactory, Learner
from acg_core.outcomes import OutcomeError

__all__ = ["AttemptJob", "Job"]


@dataclass(frozen=True)
class Job:
    """The fields an attempt and a screening evaluation share
    (:class:`AttemptJob`, :class:`~acg_core.execution.screening.ScreeningJob`)."""

    method: str
    iteration: int
    spec: AttemptSpec
    learner: Learner
    make_env: EnvFactory
    key: str


@dataclass(frozen=True)
class AttemptJob(Job):
    """One attempt to run: where it belongs, what to learn, with what (:class:`Job`), and the
    run directory (absolute) its files must stay in."""

    directory: str
    learner_name: str

    def started_event(self) -> AttemptStarted:
        """The event that announces this attempt's start."""
        return AttemptStarted(
            self.method,
            self.iteration,
            self.spec.task,
            self.spec.prior_task,
            self.spec.budget,
            self.spec.seed,
        )

    def progressed(self, timesteps: int, mean_return: float | None = None) -> AttemptProgressed:
        """The event that reports this attempt's progress: ``timesteps`` trained so far (of its
        budget) and, when the learner evaluated, the ``mean_return`` it measured."""
        spec = self.spec
        return AttemptProgressed(
            self.method, self.iteration, spec.task, int(timesteps), spec.budget, mean_return
        )

    def relative(self, path: str) -> str:
        """A path the learner wrote or read, relative to the run directory.

        :raises OutcomeError: when it lies outside the run directory.
        """
        try:
            return relative_inside(Path(self.directory), path)
        except ValueError as exc:
            raise OutcomeError(f"learner '{self.learner_name}': {exc}") from None

    def digests(self, outcome: AttemptOutcome) -> tuple[FileDigest, ...]:
        """The SHA-256 of the outcome's policy and other files, paths made relative."""
        paths = [outcome.policy] if outcome.policy else []
        return tuple(
            FileDigest(self.relative(p), sha256_of(Path(p))) for p in [*paths, *outcome.files]
        )
