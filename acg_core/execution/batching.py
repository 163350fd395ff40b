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
(:class:`~acg_core.execution.local.SerialExecutor`); :class:`BatchRunner` is the loop that runs
up to ``workers`` batches at once, for the executors that have workers: its subclasses say how a
batch is sent, waited for, heard from and stopped
(:class:`~acg_core.execution.local.BatchPool` in the worker processes of a
:class:`~acg_core.execution.local.ProcessExecutor`,
:class:`~acg_core.execution.ray.batches.RayBatches` on Ray). This module builds on the base
(``acg_core/execution/api.py``) only: the executors compose it, it imports none of them.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from acg_core.events import AttemptFinished, Event
from acg_core.execution.api import (
    Deadline,
    LocalContext,
    Skip,
    StopWhen,
    checked_outcome,
    disk_full,
    finish_attempt,
)
from acg_core.execution.job import AttemptJob
from acg_core.interfaces import Attempt
from acg_core.outcomes import OutcomeError

__all__ = [
    "BatchRunner",
    "batchable",
    "batches_of",
    "run_batch",
    "run_batches_serially",
]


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
    ctxs = [Deadline(c, timeout) if timeout is not None else c for c in contexts]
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
    except KeyboardInterrupt:  # the user's Ctrl-C (or SIGTERM): the run stops, in order
        raise
    except BaseException as exc:  # SystemExit too: a plugin never ends acg, it fails its members
        if disk_full(exc):  # but a full disk ends the command
            raise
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
        contexts = [_MemberContext(LocalContext(j, emit), j.key, stop) for j in batch]
        for job, attempt in run_batch(batch, contexts, timeout):
            results[job.key] = attempt
            emit(AttemptFinished(attempt))
            everything, keys = _to_stop(
                batch, attempt, results, None if stopped else stop_when, skip
            )
            stopped = stopped or everything
            stop.update(keys)
    return [results[j.key] for j in jobs if j.key in results]


class BatchRunner:
    """The loop both pooled executors share: submit up to ``workers`` batches, wait for one to
    end, take the members that finished meanwhile, collect the ended batches, stop members the
    results make useless. Subclasses say how a batch is sent, waited for, heard from and
    stopped (:class:`~acg_core.execution.local.BatchPool` on worker processes,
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
                if not self.batches() and (self.stopped or not pending):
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
        while pending and not self.stopped:
            retried = self.retried(pending[0])
            batch = [
                j for j in pending[0] if skip is None or not skip(j, list(self.results.values()))
            ]
            if not batch:
                pending.pop(0)
                continue
            if not self.free():
                return
            pending.pop(0)
            if not retried:
                for job in batch:
                    emit(job.started_event())
            self.send(batch)
        self.sent_all()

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

    def free(self) -> bool:
        """Whether one more batch may start now (then :meth:`send` follows): default, while
        fewer than ``workers`` of this run's are running. An executor whose slots several runs
        share takes one here."""
        return len(self.batches()) < self.workers

    def sent_all(self) -> None:
        """Nothing more to start for now (no batch left, or the run stopped)."""

    def send(self, batch: list[AttemptJob]) -> None:
        """Start ``batch``; it is in :meth:`batches` from now on."""
        raise NotImplementedError

    def wait(self) -> list[Any]:
        """Wait a moment for batches to end (or, with none running, for a slot: :meth:`free`);
        the handles of those that did."""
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
