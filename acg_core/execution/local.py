"""The executors of this machine: where attempts run without a cluster.

* :class:`SerialExecutor` runs attempts one after another in this process (``--workers 1``).
* :class:`ProcessExecutor` runs up to ``workers`` attempts at once in worker processes
  (``acg_core/execution/pool.py``); an attempt whose worker died is run again once in a fresh
  process. With ``run.attempt_timeout``, an attempt still running 5 s after its timeout
  (its learner ignores ``context.cancelled()``) has its worker killed: it is the timeout's
  error, the pool is replaced, and the other attempts in flight run again.

An attempt in this process cannot be killed, so a run on one worker with ``attempt_timeout``
set runs on a :class:`ProcessExecutor` of one worker (``acg_core/execution/factory.py``);
:class:`SerialExecutor` given a timeout itself only makes ``context.cancelled()`` true.

Both hand an iteration's jobs to the batch seam (``acg_core/execution/batching.py``) when their
learner batches: :func:`~acg_core.execution.batching.run_batches_serially` here,
:class:`BatchPool` on the workers. Results do not depend on the executor: seeds come from the
job, not from the worker.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, as_completed, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from acg_core.events import AttemptFinished, Event, TaskScreened
from acg_core.execution.api import (
    PROGRESS_INTERVAL,
    Executor,
    LocalContext,
    Skip,
    StopWhen,
    disk_full,
    run_job,
    timeout_error,
    unfinished,
)
from acg_core.execution.batching import BatchRunner, batchable, run_batches_serially
from acg_core.execution.job import AttemptJob
from acg_core.execution.pool import (
    Finished,
    WorkerPool,
    worker_failed,
    worker_run,
    worker_run_batch,
)
from acg_core.execution.screening import ScreeningJob, run_screening
from acg_core.interfaces import Attempt
from acg_core.results.environment import limit_threads
from acg_core.results.screening import Screening

__all__ = ["BatchPool", "ProcessExecutor", "SerialExecutor"]


class SerialExecutor(Executor):
    """Runs attempts one after another in this process (``--workers 1`` without
    ``attempt_timeout``). A timeout given here only makes ``context.cancelled()`` true: an
    attempt in this process cannot be ended by force."""

    workers = 1

    def __init__(self, attempt_timeout: float | None = None) -> None:
        self.attempt_timeout = attempt_timeout
        limit_threads()

    def run(
        self,
        jobs: Sequence[AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen = None,
        skip: Skip | None = None,
    ) -> list[Attempt]:
        if batchable(jobs):
            return run_batches_serially(jobs, emit, stop_when, skip, self.attempt_timeout)
        results: list[Attempt] = []
        for job in jobs:
            if skip is not None and skip(job, results):
                continue
            emit(job.started_event())
            attempt = run_job(job, LocalContext(job, emit), self.attempt_timeout)
            results.append(attempt)
            emit(AttemptFinished(attempt))
            if stop_when is not None and stop_when(attempt):
                break
        return results


class ProcessExecutor(Executor):
    """Runs up to ``workers`` attempts concurrently in ``spawn``-ed worker processes; one still
    running :data:`~acg_core.execution.pool.GRACE_SECONDS` after ``attempt_timeout`` has its
    worker killed and is recorded as the timeout's error (batches: each member's timeout is
    enforced inside its batch, through ``context.cancelled()``, as on Ray)."""

    def __init__(self, workers: int, attempt_timeout: float | None = None) -> None:
        if workers < 1:
            raise ValueError("workers must be >= 1")
        self.workers = workers
        self.attempt_timeout = attempt_timeout
        limit_threads()
        #: the worker processes, their queue and stop flags (shared with :class:`BatchPool`)
        self.pool = WorkerPool(workers)

    def run(
        self,
        jobs: Sequence[AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen = None,
        skip: Skip | None = None,
    ) -> list[Attempt]:
        jobs = list(jobs)
        if batchable(jobs):
            return BatchPool(self.pool, self.attempt_timeout).run(jobs, emit, stop_when, skip)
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
            self.pool.abort(futures, [job.key for job in jobs])
            raise
        self._drain(by_key, emit)
        self.pool.forget(job.key for job in jobs)
        return [results[j.key] for j in jobs if j.key in results]

    def _loop(
        self,
        jobs: list[AttemptJob],
        by_key: dict[str, AttemptJob],
        futures: dict[Future[Attempt], AttemptJob],
        pending: list[AttemptJob],
        results: dict[str, Attempt],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        stopped = False
        pool = self.pool

        def submit() -> None:
            while pending and len(futures) - len(results) < self.workers and not stopped:
                job = pending.pop(0)
                if skip is not None and skip(job, list(results.values())):
                    continue
                if not pool.retried(job.key):
                    emit(job.started_event())
                futures[pool.submit(worker_run, job, self.attempt_timeout)] = job

        submit()
        while len(results) < len(futures):
            running = [f for f, j in futures.items() if j.key not in results]
            done, _ = wait(running, timeout=PROGRESS_INTERVAL, return_when=FIRST_COMPLETED)
            self._drain(by_key, emit)
            broken = False
            for fut in done:
                job = futures[fut]
                broken |= not fut.cancelled() and isinstance(fut.exception(), BrokenProcessPool)
                attempt = self._attempt_of(fut, job)
                if attempt is None:  # run again in a fresh pool
                    del futures[fut]
                    pending.insert(0, job)
                    continue
                results[job.key] = attempt
                pool.done(job.key)
                emit(AttemptFinished(attempt))
                if not stopped and stop_when is not None and stop_when(attempt):
                    stopped = True
                    pending.clear()
                    pool.stop(other.key for other in jobs)
            if broken:
                pool.rebuild()
            if skip is not None and done:
                self._stop_skipped(futures, results, skip)
            if self.attempt_timeout is not None:
                left = [j.key for j in futures.values() if j.key not in results]
                pool.end_overdue(self.attempt_timeout, left)
            submit()

    def _attempt_of(self, fut: Future[Attempt], job: AttemptJob) -> Attempt | None:
        """The attempt of ``job``'s finished future; ``None`` when its worker died and it
        runs again (once; not counted when another attempt's worker was killed for its
        timeout and took the pool with it)."""
        try:
            return fut.result()
        except BrokenProcessPool as exc:  # a worker died: every attempt in flight is lost
            if self.pool.killed_for_timeout(job.key) and self.attempt_timeout is not None:
                return unfinished(job, error=timeout_error(self.attempt_timeout))
            if self.pool.retry(job.key):
                return None
            return worker_failed(job, exc, "died, also when run again in a fresh process")
        except Exception as exc:  # the result could not be sent back
            if disk_full(exc):  # the worker's disk is full: the command ends
                raise
            return worker_failed(job, exc, "could not send its result back")

    def _stop_skipped(
        self, futures: dict[Future[Attempt], AttemptJob], results: dict[str, Attempt], skip: Skip
    ) -> None:
        """Tell running attempts that are now skipped to stop."""
        finished = list(results.values())
        for job in futures.values():
            if job.key not in results and not self.pool.told(job.key) and skip(job, finished):
                self.pool.stop([job.key])

    def _drain(self, by_key: dict[str, AttemptJob], emit: Callable[[Event], None]) -> None:
        for key, timesteps, mean_return in self.pool.messages():
            job = by_key.get(key)
            if job is not None:
                emit(job.progressed(timesteps, mean_return))

    def evaluate(
        self, jobs: Sequence[ScreeningJob], emit: Callable[[Event], None]
    ) -> list[Screening]:
        """Screening evaluations spread over the workers, committed as each finishes."""
        futures = {self.pool.pool.submit(run_screening, job): job for job in jobs}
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
        """Stop the workers: those still running an attempt get
        :data:`~acg_core.execution.pool.GRACE_SECONDS` to stop by themselves, then are
        terminated, so that closing never waits on a learner."""
        self.pool.close()


class BatchPool(BatchRunner):
    """Batches on the workers of a :class:`ProcessExecutor` (its :class:`WorkerPool`): up to
    ``workers`` batches at once; a batch whose worker died is run again once with its
    unfinished members only (the finished ones were committed as they came)."""

    def __init__(self, pool: WorkerPool, attempt_timeout: float | None = None) -> None:
        super().__init__(pool.workers)
        self.pool = pool
        self.attempt_timeout = attempt_timeout
        self.futures: dict[Any, list[AttemptJob]] = {}  # Future[list[Attempt]] -> its batch

    def batches(self) -> dict[Any, list[AttemptJob]]:
        return self.futures

    def retried(self, batch: list[AttemptJob]) -> bool:
        return bool(batch) and self.pool.retried(batch[0].key)

    def send(self, batch: list[AttemptJob]) -> None:
        self.futures[self.pool.submit(worker_run_batch, batch, self.attempt_timeout)] = batch

    def wait(self) -> list[Any]:
        done, _ = wait(list(self.futures), timeout=PROGRESS_INTERVAL, return_when=FIRST_COMPLETED)
        return list(done)

    def stop(self, keys: list[str]) -> None:
        self.pool.stop(keys)

    def abort(self, jobs: Sequence[AttemptJob]) -> None:
        self.pool.abort(self.futures, [job.key for job in jobs])

    def close(self, jobs: Sequence[AttemptJob]) -> None:
        self.pool.forget(job.key for job in jobs)

    def drain(
        self,
        by_key: dict[str, AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        for message in self.pool.messages():
            if isinstance(message, Finished):
                job = by_key.get(message.key)
                if job is not None:
                    self.finish(job, message.attempt, emit, stop_when, skip)
                continue
            key, timesteps, mean_return = message
            job = by_key.get(key)
            if job is not None and key not in self.results:
                emit(job.progressed(timesteps, mean_return))

    def collect(
        self,
        fut: Any,
        pending: list[list[AttemptJob]],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        """A batch's future is done: its members not yet seen come from its result, or, when
        its worker died, are run again once (then count as errors)."""
        batch = self.futures[fut]
        try:
            attempts: list[Attempt] | None = fut.result()
        except BrokenProcessPool as exc:
            attempts = None
            left = [j for j in batch if j.key not in self.results]
            again = [j for j in left if self.pool.retry(j.key)]
            if again:
                pending.insert(0, again)
            failed = [
                (j, worker_failed(j, exc, "died, also when run again in a fresh process"))
                for j in left
                if j not in again
            ]
            self.pool.rebuild()
        except Exception as exc:  # the result could not be sent back
            if disk_full(exc):  # the worker's disk is full: the command ends
                raise
            attempts = None
            failed = [
                (j, worker_failed(j, exc, "could not send its result back"))
                for j in batch
                if j.key not in self.results
            ]
        else:
            failed = []
        if attempts is not None:
            by_task = {a.task: a for a in attempts}
            failed = [(j, by_task[j.spec.task]) for j in batch if j.spec.task in by_task]
        for job, attempt in failed:
            self.finish(job, attempt, emit, stop_when, skip)
        del self.futures[fut]
