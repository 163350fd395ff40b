"""The executors of this machine: where attempts run without a cluster.

* :class:`SerialExecutor` runs attempts one after another in this process (``--workers 1``).
* :class:`ProcessExecutor` runs up to ``workers`` attempts at once in worker processes
  (``acg_core/execution/pool.py``); an attempt whose worker died is run again once in a fresh
  process. With ``run.attempt_timeout``, an attempt still running 5 s after its timeout
  (its learner ignores ``context.cancelled()``) has its worker killed: it is the timeout's
  error, the pool is replaced, and the other attempts in flight run again. It is
  ``concurrent``: several engines (a study's seeds, one thread each) may run on it at once,
  sharing its ``workers`` slots (``acg_core/execution/pool.py``); :meth:`ProcessExecutor.abort`
  stops them all.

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
from concurrent.futures import FIRST_COMPLETED, Future, wait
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


class _Run:
    """One call of :meth:`ProcessExecutor.run`: its jobs, those not sent yet, its futures in
    the pool, its results and its inbox (:meth:`WorkerPool.listen`)."""

    def __init__(self, jobs: list[AttemptJob], inbox: list[Any]) -> None:
        self.jobs, self.inbox = jobs, inbox
        self.by_key = {job.key: job for job in jobs}
        self.pending = list(jobs)
        self.futures: dict[Future[Attempt], AttemptJob] = {}
        self.results: dict[str, Attempt] = {}
        self.stopped = False

    def running(self) -> list[Future[Attempt]]:
        return [f for f, j in self.futures.items() if j.key not in self.results]


class ProcessExecutor(Executor):
    """Runs up to ``workers`` attempts concurrently in ``spawn``-ed worker processes; one still
    running :data:`~acg_core.execution.pool.GRACE_SECONDS` after ``attempt_timeout`` has its
    worker killed and is recorded as the timeout's error (batches: each member's timeout is
    enforced inside its batch, through ``context.cancelled()``, as on Ray).

    :meth:`run` and :meth:`evaluate` may be called from several threads at once
    (``concurrent``): at most ``workers`` attempts, batches or evaluations run at once in all,
    each call announces an attempt when it gets its slot and hears only its own attempts, and
    a worker death reruns each call's own attempts once (the pool replaced once). It says it
    is ``concurrent`` with more than one worker: on one (``--workers 1`` with
    ``attempt_timeout``) a study's seeds gain nothing from sharing it, and run one after
    another as on :class:`SerialExecutor`."""

    def __init__(self, workers: int, attempt_timeout: float | None = None) -> None:
        if workers < 1:
            raise ValueError("workers must be >= 1")
        self.workers = workers
        self.attempt_timeout = attempt_timeout
        self.concurrent = workers > 1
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
        run = _Run(jobs, self.pool.listen(j.key for j in jobs))
        try:
            self._loop(run, emit, stop_when, skip)
            self._drain(run, emit)
        except BaseException:
            # interrupted (Ctrl-C, abort(), an error in a listener): tell running attempts to
            # stop so that shutting the pool down does not wait for them to train to the end
            # of their budget
            run.pending.clear()
            self.pool.abort(run.futures, [job.key for job in jobs])
            raise
        finally:
            self.pool.leave(run)
        self.pool.forget(job.key for job in jobs)
        return [run.results[j.key] for j in jobs if j.key in run.results]

    def abort(self) -> None:
        """Make every :meth:`run` and :meth:`evaluate` in progress (in other threads) stop
        its attempts and raise :class:`KeyboardInterrupt`; for good (the study closes the
        executor next)."""
        self.pool.abort_all()

    def _loop(
        self, run: _Run, emit: Callable[[Event], None], stop_when: StopWhen, skip: Skip | None
    ) -> None:
        pool = self.pool
        pool.check()
        self._submit(run, emit, skip)
        while run.running() or (run.pending and not run.stopped):
            pool.check()
            running = run.running()
            if not running:  # every slot is another run's: wait for one to be given back
                pool.idle(PROGRESS_INTERVAL)
                self._submit(run, emit, skip)
                continue
            done, _ = wait(running, timeout=PROGRESS_INTERVAL, return_when=FIRST_COMPLETED)
            self._drain(run, emit)
            for fut in done:
                self._collect(run, fut, emit, stop_when)
            if skip is not None and done:
                self._stop_skipped(run, skip)
            if self.attempt_timeout is not None:
                left = [j.key for j in run.futures.values() if j.key not in run.results]
                pool.end_overdue(self.attempt_timeout, left)
            self._submit(run, emit, skip)

    def _submit(self, run: _Run, emit: Callable[[Event], None], skip: Skip | None) -> None:
        """Send pending jobs while this run gets slots; announce each as it gets one."""
        pool = self.pool
        while run.pending and not run.stopped:
            job = run.pending[0]
            if skip is not None and skip(job, list(run.results.values())):
                run.pending.pop(0)
                continue
            if not pool.take(run):
                return
            run.pending.pop(0)
            if not pool.retried(job.key):
                emit(job.started_event())
            run.futures[pool.submit(worker_run, job, self.attempt_timeout, [job.key])] = job
        pool.leave(run)

    def _collect(
        self,
        run: _Run,
        fut: Future[Attempt],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
    ) -> None:
        """``fut`` is done: its attempt is finished, or it runs again (its worker died, the
        pool replaced once for every run that lost attempts with it)."""
        job = run.futures[fut]
        attempt = self._attempt_of(fut, job)
        if attempt is None:  # run again in a fresh pool
            del run.futures[fut]
            run.pending.insert(0, job)
            return
        run.results[job.key] = attempt
        self.pool.done(job.key)
        emit(AttemptFinished(attempt))
        if not run.stopped and stop_when is not None and stop_when(attempt):
            run.stopped = True
            run.pending.clear()
            self.pool.stop(other.key for other in run.jobs)

    def _attempt_of(self, fut: Future[Attempt], job: AttemptJob) -> Attempt | None:
        """The attempt of ``job``'s finished future; ``None`` when its worker died and it
        runs again (once; not counted when another attempt's worker was killed for its
        timeout and took the pool with it)."""
        try:
            if fut.cancelled():  # dropped with a broken pool before it was sent to a worker
                raise BrokenProcessPool("cancelled with the broken pool")
            return fut.result()
        except BrokenProcessPool as exc:  # a worker died: every attempt in flight is lost
            self.pool.rebuild(fut)
            if self.pool.killed_for_timeout(job.key) and self.attempt_timeout is not None:
                return unfinished(job, error=timeout_error(self.attempt_timeout))
            if self.pool.retry(job.key):
                return None
            return worker_failed(job, exc, "died, also when run again in a fresh process")
        except Exception as exc:  # the result could not be sent back
            if disk_full(exc):  # the worker's disk is full: the command ends
                raise
            return worker_failed(job, exc, "could not send its result back")

    def _stop_skipped(self, run: _Run, skip: Skip) -> None:
        """Tell running attempts that are now skipped to stop."""
        finished = list(run.results.values())
        for job in run.futures.values():
            if job.key not in run.results and not self.pool.told(job.key) and skip(job, finished):
                self.pool.stop([job.key])

    def _drain(self, run: _Run, emit: Callable[[Event], None]) -> None:
        for key, timesteps, mean_return in self.pool.messages(run.inbox):
            job = run.by_key.get(key)
            if job is not None:
                emit(job.progressed(timesteps, mean_return))

    def evaluate(
        self, jobs: Sequence[ScreeningJob], emit: Callable[[Event], None]
    ) -> list[Screening]:
        """Screening evaluations spread over the workers (each in a slot of its own, shared
        with the runs of other threads), committed as each finishes."""
        pool = self.pool
        caller = object()
        pending = list(jobs)
        futures: dict[Future[Screening], ScreeningJob] = {}
        done: dict[str, Screening] = {}
        try:
            while pending or len(done) < len(futures):
                pool.check()
                while pending and pool.take(caller):
                    job = pending.pop(0)
                    futures[pool.submit(run_screening, job, None)] = job
                running = [f for f, j in futures.items() if j.key not in done]
                if not running:
                    pool.idle(PROGRESS_INTERVAL)
                    continue
                finished, _ = wait(running, timeout=PROGRESS_INTERVAL, return_when=FIRST_COMPLETED)
                for fut in finished:
                    screening = self._screening_of(fut, futures[fut])
                    done[futures[fut].key] = screening
                    emit(TaskScreened(screening))
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise
        finally:
            pool.leave(caller)
        return [done[job.key] for job in jobs]

    def _screening_of(self, fut: Future[Screening], job: ScreeningJob) -> Screening:
        """The screening of ``job``'s finished future, or its failure (the worker died: the
        pool is replaced, once per break; or it could not send its result back)."""
        try:
            if fut.cancelled():  # dropped with a broken pool before it was sent to a worker
                raise BrokenProcessPool("cancelled with the broken pool")
            return fut.result()
        except Exception as exc:
            if isinstance(exc, BrokenProcessPool):
                self.pool.rebuild(fut)
            return job.failed(f"worker process failed: {type(exc).__name__}: {exc}")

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
        self.inbox: list[Any] = []

    def run(
        self,
        jobs: Sequence[AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen = None,
        skip: Skip | None = None,
    ) -> list[Attempt]:
        """:meth:`BatchRunner.run` with this run's own inbox, giving up its turn for a slot
        when it ends."""
        self.inbox = self.pool.listen(j.key for j in jobs)
        try:
            return super().run(jobs, emit, stop_when, skip)
        finally:
            self.pool.leave(self)

    def batches(self) -> dict[Any, list[AttemptJob]]:
        return self.futures

    def retried(self, batch: list[AttemptJob]) -> bool:
        return bool(batch) and self.pool.retried(batch[0].key)

    def free(self) -> bool:
        self.pool.check()
        return self.pool.take(self)

    def sent_all(self) -> None:
        self.pool.leave(self)

    def send(self, batch: list[AttemptJob]) -> None:
        keys = [j.key for j in batch]
        self.futures[self.pool.submit(worker_run_batch, batch, self.attempt_timeout, keys)] = batch

    def wait(self) -> list[Any]:
        self.pool.check()
        if not self.futures:  # every slot is another run's: wait for one to be given back
            self.pool.idle(PROGRESS_INTERVAL)
            return []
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
        for message in self.pool.messages(self.inbox):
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
            if fut.cancelled():  # dropped with a broken pool before it was sent to a worker
                raise BrokenProcessPool("cancelled with the broken pool")
            attempts: list[Attempt] | None = fut.result()
        except BrokenProcessPool as exc:
            self.pool.rebuild(fut)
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
