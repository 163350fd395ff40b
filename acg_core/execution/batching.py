"""Attempts run as batches, for a learner that offers :meth:`Learner.learn_batch`.

An executor hands an iteration's jobs here when their learner batches (:func:`batchable`); the
jobs are cut into batches of at most ``learner.batch_size`` (``0``: an equal share per worker,
so one batch on one worker), in the engine's order, so the target is in the first batch. Inside
a batch every member keeps what it has with one attempt at a time:

* ``AttemptStarted`` when its batch starts, ``AttemptProgressed`` from its own context,
  ``AttemptFinished`` as soon as the learner yields its outcome (the store commits it then, so
  a batch interrupted mid-way keeps its finished members; ``--resume`` reruns the others);
* its outcome checked and its files hashed like any attempt's (:func:`checked_outcome`);
* ``stop_when`` (the target solved) and ``skip`` (exact skipping) stop members through their
  own ``context.cancelled()``; batches not started yet are dropped, as jobs are;
* ``run.attempt_timeout`` per member, counted from its batch's start.

:func:`run_batches_serially` runs the batches one after another in this process
(:class:`~acg_core.execution.executor.SerialExecutor`); :class:`BatchPool` runs up to ``workers``
batches at once in the worker processes of a :class:`~acg_core.execution.executor.ProcessExecutor`,
finished members travelling back through the progress queue as they finish.
"""

from __future__ import annotations

import queue as queue_module
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from acg_core.events import AttemptFinished, AttemptProgressed, Event
from acg_core.execution.executor import (
    _PROGRESS_INTERVAL,
    RETRIES,
    AttemptJob,
    Skip,
    _Deadline,
    _failed,
    _LocalContext,
    _WorkerContext,
    checked_outcome,
    finish_attempt,
)
from acg_core.interfaces import Attempt
from acg_core.outcomes import OutcomeError

if TYPE_CHECKING:  # pragma: no cover
    from acg_core.execution.executor import ProcessExecutor

__all__ = [
    "BatchPool",
    "BatchRunner",
    "batchable",
    "batches_of",
    "run_batch",
    "run_batches_serially",
]

StopWhen = Callable[[Attempt], bool] | None


def batchable(jobs: Sequence[AttemptJob]) -> bool:
    """Whether ``jobs`` run as batches: their (one) learner offers ``learn_batch``."""
    return (
        bool(jobs) and jobs[0].learner.batches and all(j.learner is jobs[0].learner for j in jobs)
    )


