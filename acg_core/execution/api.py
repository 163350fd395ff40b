"""The executor's contract and what every executor shares to run an attempt.

An executor receives the attempts of one iteration as :class:`AttemptJob`s, in the engine's
order (the target first), runs them, and returns their :class:`~acg_core.interfaces.Attempt`s
in the same order. When ``stop_when`` is true of a finished attempt (the target was solved),
the jobs not yet started are skipped and the running ones are told to stop
(``context.cancelled()``); those come back with ``cancelled=True``.

This module is the base: the :class:`Executor` ABC, the ``skip``/``stop_when`` types, the
attempt's context in this process (:class:`LocalContext`), its deadline (:class:`Deadline`,
``run.attempt_timeout``) and the functions that turn a learner's run into an
:class:`~acg_core.interfaces.Attempt` (:func:`run_job`, :func:`finish_attempt`,
:func:`unfinished`). It imports no executor: the local ones are in
``acg_core/execution/local.py``, the Ray one in ``acg_core/execution/ray/``, the choice between
them in ``acg_core/execution/factory.py``.

Results do not depend on the executor: seeds come from the job, not from the worker.
"""

from __future__ import annotations

import errno
import sqlite3
import time
import traceback
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

from acg_core.events import Event, TaskScreened
from acg_core.execution.job import AttemptJob
from acg_core.execution.screening import ScreeningJob, run_screening
from acg_core.files import FileDigest
from acg_core.interfaces import Attempt, AttemptOutcome, curve_from
from acg_core.outcomes import OutcomeError, check_outcome
from acg_core.results.screening import Screening

__all__ = [
    "PROGRESS_INTERVAL",
    "Deadline",
    "Executor",
    "LocalContext",
    "Skip",
    "StopWhen",
    "checked_outcome",
    "disk_full",
    "finish_attempt",
    "run_job",
    "timeout_error",
    "unfinished",
]

#: seconds between two progress reports of an attempt without a new evaluation (and between a
#: worker's looks at its stop flag, and the pools' waits): reports in between are dropped
PROGRESS_INTERVAL = 0.1

#: ``skip(job, finished)``: whether to drop (or stop) ``job``, given the attempts finished so far.
Skip = Callable[[AttemptJob, Sequence[Attempt]], bool]
#: ``stop_when(attempt)`` after an attempt finished: whether every other job stops
StopWhen = Callable[[Attempt], bool] | None


#: what a full disk looks like: no space, the quota spent, the file size limit (``ulimit -f``)
FULL_ERRNOS = {errno.ENOSPC: "no space left on device", errno.EFBIG: "file too large"}
if hasattr(errno, "EDQUOT"):  # pragma: no branch - every POSIX system has it
    FULL_ERRNOS[errno.EDQUOT] = "no space left on device (disk quota exceeded)"


def disk_full(exc: BaseException) -> BaseException | None:
    """The exception in ``exc``'s chain that says the disk is full (an :class:`OSError` of
    :data:`FULL_ERRNOS`; SQLite's ``SQLITE_FULL``, or an ``SQLITE_IOERR``, which is what
    SQLite makes of a write over the file size limit), or ``None``. A full disk is no plugin's
    fault: it ends the command (one line, exit 2), it is not an attempt's error."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        if isinstance(current, OSError) and current.errno in FULL_ERRNOS:
            return current
        name = getattr(current, "sqlite_errorname", None) or ""
        if isinstance(current, sqlite3.Error) and (
            name == "SQLITE_FULL" or name.startswith("SQLITE_IOERR")
        ):
            return current
        current = current.__cause__ or current.__context__
    return None


def checked_outcome(
    job: AttemptJob, outcome: AttemptOutcome
) -> tuple[AttemptOutcome, tuple[FileDigest, ...]]:
    """``outcome`` checked against ``job``'s spec, and its files' digests.

    :raises OutcomeError: naming the learner, the field and the value.
    """
    checked = check_outcome(outcome, job.spec, job.learner_name)
    return checked, job.digests(checked)


class Deadline:
    """Wraps an attempt's context: ``cancelled()`` also becomes true ``timeout`` seconds after
    the attempt started (``run.attempt_timeout``), and :attr:`expired` says it did."""

    def __init__(self, context: Any, timeout: float) -> None:
        self.context, self.timeout = context, timeout
        self.deadline = time.monotonic() + timeout

    @property
    def expired(self) -> bool:
        return time.monotonic() >= self.deadline

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        self.context.report(timesteps, mean_return)

    def cancelled(self) -> bool:
        return self.expired or bool(self.context.cancelled())


def timeout_error(timeout: float) -> str:
    """The error of an attempt stopped by ``run.attempt_timeout``."""
    return f"TimeoutError: the attempt exceeded run.attempt_timeout = {timeout:g} s and was stopped"


def run_job(job: AttemptJob, context: Any, timeout: float | None = None) -> Attempt:
    """Run one attempt and turn whatever happens into an :class:`Attempt`.

    A learner that raises (``SystemExit`` and any other exception but
    :class:`KeyboardInterrupt`), or breaks its contract (:func:`~acg_core.outcomes.check_outcome`:
    a field of the wrong type, more timesteps than the budget, a non-finite curve, a file
    outside the run directory), gives an attempt with ``error`` set; the engine then fails the
    run, naming it. So does an attempt still running ``timeout`` seconds after it started (told
    to stop through ``context.cancelled()``). A full disk (:func:`disk_full`) is raised, not
    recorded: it ends the command.
    """
    started = time.perf_counter()
    if timeout is not None:
        context = Deadline(context, timeout)
    result: tuple[AttemptOutcome, tuple[FileDigest, ...]] | str
    try:
        result = checked_outcome(job, job.learner.learn(job.spec, job.make_env, context))
    except OutcomeError as exc:
        result = str(exc)
    except KeyboardInterrupt:  # the user's Ctrl-C (or SIGTERM): the run stops, in order
        raise
    except BaseException as exc:  # SystemExit too: a plugin never ends acg, it fails its attempt
        if disk_full(exc):  # but a full disk ends the command
            raise
        result = traceback.format_exc(limit=-8)
    return finish_attempt(job, context, result, started)


def finish_attempt(
    job: AttemptJob,
    context: Any,
    result: tuple[AttemptOutcome, tuple[FileDigest, ...]] | str,
    started: float,
) -> Attempt:
    """The :class:`Attempt` of ``job`` from its checked outcome and files, or its error (a
    string), ``started`` being the attempt's :func:`time.perf_counter` at its start."""
    spec = job.spec
    error: str | None = None
    if isinstance(result, str):
        error, (outcome, files) = result, (_NOTHING, _NO_FILES)
    else:
        outcome, files = result
    if error is None and isinstance(context, Deadline) and context.expired:
        error, outcome, files = timeout_error(context.timeout), _NOTHING, _NO_FILES
    cancelled = bool(context.cancelled()) if error is None else False
    return Attempt(
        method=job.method,
        iteration=job.iteration,
        task=spec.task,
        prior=spec.prior_task,
        budget=spec.budget,
        seed=spec.seed,
        solved=outcome.solved and error is None and not cancelled,
        timesteps=outcome.timesteps,
        curve=curve_from(outcome.curve),
        policy=files[0].path if outcome.policy and files else None,
        prior_policy=job.relative(spec.prior_policy) if spec.prior_policy else None,
        eval_timesteps=outcome.eval_timesteps,
        wall_seconds=time.perf_counter() - started,
        error=error,
        cancelled=cancelled,
        info=dict(outcome.info),
        files=files,
    )


