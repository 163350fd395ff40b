"""Attempts on a Ray cluster (``--executor ray``; ``docs/cluster.md``).

Workers may be other machines, so nothing but Ray travels between them and the driver:

* a job (learner, environment factory, spec) goes as the task's argument; its prior policy
  goes as :class:`~acg_core.execution.ray.policy_files.PolicyFiles` put into the object store once
  per prior and batch (an iteration), not once per attempt;
* the worker runs the attempt through :func:`~acg_core.execution.executor.run_job` in a temporary
  directory of its own (the prior written there from bytes, the policy saved there), and
  returns the :class:`~acg_core.interfaces.Attempt` with the new policy's bytes;
* only the driver writes the run directory: it puts those bytes at the job's ``policy_path``.

Progress and cancellation go through one small actor (:class:`_Board`) placed on the
driver's node. A stopped attempt (the target was solved, the candidate was skipped, or
``attempt_timeout`` passed) is first told to stop through ``context.cancelled()``; after
``cancel_grace`` seconds it is ended with ``ray.cancel(force=True)``. A worker process or node
lost mid-attempt is retried by Ray (``max_retries``) with the same job, hence the same seed.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import sys
import tempfile
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from acg_core.errors import ConfigError
from acg_core.events import AttemptFinished, AttemptProgressed, Event
from acg_core.execution.executor import (
    AttemptJob,
    Executor,
    Skip,
    run_job,
    timeout_error,
    unfinished,
)
from acg_core.execution.ray.policy_files import PolicyFiles
from acg_core.interfaces import Attempt, AttemptSpec
from acg_core.results.environment import THREAD_LIMITS

__all__ = ["INSTALL", "RayExecutor"]

INSTALL = 'pip install "acg[ray]"  (or: pip install "ray[default]>=2.9")'
_POLL = 0.1  # seconds between the driver's looks at the cluster
_CHECK = 0.2  # seconds between a worker's looks at its cancel flag
#: a board message's kind: a batch's member finished (its extra: the attempt and its files)
FINISHED = 1


def import_ray() -> Any:
    """``ray``, or a :class:`ConfigError` (exit 2) that says how to install it."""
    try:
        import ray
    except ImportError:
        raise ConfigError(
            "the ray executor needs Ray, which is not installed",
            key="executor",
            value="ray",
            accepted=f"install it with: {INSTALL}",
        ) from None
    return ray


# -- the worker's side ---------------------------------------------------------------------------
class _Board:
    """A Ray actor: attempts' progress for the driver, stop flags for the workers. Messages are
    kept per batch ``token`` (one executor may serve several engines at once: a study)."""

    def __init__(self) -> None:
        self.messages: dict[str, list[tuple[str, int, int, Any]]] = {}
        self.stops: set[tuple[str, str]] = set()

    def started(self, token: str, key: str, pid: int, node: str) -> None:
        self.messages.setdefault(token, []).append((key, -1, pid, node))

    def progress(self, token: str, key: str, timesteps: int, mean_return: float | None) -> None:
        self.messages.setdefault(token, []).append((key, 0, timesteps, mean_return))

    def finished(self, token: str, key: str, member: Any) -> None:
        self.messages.setdefault(token, []).append((key, FINISHED, 0, member))

    def drain(self, token: str) -> list[tuple[str, int, int, Any]]:
        return self.messages.pop(token, [])

    def stop(self, token: str, keys: list[str]) -> None:
        self.stops.update((token, k) for k in keys)

    def stopped(self, token: str, key: str) -> bool:
        return (token, key) in self.stops

    def forget(self, token: str) -> None:
        self.messages.pop(token, None)
        self.stops = {s for s in self.stops if s[0] != token}


class _RayContext:
    """The attempt's context in a Ray worker: progress to the board (fire and forget, at most
    every 0.1 s as in the process pool), its stop flag read at most every 0.2 s."""

    def __init__(self, ray: Any, board: Any, token: str, key: str) -> None:
        self.ray, self.board, self.token, self.key = ray, board, token, key
        self._last_report = self._last_check = 0.0
        self._stopped = False

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        now = time.monotonic()
        if mean_return is None and now - self._last_report < _POLL:
            return
        self._last_report = now
        with contextlib.suppress(Exception):  # the driver may be gone: keep training
            self.board.progress.remote(self.token, self.key, int(timesteps), mean_return)

    def cancelled(self) -> bool:
        now = time.monotonic()
        if not self._stopped and now - self._last_check >= _CHECK:
            self._last_check = now
            with contextlib.suppress(Exception):
                ref = self.board.stopped.remote(self.token, self.key)
                self._stopped = bool(self.ray.get(ref, timeout=30))
        return self._stopped


def _limit_threads(cpus: float) -> None:
    """torch/BLAS threads = the CPUs the attempt was given."""
    n = str(max(1, int(cpus)))
    for var in THREAD_LIMITS:
        os.environ[var] = n
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(int(n))


@contextlib.contextmanager
def _inside(folder: str) -> Iterator[None]:
    before = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(before)


def _attempt_task(
    job: AttemptJob,
    prior: PolicyFiles | None,
    board: Any,
    token: str,
    cpus: float,
    timeout: float | None,
) -> tuple[Attempt, PolicyFiles | None]:
    """A Ray task: one attempt in a temporary directory of the worker; the attempt and the
    bytes of the policy it wrote."""
    import ray

    _limit_threads(cpus)
    board.started.remote(token, job.key, os.getpid(), ray.get_runtime_context().get_node_id())
    with tempfile.TemporaryDirectory(prefix="acg-attempt-") as tmp, _inside(tmp):
        # a copy of the run directory's layout: the attempt's relative paths and checksums come
        # out as the driver's own would
        root = Path(tmp) / "mirror"
        here = replace(job, spec=_mirrored(job, prior, root), directory=str(root))
        attempt = run_job(here, _RayContext(ray, board, token, job.key), timeout)
        if attempt.policy is None:
            return attempt, None
        try:
            return attempt, PolicyFiles.read(root / attempt.policy)
        except (OSError, ValueError) as exc:
            return attempt.with_(error=f"{type(exc).__name__}: {exc}", solved=False), None


def _mirrored(job: AttemptJob, prior: PolicyFiles | None, root: Path) -> AttemptSpec:
    """The job's spec with its paths moved from the driver's run directory to ``root``, the
    prior's bytes written where the run directory holds them."""
    spec, home = job.spec, Path(job.directory)
    policy_path = root / Path(spec.policy_path).relative_to(home)
    policy_path.parent.mkdir(parents=True, exist_ok=True)
    prior_path = None
    if prior is not None and spec.prior_policy is not None:
        prior_path = str(prior.write(root / Path(spec.prior_policy).parent.relative_to(home)))
    return replace(spec, policy_path=str(policy_path), prior_policy=prior_path)


