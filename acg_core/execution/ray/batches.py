"""Batches on Ray: one Ray task per batch, for a learner that offers ``learn_batch``.

:meth:`RayExecutor.run <acg_core.execution.ray.executor.RayExecutor.run>` hands an iteration's jobs
here when their learner batches (:func:`~acg_core.execution.batching.batchable`). They are cut into
batches as on the other executors (:func:`~acg_core.execution.batching.batches_of`), and each batch
runs as one Ray task asking for ``cpus_per_attempt`` CPUs: up to ``workers`` batches at once.
Inside the task the batch runs through :func:`~acg_core.execution.batching.run_batch` in a
temporary directory of the worker, exactly as one attempt does
(:func:`~acg_core.execution.ray.worker.attempt_task`); nothing but Ray travels:

* the members' priors go as :class:`~acg_core.execution.ray.policy_files.PolicyFiles` in the object
store,
  once per prior and call;
* each member, as soon as it finishes, is sent to the board actor with its policy's bytes; the
  driver writes them into the run directory and emits ``AttemptFinished`` then (so the store
  commits it and a batch interrupted mid-way keeps its finished members);
* the target solved, or a member skipped, stops members through their board flags
  (``context.cancelled()``); a batch whose members were all told to stop and that is still
  running ``cancel_grace`` seconds later is ended with ``ray.cancel(force=True)``.

A batch whose worker died is rerun by Ray (``max_retries``) whole, with the same specs: its
members already received are kept, the rerun's copies of them ignored.

This module builds on the batch seam and the cluster handle
(:class:`~acg_core.execution.ray.cluster.RayCluster`) only; the executor composes it.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from acg_core.events import Event
from acg_core.execution.api import Skip, StopWhen, unfinished
from acg_core.execution.batching import BatchRunner, run_batch
from acg_core.execution.job import AttemptJob
from acg_core.execution.ray.cluster import RayCluster, lost
from acg_core.execution.ray.policy_files import PolicyFiles
from acg_core.execution.ray.worker import (
    FINISHED,
    RayContext,
    inside,
    limit_task_threads,
    mirrored,
    policy_of,
    watch_raylet,
)
from acg_core.interfaces import Attempt

__all__ = ["RayBatches", "batch_task"]


def batch_task(
    jobs: list[AttemptJob],
    priors: dict[str, Any],
    board: Any,
    token: str,
    cpus: float,
    timeout: float | None,
) -> list[tuple[Attempt, PolicyFiles | None]]:
    """A Ray task: one batch in a temporary directory of the worker; each member sent to the
    board as it finishes, and all of them returned."""
    import ray

    watch_raylet()
    limit_task_threads(cpus)
    node = ray.get_runtime_context().get_node_id()
    for job in jobs:
        board.started.remote(token, job.key, os.getpid(), node)
    files = {path: ray.get(ref) for path, ref in priors.items()}
    out = []
    with tempfile.TemporaryDirectory(prefix="acg-batch-") as tmp, inside(tmp):
        root = Path(tmp) / "mirror"
        here = [
            replace(
                j,
                spec=mirrored(j, files.get(j.spec.prior_policy or ""), root),
                directory=str(root),
            )
            for j in jobs
        ]
        contexts = [RayContext(ray, board, token, j.key) for j in jobs]
        for job, attempt in run_batch(here, contexts, timeout):
            member = policy_of(root, attempt)
            with contextlib.suppress(Exception):  # the driver may be gone: finish the batch
                board.finished.remote(token, job.key, member)
            out.append(member)
    return out


@dataclass
class _Group:
    """One batch running as one Ray task."""

    jobs: list[AttemptJob]
    started: float | None = None
    timesteps: dict[str, int] = field(default_factory=dict)
    told: set[str] = field(default_factory=set)  # members told to stop
    stop_at: float | None = None  # when the last of its running members was told
    forced: bool = False


class RayBatches(BatchRunner):
    """Batches on the cluster of a :class:`~acg_core.execution.ray.executor.RayExecutor`
    (its :class:`~acg_core.execution.ray.cluster.RayCluster`): one Ray task each, up to
    ``workers`` at once."""

    def __init__(self, cluster: RayCluster) -> None:
        super().__init__(cluster.workers)
        self.cluster = cluster
        self.token = uuid.uuid4().hex
        self.running: dict[Any, _Group] = {}
        self.priors: dict[str, Any] = {}

    def batches(self) -> dict[Any, list[AttemptJob]]:
        return {ref: group.jobs for ref, group in self.running.items()}

    def send(self, batch: list[AttemptJob]) -> None:
        priors = {p: self._prior(p) for p in {j.spec.prior_policy for j in batch} if p is not None}
        c = self.cluster
        ref = c.batch_task.remote(
            batch, priors, c.board, self.token, c.cpus_per_attempt, c.attempt_timeout
        )
        self.running[ref] = _Group(batch)

    def wait(self) -> list[Any]:
        return self.cluster.wait(list(self.running))

    def abort(self, jobs: Sequence[AttemptJob]) -> None:
        for ref in self.running:
            with contextlib.suppress(Exception):
                self.cluster.kill(ref)
        self.close(jobs)

    def close(self, jobs: Sequence[AttemptJob]) -> None:
        self.cluster.forget(self.token)

    def _prior(self, policy: str) -> Any:
        if policy not in self.priors:
            self.priors[policy] = self.cluster.ray.put(PolicyFiles.read(policy))
        return self.priors[policy]

    def _group_of(self, key: str) -> tuple[Any, _Group] | None:
        for ref, group in self.running.items():
            if any(j.key == key for j in group.jobs):
                return ref, group
        return None

    def _received(
        self,
        job: AttemptJob,
        member: tuple[Attempt, PolicyFiles | None],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        """A member and its policy's bytes: the files go into the run directory first."""
        if job.key in self.results:
            return
        attempt, files = member
        if files is not None and attempt.policy is not None:
            # the worker's relative policy path and checksums are the run directory's
            files.write((Path(job.directory) / attempt.policy).parent)
        self.finish(job, attempt, emit, stop_when, skip)

    def stop(self, keys: list[str]) -> None:
        if not keys:
            return
        self.cluster.stop(self.token, keys)
        now = time.monotonic()
        for group in self.running.values():
            group.told.update(k for k in keys if any(j.key == k for j in group.jobs))
            left = {j.key for j in group.jobs if j.key not in self.results}
            if group.stop_at is None and left and left <= group.told:
                group.stop_at = now

    def drain(
        self,
        by_key: dict[str, AttemptJob],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        for key, kind, value, extra in self.cluster.messages(self.token):
            job = by_key.get(key)
            if job is None:
                continue
            found = self._group_of(key)
            if kind < 0:  # started (again, after a retry)
                if found is not None:
                    found[1].started = found[1].started or time.monotonic()
                continue
            if kind == FINISHED:
                self._received(job, extra, emit, stop_when, skip)
                continue
            if key in self.results:
                continue
            if found is not None:
                found[1].timesteps[key] = value
            emit(job.progressed(value, extra))

    def collect(
        self,
        ref: Any,
        pending: list[list[AttemptJob]],
        emit: Callable[[Event], None],
        stop_when: StopWhen,
        skip: Skip | None,
    ) -> None:
        """A batch's task ended: its members not received yet come from its result, or are
        cancelled (it was ended after its grace) or lost (Ray's retries exhausted)."""
        group = self.running[ref]
        ray = self.cluster.ray
        members: dict[str, tuple[Attempt, PolicyFiles | None]] = {}
        try:
            got = ray.get(ref)
            by_task = {a.task: (a, f) for a, f in got}
            members = {j.key: by_task[j.spec.task] for j in group.jobs if j.spec.task in by_task}
        except ray.exceptions.TaskCancelledError:
            for j in group.jobs:
                steps = group.timesteps.get(j.key, 0)
                members[j.key] = (unfinished(j, timesteps=steps, cancelled=True), None)
        except ray.exceptions.RayError as exc:
            members = {j.key: (lost(j, exc), None) for j in group.jobs}
        for job in group.jobs:
            if job.key in members:
                self._received(job, members[job.key], emit, stop_when, skip)
        del self.running[ref]

    def enforce(self) -> None:
        """End batches whose members were all told to stop and that still run after the
        grace (``attempt_timeout`` is each member's own, enforced inside the batch)."""
        now = time.monotonic()
        for ref, group in self.running.items():
            late = group.stop_at is not None and now - group.stop_at > self.cluster.cancel_grace
            if late and not group.forced:
                group.forced = True
                self.cluster.kill(ref)