def batches_of(jobs: Sequence[AttemptJob], workers: int = 1) -> list[list[AttemptJob]]:
    """``jobs`` cut, in order, into batches of at most ``learner.batch_size``; ``0``: an equal
    share for each of ``workers`` (one batch on one worker), so every worker gets one."""
    size = int(jobs[0].learner.batch_size) if jobs else 0
    size = size if size > 0 else max(-(-len(jobs) // max(workers, 1)), 1)
    return [list(jobs[i : i + size]) for i in range(0, len(jobs), size)]


def run_batch(
    jobs: Sequence[AttemptJob], contexts: Sequence[Any], timeout: float | None = None
) -> Iterator[tuple[AttemptJob, Attempt]]:
    """Run ``jobs`` through one ``learn_batch`` call and yield each member's :class:`Attempt`
    as it finishes. A learner that raises gives every unfinished member that error; one whose
    outcome breaks the contract gives that member the error; one that ends without yielding a
    member gives it an error saying so."""
    started = time.perf_counter()
    ctxs = [_Deadline(c, timeout) if timeout is not None else c for c in contexts]
    learner = jobs[0].learner
    done: set[int] = set()
    error: str | None = None
    try:
        stream = learner.learn_batch([j.spec for j in jobs], [j.make_env for j in jobs], ctxs)
        for index, outcome in stream:
            if not (isinstance(index, int) and 0 <= index < len(jobs)) or index in done:
                raise OutcomeError(
                    f"learner '{jobs[0].learner_name}': learn_batch() yielded member "
                    f"{index!r}, accepted: each of 0..{len(jobs) - 1} once"
                )
            done.add(index)
            job = jobs[index]
            result: Any
            try:
                result = checked_outcome(job, outcome)
            except OutcomeError as exc:
                result = str(exc)
            yield job, finish_attempt(job, ctxs[index], result, started)
    except OutcomeError as exc:
        error = str(exc)
    except Exception:
        error = traceback.format_exc(limit=-8)
    for index, job in enumerate(jobs):
        if index not in done:
            why = error or (
                f"learner '{job.learner_name}': learn_batch() ended without an outcome for "
                f"the attempt on {job.spec.task.label}"
            )
            yield job, finish_attempt(job, ctxs[index], why, started)


class _MemberContext:
    """A member's context: its own reports, and cancelled when the executor stops it (its key
    in ``stopped``) or its own context says so."""

    def __init__(self, inner: Any, key: str, stopped: set[str]) -> None:
        self.inner, self.key, self.stopped = inner, key, stopped

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        self.inner.report(timesteps, mean_return)

    def cancelled(self) -> bool:
        return self.key in self.stopped or bool(self.inner.cancelled())


def _to_stop(
    batch: Sequence[AttemptJob],
    attempt: Attempt,
    results: dict[str, Attempt],
    stop_when: StopWhen,
    skip: Skip | None,
) -> tuple[bool, list[str]]:
    """After ``attempt`` finished: whether everything stops (``stop_when``), and the keys of the
    batch's running members to stop."""
    running = [j for j in batch if j.key not in results]
    if stop_when is not None and stop_when(attempt):
        return True, [j.key for j in running]
    if skip is None:
        return False, []
    finished = list(results.values())
    return False, [j.key for j in running if skip(j, finished)]


def run_batches_serially(
    jobs: Sequence[AttemptJob],
    emit: Callable[[Event], None],
    stop_when: StopWhen = None,
    skip: Skip | None = None,
    timeout: float | None = None,
) -> list[Attempt]:
    """:meth:`Executor.run` for batches, one after another in this process."""
    results: dict[str, Attempt] = {}
    stopped = False
    for batch in batches_of(jobs):
        if stopped:
            break
        batch = [j for j in batch if skip is None or not skip(j, list(results.values()))]
        if not batch:
            continue
        stop: set[str] = set()
        for job in batch:
            emit(job.started_event())
        contexts = [_MemberContext(_LocalContext(j, emit), j.key, stop) for j in batch]
        for job, attempt in run_batch(batch, contexts, timeout):
            results[job.key] = attempt
            emit(AttemptFinished(attempt))
            everything, keys = _to_stop(
                batch, attempt, results, None if stopped else stop_when, skip
            )
            stopped = stopped or everything
            stop.update(keys)
    return [results[j.key] for j in jobs if j.key in results]


@dataclass(frozen=True)
class _Finished:
    """A member's attempt, sent from a worker through the progress queue as it finishes."""

    key: str
    attempt: Attempt


def _worker_run_batch(
    jobs: list[AttemptJob], progress: Any, cancel: Any, timeout: float | None
) -> list[Attempt]:
    out = []
    contexts = [_WorkerContext(j.key, progress, cancel) for j in jobs]
    for job, attempt in run_batch(jobs, contexts, timeout):
        progress.put(_Finished(job.key, attempt))
        out.append(attempt)
    return out


class BatchRunner:
    """The loop both pooled executors share: submit up to ``workers`` batches, wait for one to
    end, take the members that finished meanwhile, collect the ended batches, stop members the
    results make useless. Subclasses say how a batch is sent, waited for, heard from and
    stopped (:class:`BatchPool` on worker processes,
    :class:`~acg_core.execution.ray.batches.RayBatches` on Ray)."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.results: dict[str, Attempt] = {}
        self.stopped = False

    def run(
        self,
        jobs: Sequence[AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen = None,
        skip: Skip | None = None,
    ) -> list[Attempt]:
        """:meth:`Executor.run` for batches."""
        by_key = {j.key: j for j in jobs}
        pending = batches_of(jobs, self.workers)
        try:
            while pending or self.batches():
                self._submit(pending, emit, skip)
                if not self.batches():
                    break
                done = self.wait()
                self.drain(by_key, emit, stop_when, skip)
                for handle in done:
                    self.collect(handle, pending, emit, stop_when, skip)
                self.enforce()
        except BaseException:
            pending.clear()
            self.abort(jobs)
            raise
        self.close(jobs)
        return [self.results[j.key] for j in jobs if j.key in self.results]

    def _submit(
        self, pending: list[list[AttemptJob]], emit: Callable[[Event], None], skip: Skip | None
    ) -> None:
        while pending and len(self.batches()) < self.workers and not self.stopped:
            batch = pending.pop(0)
            retried = self.retried(batch)
            batch = [j for j in batch if skip is None or not skip(j, list(self.results.values()))]
            if not batch:
                continue
            if not retried:
                for job in batch:
                    emit(job.started_event())
            self.send(batch)

    def finish(
        self,
        job: AttemptJob,
        attempt: Attempt,
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        """``job``'s member finished (the first report of it counts): store and announce it,
        then stop what it makes useless (everything once ``stop_when`` holds)."""
        if job.key in self.results:
            return
        self.results[job.key] = attempt
        emit(AttemptFinished(attempt))
        batch = next((b for b in self.batches().values() if job in b), [job])
        everything, keys = _to_stop(
            batch, attempt, self.results, None if self.stopped else stop_when, skip
        )
        if everything:
            self.stopped = True
            keys = [j.key for b in self.batches().values() for j in b]
        self.stop([k for k in keys if k not in self.results])

    # what a subclass provides

    def batches(self) -> dict[Any, list[AttemptJob]]:
        """The batches running now, by their handle."""
        raise NotImplementedError

    def retried(self, batch: list[AttemptJob]) -> bool:
        """Whether ``batch`` is a rerun (its members' start was announced already)."""
        return False

    def send(self, batch: list[AttemptJob]) -> None:
        """Start ``batch``; it is in :meth:`batches` from now on."""
        raise NotImplementedError

    def wait(self) -> list[Any]:
        """Wait a moment for batches to end; the handles of those that did."""
        raise NotImplementedError

    def drain(
        self,
        by_key: dict[str, AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        """Take the members' progress and finished members reported since the last call."""
        raise NotImplementedError

    def collect(
        self,
        handle: Any,
        pending: list[list[AttemptJob]],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        """The batch of ``handle`` ended: finish its members not heard of yet and forget it."""
        raise NotImplementedError

    def stop(self, keys: list[str]) -> None:
        """Tell the running members of ``keys`` to stop."""
        raise NotImplementedError

    def enforce(self) -> None:
        """After each wait: anything the executor enforces on running batches."""

    def abort(self, jobs: Sequence[AttemptJob]) -> None:
        """The run is interrupted: end the running batches (and forget the run's bookkeeping
        that :meth:`close` would)."""
        raise NotImplementedError

    def close(self, jobs: Sequence[AttemptJob]) -> None:
        """The run ended: forget its bookkeeping."""


class BatchPool(BatchRunner):
    """Batches on a :class:`ProcessExecutor`'s workers: up to ``workers`` batches at once; a
    batch whose worker died is run again once with its unfinished members only (the finished
    ones were committed as they came)."""

    def __init__(self, executor: ProcessExecutor) -> None:
        super().__init__(executor.workers)
        self.x = executor
        self.futures: dict[Any, list[AttemptJob]] = {}  # Future[list[Attempt]] -> its batch

    def batches(self) -> dict[Any, list[AttemptJob]]:
        return self.futures

    def retried(self, batch: list[AttemptJob]) -> bool:
        return bool(batch) and batch[0].key in self.x._retries

    def send(self, batch: list[AttemptJob]) -> None:
        try:
            fut = self._send(batch)
        except BrokenProcessPool:
            self.x._rebuild()
            fut = self._send(batch)
        self.futures[fut] = batch

    def wait(self) -> list[Any]:
        done, _ = wait(list(self.futures), timeout=_PROGRESS_INTERVAL, return_when=FIRST_COMPLETED)
        return list(done)

    def stop(self, keys: list[str]) -> None:
        for key in keys:
            self.x._cancel[key] = True

    def abort(self, jobs: Sequence[AttemptJob]) -> None:
        for fut in self.futures:
            fut.cancel()
        try:
            for job in jobs:
                self.x._cancel[job.key] = True
        except Exception:  # the manager died with the same Ctrl-C
            pass

    def close(self, jobs: Sequence[AttemptJob]) -> None:
        for job in jobs:
            self.x._cancel.pop(job.key, None)

    def _send(self, batch: list[AttemptJob]) -> Future[list[Attempt]]:
        x = self.x
        return x._pool.submit(_worker_run_batch, batch, x._progress, x._cancel, x.attempt_timeout)

    def drain(
        self,
        by_key: dict[str, AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        while True:
            try:
                message = self.x._progress.get_nowait()
            except queue_module.Empty:
                return
            except (EOFError, OSError):  # pragma: no cover - manager died
                return
            if isinstance(message, _Finished):
                job = by_key.get(message.key)
                if job is not None:
                    self.finish(job, message.attempt, emit, stop_when, skip)
                continue
            key, timesteps, mean_return = message
            job = by_key.get(key)
            if job is not None and key not in self.results:
                spec = job.spec
                emit(
                    AttemptProgressed(
                        job.method, job.iteration, spec.task, timesteps, spec.budget, mean_return
                    )
                )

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
            again = [j for j in left if self.x._retries.get(j.key, 0) < RETRIES]
            for job in again:
                self.x._retries[job.key] = self.x._retries.get(job.key, 0) + 1
            if again:
                pending.insert(0, again)
            failed = [
                (j, _failed(j, exc, "died, also when run again in a fresh process"))
                for j in left
                if j not in again
            ]
            self.x._rebuild()
        except Exception as exc:  # the result could not be sent back
            attempts = None
            failed = [
                (j, _failed(j, exc, "could not send its result back"))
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