# -- the driver's side ---------------------------------------------------------------------------
@dataclass
class _Running:
    job: AttemptJob
    submitted: float
    started: float | None = None
    pid: int | None = None
    timesteps: int = 0
    stop_at: float | None = None  # when it was told to stop
    timed_out: bool = False
    forced: bool = False


@dataclass
class _Batch:
    """One call of :meth:`RayExecutor.run`."""

    token: str
    jobs: list[AttemptJob]
    pending: list[AttemptJob]
    running: dict[Any, _Running] = field(default_factory=dict)
    results: dict[str, Attempt] = field(default_factory=dict)
    priors: dict[str, Any] = field(default_factory=dict)
    stopped: bool = False

    def finished(self) -> list[Attempt]:
        return list(self.results.values())


class RayExecutor(Executor):
    """Runs attempts as Ray tasks on a local Ray instance or an existing cluster.

    :param address: ``None``: start a local Ray instance (shut down by :meth:`close`);
        ``"auto"`` or ``HOST:PORT``: join that cluster. When this process is already connected
        to Ray (``ray.init`` was called), that connection is used as it is and left open.
    :param cpus_per_attempt: CPUs each attempt asks for (and its torch/BLAS threads).
    :param attempt_timeout: seconds an attempt may run before it is stopped and recorded as an
        error (``None``: off).
    :param cancel_grace: seconds a stopped attempt gets to stop by itself before it is killed.
    :param max_retries: how often Ray reruns an attempt whose worker process or node died.
    :param num_cpus: CPUs of a local instance (default: all of this machine's).
    """

    concurrent = True

    def __init__(
        self,
        address: str | None = None,
        *,
        cpus_per_attempt: float = 1.0,
        attempt_timeout: float | None = None,
        cancel_grace: float = 5.0,
        max_retries: int = 3,
        num_cpus: int | None = None,
    ) -> None:
        self.ray = ray = import_ray()
        self.attempt_timeout = attempt_timeout
        self.cpus_per_attempt = cpus_per_attempt
        self.cancel_grace = cancel_grace
        self._owned = self._connect(address, num_cpus)
        try:
            self.workers = self._slots(cpus_per_attempt)
            self._board = self._make_board()
        except BaseException:
            self.close()
            raise
        self._aborted = threading.Event()
        self._task = ray.remote(_attempt_task).options(
            num_cpus=cpus_per_attempt, max_retries=max_retries, retry_exceptions=False
        )
        from acg_core.execution.ray.batches import batch_task

        self._batch_task = ray.remote(batch_task).options(
            num_cpus=cpus_per_attempt, max_retries=max_retries, retry_exceptions=False
        )
        #: the worker process and node of each running attempt, by (method, iteration, label)
        self.pids: dict[tuple[str, int, str], int] = {}
        self.nodes: dict[tuple[str, int, str], str] = {}
        #: attempts started again (by Ray, after their worker or node was lost)
        self.restarts = 0

    # -- set-up ------------------------------------------------------------------------------
    def _connect(self, address: str | None, num_cpus: int | None) -> bool:
        """Start or join Ray; whether this executor started it (and so shuts it down)."""
        ray = self.ray
        if ray.is_initialized():  # this process is already a Ray driver: use its cluster
            return False
        options: dict[str, Any] = {"logging_level": logging.WARNING, "log_to_driver": False}
        if address is None:
            options |= {"include_dashboard": False, "num_cpus": num_cpus}
        try:
            if address not in (None, "auto"):
                _probe(address)  # Ray itself retries an unreachable address for a minute
            ray.init(address=address, **options)
        except (OSError, RuntimeError, ValueError) as exc:  # ConnectionError is an OSError
            first = str(exc).strip().splitlines()[:1] or [type(exc).__name__]
            raise ConfigError(
                f"cannot connect to a Ray cluster ({first[0]})",
                key="ray_address",
                value=address,
                accepted="'auto' or HOST:PORT of a running cluster (ray start --head), "
                "or none for a local instance",
            ) from None
        return True

    def _slots(self, cpus_per_attempt: float) -> int:
        """Attempts the cluster runs at once; refuses an attempt no node can hold."""
        nodes = [n for n in self.ray.nodes() if n.get("Alive")]
        largest = max((n["Resources"].get("CPU", 0.0) for n in nodes), default=0.0)
        if cpus_per_attempt > largest:
            raise ConfigError(
                f"larger than any node of the Ray cluster (the largest has {largest:g} CPUs)",
                key="cpus_per_attempt",
                value=cpus_per_attempt,
                accepted=f"a number > 0 and <= {largest:g}",
            )
        total = sum(int(n["Resources"].get("CPU", 0.0) // cpus_per_attempt) for n in nodes)
        return max(1, total)

    def _make_board(self) -> Any:
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        here = self.ray.get_runtime_context().get_node_id()
        board = self.ray.remote(_Board).options(
            num_cpus=0,
            scheduling_strategy=NodeAffinitySchedulingStrategy(node_id=here, soft=False),
        )
        return board.remote()

    def close(self) -> None:
        if self._owned and self.ray.is_initialized():
            self.ray.shutdown()
        self._owned = False

    # -- running -----------------------------------------------------------------------------
    def run(
        self,
        jobs: Sequence[AttemptJob],
        emit: Callable[[Event], None],
        stop_when: Callable[[Attempt], bool] | None = None,
        skip: Skip | None = None,
    ) -> list[Attempt]:
        from acg_core.execution.batching import batchable
        from acg_core.execution.ray.batches import RayBatches  # it builds on this module

        if batchable(jobs):  # one Ray task per batch
            return RayBatches(self).run(jobs, emit, stop_when, skip)
        batch = _Batch(uuid.uuid4().hex, list(jobs), list(jobs))
        try:
            while True:
                self._submit(batch, emit, skip)
                if not batch.running:
                    break
                self._step(batch, emit, stop_when, skip)
        except BaseException:
            self._abandon(batch)
            raise
        finally:
            self._board.forget.remote(batch.token)
        return [batch.results[j.key] for j in batch.jobs if j.key in batch.results]

    def _submit(self, batch: _Batch, emit: Callable[[Event], None], skip: Skip | None) -> None:
        while batch.pending and len(batch.running) < self.workers and not batch.stopped:
            job = batch.pending.pop(0)
            if skip is not None and skip(job, batch.finished()):
                continue
            emit(job.started_event())
            ref = self._task.remote(
                job,
                self._prior(batch, job.spec.prior_policy),
                self._board,
                batch.token,
                self.cpus_per_attempt,
                self.attempt_timeout,
            )
            batch.running[ref] = _Running(job, time.monotonic())

    def _prior(self, batch: _Batch, policy: str | None) -> Any:
        """The prior's bytes in the object store: put once per batch and prior."""
        if policy is None:
            return None
        if policy not in batch.priors:
            batch.priors[policy] = self.ray.put(PolicyFiles.read(policy))
        return batch.priors[policy]

    def abort(self) -> None:
        self._aborted.set()

    def _step(
        self,
        batch: _Batch,
        emit: Callable[[Event], None],
        stop_when: Callable[[Attempt], bool] | None,
        skip: Skip | None,
    ) -> None:
        if self._aborted.is_set():
            raise KeyboardInterrupt("another run on this executor was interrupted")
        done, rest = self.ray.wait(list(batch.running), num_returns=1, timeout=_POLL)
        if done and rest:  # and whatever else is ready by now
            done += self.ray.wait(rest, num_returns=len(rest), timeout=0)[0]
        self._drain(batch, emit)
        for ref in done:
            run = batch.running.pop(ref)
            attempt = self._collect(ref, run)
            batch.results[run.job.key] = attempt
            emit(AttemptFinished(attempt))
            if not batch.stopped and stop_when is not None and stop_when(attempt):
                batch.stopped = True
                batch.pending.clear()
                self._stop(batch, list(batch.running))
        if skip is not None and done:
            finished = batch.finished()
            self._stop(batch, [r for r, x in batch.running.items() if skip(x.job, finished)])
        self._enforce(batch)

    def _drain(self, batch: _Batch, emit: Callable[[Event], None]) -> None:
        by_key = {run.job.key: run for run in batch.running.values()}
        for key, kind, value, extra in self.ray.get(self._board.drain.remote(batch.token)):
            run = by_key.get(key)
            if run is None:
                continue
            if kind < 0:  # started (again, after a retry): from now on its clock runs
                self.restarts += run.started is not None
                run.started, run.pid, run.timesteps = time.monotonic(), value, 0
                self.pids[_where(run.job)], self.nodes[_where(run.job)] = value, extra
                continue
            run.timesteps = value
            job = run.job
            emit(
                AttemptProgressed(
                    job.method, job.iteration, job.spec.task, value, job.spec.budget, extra
                )
            )

    def _stop(self, batch: _Batch, refs: list[Any]) -> None:
        """Tell running attempts to stop; :meth:`_enforce` kills them after the grace."""
        now = time.monotonic()
        fresh = [r for r in refs if batch.running[r].stop_at is None]
        for ref in fresh:
            batch.running[ref].stop_at = now
        if fresh:
            self._board.stop.remote(batch.token, [batch.running[r].job.key for r in fresh])

    def _enforce(self, batch: _Batch) -> None:
        """Stop attempts past ``attempt_timeout``; kill stopped ones past the grace."""
        now = time.monotonic()
        timeout = self.attempt_timeout
        if timeout is not None:  # the worker stops itself at the timeout; this is the backstop
            late = [
                ref
                for ref, run in batch.running.items()
                if run.started is not None and now - run.started > timeout and not run.timed_out
            ]
            for ref in late:
                batch.running[ref].timed_out = True
            self._stop(batch, late)
        for ref, run in batch.running.items():
            if run.stop_at is not None and not run.forced and now - run.stop_at > self.cancel_grace:
                run.forced = True
                self.ray.cancel(ref, force=True)

    def _collect(self, ref: Any, run: _Running) -> Attempt:
        """The finished task's attempt, its policy written at the job's ``policy_path``."""
        job = run.job
        self.pids.pop(_where(job), None)
        self.nodes.pop(_where(job), None)
        try:
            attempt, files = self.ray.get(ref)
        except self.ray.exceptions.TaskCancelledError:
            return _stopped(run, self.attempt_timeout)
        except self.ray.exceptions.RayError as exc:  # retries exhausted, object lost, ...
            return _lost(job, exc)
        if run.timed_out and self.attempt_timeout is not None and attempt.error is None:
            attempt = attempt.with_(error=timeout_error(self.attempt_timeout), solved=False)
        if files is not None and attempt.policy is not None:
            # the worker's relative policy path and checksums are the run directory's
            files.write((Path(job.directory) / attempt.policy).parent)
        return attempt

    def _abandon(self, batch: _Batch) -> None:
        """Interrupted (Ctrl-C, an error in a listener): end every running attempt now."""
        batch.pending.clear()
        for ref in batch.running:
            with contextlib.suppress(Exception):
                self.ray.cancel(ref, force=True)


def _where(job: AttemptJob) -> tuple[str, int, str]:
    return job.method, job.iteration, job.spec.task.label


def _probe(address: str) -> None:
    """Raise ``OSError`` unless something listens at ``HOST:PORT``."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        raise ValueError(f"{address!r} is not HOST:PORT")
    with socket.create_connection((host, int(port)), timeout=10):
        pass


def _stopped(run: _Running, timeout: float | None) -> Attempt:
    """An attempt killed after its grace: cancelled (its reported timesteps count as
    speculative) or, past ``attempt_timeout``, an error naming the timeout."""
    error = timeout_error(timeout) if run.timed_out and timeout is not None else None
    return unfinished(run.job, timesteps=run.timesteps, error=error, cancelled=error is None)


def _lost(job: AttemptJob, exc: BaseException) -> Attempt:
    last = (str(exc).strip().splitlines() or [""])[0]
    return unfinished(job, error=f"Ray task failed after its retries: {type(exc).__name__}: {last}")
