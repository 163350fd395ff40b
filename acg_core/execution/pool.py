"""The worker processes of :class:`~acg_core.execution.local.ProcessExecutor`: what runs inside
them and the handle the executor's loops share.

Workers are ``spawn``-ed (no state leaks from the engine into a worker); learners and
environment factories reach them by pickling, policies by file. Progress and cancellation go
through a manager process: a queue the workers put their reports (and, for batches, their
finished members) into, and a dict of stop flags by job key.

:class:`WorkerPool` is that handle: the pool, the manager's queue and flags, the retries of
attempts whose worker died, and ``run.attempt_timeout``'s backstop: each attempt announces its
worker's pid as it starts (:class:`Started`); one still running :data:`GRACE_SECONDS` after its
timeout (a learner that ignores ``context.cancelled()``) has its worker killed
(:meth:`WorkerPool.end_overdue`), which breaks the pool: it is replaced, the attempt is the
timeout's error, and the other attempts in flight are run again without using up their retry.
Both the attempt loop and the batch loop (:class:`~acg_core.execution.local.BatchPool`) drive
the pool through it, never through the executor's own attributes.

Several runs may drive one pool at once, each from a thread of its own (a study's seeds: the
executor is ``concurrent``); everything the handle keeps is under one lock:

* **slots**: at most ``workers`` attempts or batches are in the pool at once, whoever sent them
  (:meth:`WorkerPool.take` before each, the slot free again once its future is done); runs
  that wait for a slot are served in turn, so none starves;
* **inboxes**: the workers' one queue is read into one inbox per run, by job key
  (:meth:`WorkerPool.listen`, :meth:`WorkerPool.messages`), so a run hears its own attempts'
  progress and batch members, nothing is dropped for another, and a key nobody listens to is
  dropped (job keys are unique across the runs in progress: each is a seed's run, and an
  attempt's key holds its seed, derived from the run seed);
* **generations**: a worker death breaks every run's futures in flight; each run retries its
  own, and the pool is replaced once per break (:meth:`WorkerPool.rebuild` of a future of an
  older pool does nothing);
* **abort**: :meth:`WorkerPool.abort_all` makes every run's next look (:meth:`WorkerPool.check`)
  raise :class:`KeyboardInterrupt`, as on Ray.

:func:`kill_workers` kills every pool's processes at once: the second Ctrl-C.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import queue as queue_module
import signal
import threading
import time
import weakref
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.managers import SyncManager
from typing import Any

from acg_core.execution.api import PROGRESS_INTERVAL, run_job, unfinished
from acg_core.execution.batching import run_batch
from acg_core.execution.job import AttemptJob
from acg_core.interfaces import Attempt
from acg_core.results.environment import limit_threads

__all__ = [
    "GRACE_SECONDS",
    "RETRIES",
    "Finished",
    "Started",
    "WorkerContext",
    "WorkerPool",
    "kill_workers",
    "worker_failed",
    "worker_run",
    "worker_run_batch",
]

_WATCH_INTERVAL = 1.0
#: seconds workers get to stop by themselves when the run ends or is interrupted, before they
#: are terminated (a learner that hangs, or never looks at ``context.cancelled()``)
GRACE_SECONDS = 5.0
#: a worker that dies (killed, out of memory) takes its attempt with it: it is run again in a
#: fresh process this many times before it counts as an error
RETRIES = 1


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


class WorkerContext:
    """The context inside a worker process: progress through a queue, cancellation through a
    shared dict, both owned by a manager process (each looked at most every
    :data:`~acg_core.execution.api.PROGRESS_INTERVAL` seconds)."""

    def __init__(self, key: str, progress: Any, cancel: Any) -> None:
        self.key, self.progress, self.cancel = key, progress, cancel
        self._last_report = 0.0
        self._last_check = 0.0
        self._cancelled = False

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        now = time.monotonic()
        if mean_return is None and now - self._last_report < PROGRESS_INTERVAL:
            return
        self._last_report = now
        # the engine may have gone away: keep training, the result is still useful
        with contextlib.suppress(Exception):
            self.progress.put((self.key, int(timesteps), mean_return))

    def cancelled(self) -> bool:
        now = time.monotonic()
        if not self._cancelled and now - self._last_check >= PROGRESS_INTERVAL:
            self._last_check = now
            try:
                self._cancelled = bool(self.cancel.get(self.key, False))
            except Exception:
                self._cancelled = False
        return self._cancelled


@dataclass(frozen=True)
class Finished:
    """A batch member's attempt, sent from a worker through the progress queue as it
    finishes."""

    key: str
    attempt: Attempt


@dataclass(frozen=True)
class Started:
    """An attempt started in the worker process ``pid`` (sent through the progress queue)."""

    key: str
    pid: int


def worker_run(job: AttemptJob, progress: Any, cancel: Any, timeout: float | None) -> Attempt:
    """In a worker: one attempt, reporting through ``progress``, stopped through ``cancel``;
    with a ``timeout``, its start (and this process's pid) announced first."""
    if timeout is not None:
        progress.put(Started(job.key, os.getpid()))
    return run_job(job, WorkerContext(job.key, progress, cancel), timeout)


def worker_run_batch(
    jobs: list[AttemptJob], progress: Any, cancel: Any, timeout: float | None
) -> list[Attempt]:
    """In a worker: one batch; each member also sent through ``progress`` as it finishes."""
    out = []
    contexts = [WorkerContext(j.key, progress, cancel) for j in jobs]
    for job, attempt in run_batch(jobs, contexts, timeout):
        progress.put(Finished(job.key, attempt))
        out.append(attempt)
    return out


def worker_failed(job: AttemptJob, exc: BaseException, why: str) -> Attempt:
    """The attempt of ``job`` whose worker process failed (``why``, raising ``exc``)."""
    return unfinished(
        job,
        error=f"the worker process of the attempt on {job.spec.task.label} {why} "
        f"({type(exc).__name__}: {exc or 'no message'})",
    )


#: the pools of this process that are not closed yet (:func:`kill_workers`)
_LIVE: weakref.WeakSet[WorkerPool] = weakref.WeakSet()


def kill_workers() -> None:
    """Kill every worker process and manager of this process's pools now (SIGKILL), without
    waiting for anything: ``acg`` is about to exit at once (a second Ctrl-C)."""
    for pool in list(_LIVE):
        pool.kill()


class WorkerPool:
    """``workers`` ``spawn``-ed processes, the manager's progress queue and stop flags, the
    retries of attempts whose worker died, and the attempts whose worker was killed for
    ``run.attempt_timeout`` (by job key); the slots, inboxes and pool generation that let
    several threads run on it at once (the module's docstring)."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.ctx = mp.get_context("spawn")
        self.manager = SyncManager(ctx=self.ctx)
        self.manager.start(_watch_parent, (os.getpid(),))
        self.progress = self.manager.Queue()
        self.cancel = self.manager.dict()
        self.retries: dict[str, int] = {}
        #: attempts whose start was announced and which are run again
        self.again: set[str] = set()
        #: running attempts (with a timeout): their worker's pid and when the start was seen
        self.started: dict[str, tuple[int, float]] = {}
        #: attempts whose worker was killed for their timeout, and those lost with that worker's
        #: pool through no fault of their own (run again without using up their retry)
        self.timed_out: set[str] = set()
        self.spared: set[str] = set()
        self.lock = threading.RLock()
        self._freed = threading.Condition(self.lock)
        #: slots taken and not sent yet, and the runs waiting for one
        self._taken = 0
        self._turns: list[object] = []
        #: the keys of each future in the pool, and the pool (generation) it went to
        self._flying: dict[Future[Any], tuple[str, ...]] = {}
        self._born: weakref.WeakKeyDictionary[Future[Any], int] = weakref.WeakKeyDictionary()
        #: pools made so far after the first (each after a break)
        self.generation = 0
        self._inboxes: dict[str, list[Any]] = {}
        self.aborted = threading.Event()
        self.pool = self._new_pool()
        _LIVE.add(self)

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=self.ctx,
            initializer=_worker_init,
            initargs=(os.getpid(),),
        )

    # -- slots -------------------------------------------------------------------------------
    @property
    def busy(self) -> int:
        """Slots in use: taken, or holding a future not done (a done one frees its slot at
        once, before its callbacks have run)."""
        with self.lock:
            return self._taken + sum(not fut.done() for fut in self._flying)

    def take(self, caller: object) -> bool:
        """Whether ``caller`` (a run) gets a slot for one more attempt, batch or evaluation now
        (then it must :meth:`submit` it, or :meth:`give` the slot back). Runs that found none
        free are served in turn: a free slot goes to the first of them that asks."""
        with self.lock:
            if caller not in self._turns:
                self._turns.append(caller)
            if self._turns.index(caller) < self.workers - self.busy:
                self._turns.remove(caller)
                self._taken += 1
                return True
            return False

    def leave(self, caller: object) -> None:
        """``caller`` wants no slot any more (nothing left to send, or it ended)."""
        with self.lock:
            if caller in self._turns:
                self._turns.remove(caller)
                self._freed.notify_all()

    def give(self) -> None:
        """A slot taken and not used is free again."""
        with self.lock:
            self._taken -= 1
            self._freed.notify_all()

    def idle(self, seconds: float) -> None:
        """Wait up to ``seconds`` for a slot to be given back (a run with nothing in the pool
        that waits for one)."""
        with self._freed:
            self._freed.wait(seconds)

    def _landed(self, fut: Future[Any]) -> None:
        with self.lock:
            self._flying.pop(fut, None)
            self._freed.notify_all()

    # -- the pool -----------------------------------------------------------------------------
    def submit(
        self,
        fn: Callable[..., Any],
        work: Any,
        timeout: float | None,
        keys: Iterable[str] = (),
    ) -> Future[Any]:
        """``fn(work, progress, cancel, timeout)`` on a worker (:func:`worker_run`,
        :func:`worker_run_batch`, or ``fn(work)`` with ``timeout`` ``None`` and no ``keys``:
        a screening) in the slot the caller took; its job ``keys`` are in flight until it is
        done. A pool broken since the last look (a worker died: its attempts come back broken
        and are retried) is replaced first."""
        keys = tuple(keys)
        args = (work, self.progress, self.cancel, timeout) if keys else (work,)
        try:
            with self.lock:
                try:
                    fut = self.pool.submit(fn, *args)
                except BrokenProcessPool:
                    self.rebuild()
                    fut = self.pool.submit(fn, *args)
                self._flying[fut] = keys
                self._born[fut] = self.generation
                self._taken -= 1
        except BaseException:
            self.give()
            raise
        fut.add_done_callback(self._landed)
        return fut

    def rebuild(self, fut: Future[Any] | None = None) -> None:
        """Replace a broken pool (a worker died) with a fresh one, once per break: nothing
        when ``fut``, a future that came back broken, was sent to a pool replaced since."""
        with self.lock:
            if fut is not None and self._born.get(fut, self.generation) != self.generation:
                return
            if getattr(self.pool, "_broken", True):
                self.pool.shutdown(wait=False, cancel_futures=True)
                self.pool = self._new_pool()
                self.generation += 1

    def retry(self, key: str) -> bool:
        """Whether the attempt of ``key``, whose worker died, runs again (counted, unless the
        pool broke because another attempt's worker was killed for its timeout)."""
        with self.lock:
            return self._retry(key)

    def _retry(self, key: str) -> bool:
        if key in self.spared:
            self.spared.discard(key)
        elif self.retries.get(key, 0) < RETRIES:
            self.retries[key] = self.retries.get(key, 0) + 1
        else:
            return False
        self.again.add(key)
        self.started.pop(key, None)
        return True

    def retried(self, key: str) -> bool:
        """Whether the attempt of ``key`` is a rerun (its start was announced already)."""
        with self.lock:
            return key in self.again

    def end_overdue(self, timeout: float, running: Iterable[str]) -> None:
        """Kill the worker of each attempt in ``running`` still going :data:`GRACE_SECONDS`
        after its ``timeout`` (it was told to stop at the timeout and did not): its future
        fails with the pool broken, and :meth:`killed_for_timeout` says why; every other
        attempt in flight, whichever run's, is spared (its rerun does not use up its retry)."""
        now = time.monotonic()
        with self.lock:
            for key in list(running):
                if key not in self.started or key in self.timed_out:
                    continue  # not started yet (or its start not seen yet), or killed already
                pid, since = self.started[key]
                if now - since <= timeout + GRACE_SECONDS:
                    continue
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.kill(pid, signal.SIGKILL)
                self.timed_out.add(key)
                flying = {k for keys in self._flying.values() for k in keys}
                self.spared |= flying - self.timed_out

    def killed_for_timeout(self, key: str) -> bool:
        """Whether the worker of ``key``'s attempt was killed because it ran past its timeout."""
        with self.lock:
            return key in self.timed_out

    def done(self, key: str) -> None:
        """The attempt of ``key`` has its result."""
        with self.lock:
            self.started.pop(key, None)

    def stop(self, keys: Iterable[str]) -> None:
        """Raise the stop flags of ``keys``."""
        with self.lock:
            for key in keys:
                self.cancel[key] = True

    def told(self, key: str) -> bool:
        """Whether the stop flag of ``key`` is up."""
        with self.lock:
            return bool(self.cancel.get(key))

    def abort(self, futures: Iterable[Future[Any]], keys: Iterable[str]) -> None:
        """Interrupted: drop ``futures`` not started and raise the flags of ``keys`` (left up:
        their attempts may still be running), so that shutting the pool down does not wait for
        attempts to train to the end of their budget; close their inbox."""
        keys = list(keys)
        for fut in futures:
            fut.cancel()
        with self.lock:
            for key in keys:
                self._inboxes.pop(key, None)
        # the manager may have died with the same Ctrl-C; workers die with it too
        with contextlib.suppress(Exception):
            self.stop(keys)

    def forget(self, keys: Iterable[str]) -> None:
        """The run of ``keys`` ended: lower their flags, close their inbox."""
        with self.lock:
            for key in keys:
                self._inboxes.pop(key, None)
                with contextlib.suppress(Exception):  # the manager may be gone (Ctrl-C)
                    self.cancel.pop(key, None)

    # -- messages and abort -------------------------------------------------------------------
    def listen(self, keys: Iterable[str]) -> list[Any]:
        """A run's inbox: the workers' messages about ``keys`` from now until :meth:`forget`
        (read with :meth:`messages`)."""
        inbox: list[Any] = []
        with self.lock:
            for key in keys:
                self._inboxes[key] = inbox
        return inbox

    def messages(self, inbox: list[Any]) -> list[Any]:
        """The messages put into ``inbox`` since the last look, in order (the workers' queue is
        read first into every run's inbox; the :class:`Started` ones are kept here, for
        :meth:`end_overdue`)."""
        with self.lock:
            for message in self._read():
                box = self._inboxes.get(message[0] if isinstance(message, tuple) else message.key)
                if box is not None:
                    box.append(message)
            out = list(inbox)
            inbox.clear()
        return out

    def _read(self) -> Iterator[Any]:
        while True:
            try:
                message = self.progress.get_nowait()
            except queue_module.Empty:
                return
            except (EOFError, OSError):  # pragma: no cover - manager died
                return
            if isinstance(message, Started):
                self.started[message.key] = (message.pid, time.monotonic())
                continue
            yield message

    def abort_all(self) -> None:
        """Make every run on this pool stop its attempts and raise :class:`KeyboardInterrupt`
        at its next :meth:`check` (for good: the executor is closed next)."""
        self.aborted.set()
        with self._freed:
            self._freed.notify_all()

    def check(self) -> None:
        """Raise :class:`KeyboardInterrupt` once :meth:`abort_all` was called."""
        if self.aborted.is_set():
            raise KeyboardInterrupt("another run on this executor was interrupted")

    def kill(self) -> None:
        """Kill the workers and the manager now (SIGKILL), waiting for nothing."""
        processes = list((getattr(self.pool, "_processes", None) or {}).values())
        manager = getattr(self.manager, "_process", None)
        for process in [*processes, *([manager] if manager is not None else [])]:
            with contextlib.suppress(Exception):
                process.kill()

    def close(self) -> None:
        """Stop the workers: those still running an attempt get :data:`GRACE_SECONDS` to
        stop by themselves, then are terminated, so that closing never waits on a learner."""
        with self.lock:
            processes = list((getattr(self.pool, "_processes", None) or {}).values())
            self.pool.shutdown(wait=False, cancel_futures=True)
        deadline = time.monotonic() + GRACE_SECONDS
        try:
            for process in processes:
                process.join(max(0.0, deadline - time.monotonic()))
        finally:  # also when the grace is broken off: no worker is left behind
            for process in processes:
                if process.is_alive():
                    process.terminate()
                    process.join(1.0)
                if process.is_alive():  # pragma: no cover - ignores SIGTERM
                    process.kill()
            with contextlib.suppress(Exception):
                self.manager.shutdown()
            _LIVE.discard(self)
