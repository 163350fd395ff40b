"""Attempts on a Ray cluster (``--executor ray``; ``docs/cluster.md``).

Workers may be other machines, so nothing but Ray travels between them and the driver:

* a job (learner, environment factory, spec) goes as the task's argument; its prior policy
  goes as :class:`~acg_core.execution.ray.policy_files.PolicyFiles` put into the object store once
  per prior and batch (an iteration), not once per attempt;
* the worker runs the attempt through :func:`~acg_core.execution.api.run_job` in a temporary
  directory of its own (:func:`~acg_core.execution.ray.worker.attempt_task`: the prior
  written there from bytes, the policy saved there), and returns the
  :class:`~acg_core.interfaces.Attempt` with the new policy's bytes;
* only the driver writes the run directory: it puts those bytes at the job's ``policy_path``.

Progress and cancellation go through one small actor
(:class:`~acg_core.execution.ray.worker.Board`) placed on the driver's node. A stopped attempt
(the target was solved, the candidate was skipped, or ``attempt_timeout`` passed) is first told
to stop through ``context.cancelled()``; after ``cancel_grace`` seconds it is ended with
``ray.cancel(force=True)``. A worker process or node lost mid-attempt is retried by Ray
(``max_retries``) with the same job, hence the same seed.

Jobs whose learner batches run one Ray task per batch
(:class:`~acg_core.execution.ray.batches.RayBatches`): the executor composes that seam,
handing it the cluster (:class:`~acg_core.execution.ray.cluster.RayCluster`), not itself.
"""

from __future__ import annotations

import contextlib
import logging
import socket
import subprocess
import threading
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acg_core.errors import ConfigError
from acg_core.events import AttemptFinished, Event
from acg_core.execution.api import Executor, Skip, StopWhen, timeout_error, unfinished
from acg_core.execution.batching import batchable
from acg_core.execution.job import AttemptJob
from acg_core.execution.ray.batches import RayBatches, batch_task
from acg_core.execution.ray.cluster import INSTALL, RayCluster, import_ray, lost, start_watchdog
from acg_core.execution.ray.policy_files import PolicyFiles
from acg_core.execution.ray.worker import STARTED, Board, attempt_task
from acg_core.interfaces import Attempt

__all__ = ["INSTALL", "RayExecutor", "import_ray"]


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

    :param address: ``None``: start a local Ray instance (shut down by :meth:`close`; killed
        by a watchdog process when this process dies without closing it, SIGKILL included),
        never a cluster ``ray start`` left running nor ``RAY_ADDRESS``'s;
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
        self._watchdog: subprocess.Popen[bytes] | None = None
        self._owned = self._connect(address, num_cpus)
        if self._owned and address is None:  # a local instance dies with this process
            self._watchdog = start_watchdog()
        try:
            self.workers = self._slots(cpus_per_attempt)
            board = self._make_board()
        except BaseException:
            self.close()
            raise
        options: dict[str, Any] = {
            "num_cpus": cpus_per_attempt,
            "max_retries": max_retries,
            "retry_exceptions": False,
        }
        #: what this executor's runs (and their batches) share: Ray, the board, the tasks
        self.cluster = RayCluster(
            ray=ray,
            board=board,
            attempt_task=ray.remote(attempt_task).options(**options),
            batch_task=ray.remote(batch_task).options(**options),
            aborted=threading.Event(),
            workers=self.workers,
            cpus_per_attempt=cpus_per_attempt,
            attempt_timeout=attempt_timeout,
            cancel_grace=cancel_grace,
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
            # "local": Ray's own default (None) would join a cluster that ``ray start`` left
            # running on this machine (its /tmp/ray/ray_current_cluster) or RAY_ADDRESS's
            ray.init(address="local" if address is None else address, **options)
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
        board = self.ray.remote(Board).options(
            num_cpus=0,
            scheduling_strategy=NodeAffinitySchedulingStrategy(node_id=here, soft=False),
        )
        return board.remote()

    def close(self) -> None:
        if self._owned and self.ray.is_initialized():
            self.ray.shutdown()
        self._owned = False
        if self._watchdog is not None:  # the instance is gone: nothing left to watch
            self._watchdog.terminate()
            self._watchdog.wait()
            self._watchdog = None

    # -- running -----------------------------------------------------------------------------
    def run(
        self,
        jobs: Sequence[AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen = None,
        skip: Skip | None = None,
    ) -> list[Attempt]:
        if batchable(jobs):  # one Ray task per batch
            return RayBatches(self.cluster).run(jobs, emit, stop_when, skip)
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
            self.cluster.forget(batch.token)
        return [batch.results[j.key] for j in batch.jobs if j.key in batch.results]

    def _submit(self, batch: _Batch, emit: Callable[[Event], None], skip: Skip | None) -> None:
        while batch.pending and len(batch.running) < self.workers and not batch.stopped:
            job = batch.pending.pop(0)
            if skip is not None and skip(job, batch.finished()):
                continue
            emit(job.started_event())
            ref = self.cluster.attempt_task.remote(
                job,
                self._prior(batch, job.spec.prior_policy),
                self.cluster.board,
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
        self.cluster.aborted.set()

    def _step(
        self,
        batch: _Batch,
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        done = self.cluster.wait(list(batch.running))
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
        for key, kind, value, extra in self.cluster.messages(batch.token):
            run = by_key.get(key)
            if run is None:
                continue
            if kind == STARTED:  # started (again, after a retry): from now on its clock runs
                self.restarts += run.started is not None
                run.started, run.pid, run.timesteps = time.monotonic(), value, 0
                self.pids[_where(run.job)], self.nodes[_where(run.job)] = value, extra
                continue
            run.timesteps = value
            emit(run.job.progressed(value, extra))

    def _stop(self, batch: _Batch, refs: list[Any]) -> None:
        """Tell running attempts to stop; :meth:`_enforce` kills them after the grace."""
        now = time.monotonic()
        fresh = [r for r in refs if batch.running[r].stop_at is None]
        for ref in fresh:
            batch.running[ref].stop_at = now
        if fresh:
            self.cluster.stop(batch.token, [batch.running[r].job.key for r in fresh])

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
                self.cluster.kill(ref)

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
            return lost(job, exc)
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
                self.cluster.kill(ref)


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