_NOTHING = AttemptOutcome(solved=False, timesteps=0)
_NO_FILES: tuple[FileDigest, ...] = ()


def unfinished(job: AttemptJob, **fields: Any) -> Attempt:
    """The attempt of a job that gave no outcome (its worker died, it was stopped or lost):
    where it belongs, what it was asked, not solved, and ``fields`` (its error, the timesteps
    it reported, ``cancelled``)."""
    spec = job.spec
    base: dict[str, Any] = {
        "method": job.method,
        "iteration": job.iteration,
        "task": spec.task,
        "prior": spec.prior_task,
        "budget": spec.budget,
        "seed": spec.seed,
        "solved": False,
        "timesteps": 0,
        "prior_policy": job.relative(spec.prior_policy) if spec.prior_policy else None,
    }
    return Attempt(**{**base, **fields})


class LocalContext:
    """An attempt's context in the engine's own process: its reports become
    ``AttemptProgressed`` events at once (at most every :data:`PROGRESS_INTERVAL` seconds
    unless they carry a new evaluation); it is never cancelled by itself."""

    def __init__(self, job: AttemptJob, emit: Callable[[Event], None]) -> None:
        self.job, self.emit, self._last = job, emit, 0.0

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        now = time.monotonic()
        if mean_return is None and now - self._last < PROGRESS_INTERVAL:
            return
        self._last = now
        self.emit(self.job.progressed(timesteps, mean_return))

    def cancelled(self) -> bool:
        return False


class Executor(ABC):
    """Runs the attempts of one iteration."""

    workers: int = 1
    #: seconds an attempt may run before it is stopped and recorded as an error (``None``: off)
    attempt_timeout: float | None = None
    #: :meth:`run` may be called from several threads at once (one engine each: a study's
    #: seeds on a cluster)
    concurrent: bool = False

    @abstractmethod
    def run(
        self,
        jobs: Sequence[AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen = None,
        skip: Skip | None = None,
    ) -> list[Attempt]:
        """Run ``jobs`` in order; emit ``AttemptStarted``/``AttemptProgressed``/
        ``AttemptFinished`` as they happen; return the attempts in job order.

        :param stop_when: after an attempt finishes: true stops every other job (those not
            started are dropped, running ones are told to stop through ``context.cancelled()``).
        :param skip: ``skip(job, finished)`` with the attempts finished so far: true drops a
            job not started yet and tells a running one to stop. Dropped jobs are left out of
            the result; stopped ones come back with ``cancelled`` set.
        """

    def evaluate(
        self, jobs: Sequence[ScreeningJob], emit: Callable[[Event], None]
    ) -> list[Screening]:
        """Run zero-shot screening evaluations; emit ``TaskScreened`` as each finishes (the
        store commits it then); return them in job order. Default: one after another in this
        process."""
        out = []
        for job in jobs:
            screening = run_screening(job)
            emit(TaskScreened(screening))
            out.append(screening)
        return out

    def close(self) -> None:  # noqa: B027 - optional: executors without workers keep it
        """Release workers."""

    def abort(self) -> None:  # noqa: B027 - optional: only concurrent executors need it
        """Make every :meth:`run` in progress (in other threads) stop its attempts and raise
        :class:`KeyboardInterrupt`."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
