"""Executors: where attempts run.

An executor receives the attempts of one iteration as :class:`AttemptJob`s, in the engine's
order (the target first), runs them, and returns their :class:`~acg_core.interfaces.Attempt`s
in the same order. When ``stop_when`` is true of a finished attempt (the target was solved),
the jobs not yet started are skipped and the running ones are told to stop
(``context.cancelled()``); those come back with ``cancelled=True``.

* :class:`SerialExecutor` runs attempts one after another in this process.
* :class:`ProcessExecutor` runs up to ``workers`` attempts at once in worker processes
  (``spawn``: no state leaks from the engine into a worker); learners and environment factories
  reach them by pickling, policies by file.

Results do not depend on the executor: seeds come from the job, not from the worker.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue as queue_module
import threading
import time
import traceback
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, as_completed, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.managers import SyncManager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from acg_core.errors import ConfigError
from acg_core.events import AttemptFinished, AttemptProgressed, AttemptStarted, Event, TaskScreened
from acg_core.execution.job import Job
from acg_core.execution.screening import ScreeningJob, run_screening
from acg_core.files import FileDigest, relative_inside, sha256_of
from acg_core.interfaces import Attempt, AttemptOutcome, curve_from
from acg_core.outcomes import OutcomeError, check_outcome
from acg_core.results.environment import limit_threads
from acg_core.results.screening import Screening

if TYPE_CHECKING:  # pragma: no cover
    from acg_core.config.loader import Config

__all__ = [
    "AttemptJob",
    "Executor",
    "ProcessExecutor",
    "SerialExecutor",
    "executor_for",
    "finish_attempt",
    "make_executor",
    "run_job",
]

_PROGRESS_INTERVAL = 0.1
_WATCH_INTERVAL = 1.0
#: seconds workers get to stop by themselves when the run ends or is interrupted, before they
#: are terminated (a learner that hangs, or never looks at ``context.cancelled()``)
GRACE_SECONDS = 5.0
#: a worker that dies (killed, out of memory) takes its attempt with it: it is run again in a
#: fresh process this many times before it counts as an error
RETRIES = 1


@dataclass(frozen=True)
class AttemptJob(Job):
    """One attempt to run: where it belongs, what to learn, with what (:class:`Job`), and the
    run directory (absolute) its files must stay in."""

    directory: str
    learner_name: str

    def started_event(self) -> AttemptStarted:
        return AttemptStarted(
            self.method,
            self.iteration,
            self.spec.task,
            self.spec.prior_task,
            self.spec.budget,
            self.spec.seed,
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


def _watch_parent(parent: int) -> None:
    """End this process soon after ``parent`` dies (``kill -9`` of ``acg`` included): a worker
    or the manager is re-parented then, so its parent pid changes."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(_WATCH_INTERVAL)
        os._exit(1)

    threading.Thread(target=watch, name="acg-watch-parent", daemon=True).start()


def _worker_init(parent: int) -> None:
    limit_threads()
    _watch_parent(parent)


def _learn(job: AttemptJob, context: Any) -> tuple[AttemptOutcome, tuple[FileDigest, ...]]:
    return checked_outcome(job, job.learner.learn(job.spec, job.make_env, context))


def checked_outcome(
    job: AttemptJob, outcome: AttemptOutcome
) -> tuple[AttemptOutcome, tuple[FileDigest, ...]]:
    """``outcome`` checked against ``job``'s spec, and its files' digests.

    :raises OutcomeError: naming the learner, the field and the value.
    """
    checked = check_outcome(outcome, job.spec, job.learner_name)
    return checked, job.digests(checked)


class _Deadline:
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

    A learner that raises, or breaks its contract (:func:`~acg_core.outcomes.check_outcome`:
    a field of the wrong type, more timesteps than the budget, a non-finite curve, a file
    outside the run directory), gives an attempt with ``error`` set; the engine then fails the
    run, naming it. So does an attempt still running ``timeout`` seconds after it started (told
    to stop through ``context.cancelled()``).
    """
    started = time.perf_counter()
    if timeout is not None:
        context = _Deadline(context, timeout)
    result: tuple[AttemptOutcome, tuple[FileDigest, ...]] | str
    try:
        result = _learn(job, context)
    except OutcomeError as exc:
        result = str(exc)
    except Exception:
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
    if error is None and isinstance(context, _Deadline) and context.expired:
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


def _failed(job: AttemptJob, exc: BaseException, why: str) -> Attempt:
    return unfinished(
        job,
        error=f"the worker process of the attempt on {job.spec.task.label} {why} "
        f"({type(exc).__name__}: {exc or 'no message'})",
    )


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
        stop_when: Callable[[Attempt], bool] | None = None,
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


#: ``skip(job, finished)``: whether to drop (or stop) ``job``, given the attempts finished so far.
Skip = Callable[[AttemptJob, Sequence[Attempt]], bool]


class _LocalContext:
    def __init__(self, job: AttemptJob, emit: Callable[[Event], None]) -> None:
        self.job, self.emit, self._last = job, emit, 0.0

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        now = time.monotonic()
        if mean_return is None and now - self._last < _PROGRESS_INTERVAL:
            return
        self._last = now
        j = self.job
        self.emit(
            AttemptProgressed(
                j.method, j.iteration, j.spec.task, int(timesteps), j.spec.budget, mean_return
            )
        )

    def cancelled(self) -> bool:
        return False


class SerialExecutor(Executor):
    """Runs attempts one after another in this process (``--workers 1``)."""

    workers = 1

    def __init__(self, attempt_timeout: float | None = None) -> None:
        self.attempt_timeout = attempt_timeout
        limit_threads()

    def run(
        self,
        jobs: Sequence[AttemptJob],
        emit: Callable[[Event], None],
        stop_when: Callable[[Attempt], bool] | None = None,
        skip: Skip | None = None,
    ) -> list[Attempt]:
        from acg_core.execution.batching import (  # it builds on this module
            batchable,
            run_batches_serially,
        )

        if batchable(jobs):
            return run_batches_serially(jobs, emit, stop_when, skip, self.attempt_timeout)
        results: list[Attempt] = []
        for job in jobs:
            if skip is not None and skip(job, results):
                continue
            emit(job.started_event())
            attempt = run_job(job, _LocalContext(job, emit), self.attempt_timeout)
            results.append(attempt)
            emit(AttemptFinished(attempt))
            if stop_when is not None and stop_when(attempt):
                break
        return results


class _WorkerContext:
    """The context inside a worker process: progress through a queue, cancellation through a
    shared dict, both owned by a manager process."""

    def __init__(self, key: str, progress: Any, cancel: Any) -> None:
        self.key, self.progress, self.cancel = key, progress, cancel
        self._last_report = 0.0
        self._last_check = 0.0
        self._cancelled = False

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        now = time.monotonic()
        if mean_return is None and now - self._last_report < _PROGRESS_INTERVAL:
            return
        self._last_report = now
        # the engine may have gone away: keep training, the result is still useful
        with contextlib.suppress(Exception):
            self.progress.put((self.key, int(timesteps), mean_return))

    def cancelled(self) -> bool:
        now = time.monotonic()
        if not self._cancelled and now - self._last_check >= _PROGRESS_INTERVAL:
            self._last_check = now
            try:
                self._cancelled = bool(self.cancel.get(self.key, False))
            except Exception:
                self._cancelled = False
        return self._cancelled


def _worker_run(job: AttemptJob, progress: Any, cancel: Any, timeout: float | None) -> Attempt:
    return run_job(job, _WorkerContext(job.key, progress, cancel), timeout)


class ProcessExecutor(Executor):
    """Runs up to ``workers`` attempts concurrently in ``spawn``ed worker processes."""

    def __init__(self, workers: int, attempt_timeout: float | None = None) -> None:
        if workers < 1:
            raise ValueError("workers must be >= 1")
        self.workers = workers
        self.attempt_timeout = attempt_timeout
        limit_threads()
        self._ctx = mp.get_context("spawn")
        self._manager = SyncManager(ctx=self._ctx)
        self._manager.start(_watch_parent, (os.getpid(),))
        self._progress = self._manager.Queue()
        self._cancel = self._manager.dict()
        self._retries: dict[str, int] = {}
        self._pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=self._ctx,
            initializer=_worker_init,
            initargs=(os.getpid(),),
        )

    def run(
        self,
        jobs: Sequence[AttemptJob],
        emit: Callable[[Event], None],
        stop_when: Callable[[Attempt], bool] | None = None,
        skip: Skip | None = None,
    ) -> list[Attempt]:
        jobs = list(jobs)
        from acg_core.execution.batching import BatchPool, batchable  # it builds on this module

        if batchable(jobs):
            return BatchPool(self).run(jobs, emit, stop_when, skip)
        by_key = {job.key: job for job in jobs}
        futures: dict[Future[Attempt], AttemptJob] = {}
        pending = list(jobs)
        results: dict[str, Attempt] = {}
        try:
            self._loop(jobs, by_key, futures, pending, results, emit, stop_when, skip)
        except BaseException:
            # interrupted (Ctrl-C, an error in a listener): tell running attempts to stop so that
            # shutting the pool down does not wait for them to train to the end of their budget
            pending.clear()
            for fut in futures:
                fut.cancel()
            try:
                for job in jobs:
                    self._cancel[job.key] = True
            except Exception:  # the manager died with the same Ctrl-C; workers die with it too
                pass
            raise
        self._drain(by_key, emit)
        for job in jobs:
            self._cancel.pop(job.key, None)
        return [results[j.key] for j in jobs if j.key in results]

    def _loop(
        self,
        jobs: list[AttemptJob],
        by_key: dict[str, AttemptJob],
        futures: dict[Future[Attempt], AttemptJob],
        pending: list[AttemptJob],
        results: dict[str, Attempt],
        emit: Callable[[Event], None],
        stop_when: Callable[[Attempt], bool] | None,
        skip: Skip | None,
    ) -> None:
        stopped = False

        def submit() -> None:
            while pending and len(futures) - len(results) < self.workers and not stopped:
                job = pending.pop(0)
                if skip is not None and skip(job, list(results.values())):
                    continue
                if job.key not in self._retries:
                    emit(job.started_event())
                futures[self._submit(job)] = job

        submit()
        while len(results) < len(futures):
            running = [f for f, j in futures.items() if j.key not in results]
            done, _ = wait(running, timeout=_PROGRESS_INTERVAL, return_when=FIRST_COMPLETED)
            self._drain(by_key, emit)
            broken = False
            for fut in done:
                job = futures[fut]
                try:
                    attempt = fut.result()
                except BrokenProcessPool as exc:  # a worker died: every attempt in flight
                    broken = True  # is lost with the pool; each is run again, once
                    if self._retries.get(job.key, 0) < RETRIES:
                        self._retries[job.key] = self._retries.get(job.key, 0) + 1
                        del futures[fut]
                        pending.insert(0, job)
                        continue
                    attempt = _failed(job, exc, "died, also when run again in a fresh process")
                except Exception as exc:  # the result could not be sent back
                    attempt = _failed(job, exc, "could not send its result back")
                results[job.key] = attempt
                emit(AttemptFinished(attempt))
                if not stopped and stop_when is not None and stop_when(attempt):
                    stopped = True
                    pending.clear()
                    for other in jobs:
                        self._cancel[other.key] = True
            if broken:
                self._rebuild()
            if skip is not None and done:
                self._stop_skipped(futures, results, skip)
            submit()

    def _submit(self, job: AttemptJob) -> Future[Attempt]:
        try:
            return self._pool.submit(
                _worker_run, job, self._progress, self._cancel, self.attempt_timeout
            )
        except BrokenProcessPool:  # a worker died since the last look: its attempts come
            self._rebuild()  # back broken and are retried; this one goes to a fresh pool
            return self._pool.submit(
                _worker_run, job, self._progress, self._cancel, self.attempt_timeout
            )

    def _rebuild(self) -> None:
        """Replace a broken pool (a worker died) with a fresh one, once per break."""
        if getattr(self._pool, "_broken", True):
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()

    def _stop_skipped(
        self, futures: dict[Future[Attempt], AttemptJob], results: dict[str, Attempt], skip: Skip
    ) -> None:
        """Tell running attempts that are now skipped to stop."""
        finished = list(results.values())
        for job in futures.values():
            if job.key not in results and not self._cancel.get(job.key) and skip(job, finished):
                self._cancel[job.key] = True

    def _drain(self, by_key: dict[str, AttemptJob], emit: Callable[[Event], None]) -> None:
        while True:
            try:
                key, timesteps, mean_return = self._progress.get_nowait()
            except queue_module.Empty:
                return
            except (EOFError, OSError):  # pragma: no cover - manager died
                return
            job = by_key.get(key)
            if job is not None:
                emit(
                    AttemptProgressed(
                        job.method,
                        job.iteration,
                        job.spec.task,
                        timesteps,
                        job.spec.budget,
                        mean_return,
                    )
                )

    def evaluate(
        self, jobs: Sequence[ScreeningJob], emit: Callable[[Event], None]
    ) -> list[Screening]:
        """Screening evaluations spread over the workers, committed as each finishes."""
        futures = {self._pool.submit(run_screening, job): job for job in jobs}
        done: dict[str, Screening] = {}
        try:
            for fut in as_completed(futures):
                job = futures[fut]
                try:
                    screening = fut.result()
                except Exception as exc:  # the worker died or could not send its result back
                    screening = job.failed(f"worker process failed: {type(exc).__name__}: {exc}")
                done[job.key] = screening
                emit(TaskScreened(screening))
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise
        return [done[job.key] for job in jobs]

    def close(self) -> None:
        """Stop the workers: those still running an attempt get :data:`GRACE_SECONDS` to
        stop by themselves, then are terminated, so that closing never waits on a learner."""
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        deadline = time.monotonic() + GRACE_SECONDS
        for process in processes:
            process.join(max(0.0, deadline - time.monotonic()))
        for process in processes:
            if process.is_alive():
                process.terminate()
                process.join(1.0)
            if process.is_alive():  # pragma: no cover - ignores SIGTERM
                process.kill()
        with contextlib.suppress(Exception):
            self._manager.shutdown()


def make_executor(
    workers: int,
    *,
    kind: str = "local",
    ray_address: str | None = None,
    cpus_per_attempt: float = 1.0,
    attempt_timeout: float | None = None,
) -> Executor:
    """``kind = "local"``: :class:`SerialExecutor` for one worker, :class:`ProcessExecutor` for
    more. ``kind = "ray"``: :class:`~acg_core.execution.ray.executor.RayExecutor` (Ray is imported
    only then; a missing ``ray`` is a :class:`~acg_core.errors.ConfigError`)."""
    if kind == "ray":
        from acg_core.execution.ray.executor import RayExecutor  # Ray only when asked for

        return RayExecutor(
            address=ray_address, cpus_per_attempt=cpus_per_attempt, attempt_timeout=attempt_timeout
        )
    if kind != "local":
        raise ConfigError("unknown executor", key="executor", value=kind, accepted="local, ray")
    if workers <= 1:
        return SerialExecutor(attempt_timeout)
    return ProcessExecutor(workers, attempt_timeout)


def executor_for(config: Config) -> Executor:
    """The executor ``config``'s ``[run]`` table asks for; what the cluster refuses is a
    :class:`ConfigError` naming the file and the ``run.`` key."""
    try:
        return make_executor(
            config.workers,
            kind=config.executor,
            ray_address=config.ray_address,
            cpus_per_attempt=config.cpus_per_attempt,
            attempt_timeout=config.attempt_timeout,
        )
    except ConfigError as exc:
        raise exc.located(config.path, prefix="run") from None
