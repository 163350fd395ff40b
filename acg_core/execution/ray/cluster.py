"""The driver's handle on a Ray cluster: what :class:`~acg_core.execution.ray.executor.RayExecutor`
and its batches (:class:`~acg_core.execution.ray.batches.RayBatches`) share to run tasks.

:class:`RayCluster` holds Ray itself, the board actor, the remote tasks (one attempt, one
batch) with their options, the abort flag of the executor and its settings, and does the few
things both loops do with them: wait for tasks, end a task, read and write the board. Neither
loop reaches into the other's attributes.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from acg_core.errors import ConfigError
from acg_core.execution.api import unfinished
from acg_core.execution.job import AttemptJob
from acg_core.execution.ray.worker import POLL
from acg_core.interfaces import Attempt

__all__ = ["INSTALL", "RayCluster", "import_ray", "lost", "start_watchdog"]

INSTALL = 'pip install "acg[ray]"  (or: pip install "ray[default]>=2.9")'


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


@dataclass
class RayCluster:
    """What a run on Ray needs from its executor.

    :param ray: the ``ray`` module (connected).
    :param board: the :class:`~acg_core.execution.ray.worker.Board` actor.
    :param attempt_task: the remote :func:`~acg_core.execution.ray.worker.attempt_task`.
    :param batch_task: the remote :func:`~acg_core.execution.ray.batches.batch_task`.
    :param aborted: set by :meth:`RayExecutor.abort`: every run in progress stops.
    """

    ray: Any
    board: Any
    attempt_task: Any
    batch_task: Any
    aborted: threading.Event
    workers: int
    cpus_per_attempt: float
    attempt_timeout: float | None
    cancel_grace: float

    def wait(self, refs: list[Any]) -> list[Any]:
        """Wait up to :data:`~acg_core.execution.ray.worker.POLL` seconds for one of ``refs``
        to end; those that did (and whatever else is ready by then). Raises
        :class:`KeyboardInterrupt` once the executor was aborted."""
        if self.aborted.is_set():
            raise KeyboardInterrupt("another run on this executor was interrupted")
        done, rest = self.ray.wait(refs, num_returns=1, timeout=POLL)
        if done and rest:  # and whatever else is ready by now
            done += self.ray.wait(rest, num_returns=len(rest), timeout=0)[0]
        return list(done)

    def kill(self, ref: Any) -> None:
        """End the task of ``ref`` now."""
        self.ray.cancel(ref, force=True)

    def messages(self, token: str) -> list[tuple[str, int, int, Any]]:
        """The board's messages for the run ``token`` since the last look."""
        return list(self.ray.get(self.board.drain.remote(token)))

    def stop(self, token: str, keys: list[str]) -> None:
        """Raise the board's stop flags of ``keys`` in the run ``token``."""
        self.board.stop.remote(token, keys)

    def forget(self, token: str) -> None:
        """The run ``token`` ended: the board drops its messages and flags."""
        self.board.forget.remote(token)


def start_watchdog() -> subprocess.Popen[bytes]:
    """The watchdog of the local Ray instance this process just started
    (``acg_core/execution/ray/watchdog.py``): a child that kills what is left of the instance
    as soon as this process is gone, SIGKILL included. Stop it (``terminate``) after a clean
    ``ray.shutdown()``."""
    script = Path(__file__).with_name("watchdog.py")
    return subprocess.Popen(
        [sys.executable, "-I", str(script), str(os.getpid())],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


def lost(job: AttemptJob, exc: BaseException) -> Attempt:
    """The attempt of ``job`` whose task failed after Ray's retries (``exc``)."""
    last = (str(exc).strip().splitlines() or [""])[0]
    return unfinished(job, error=f"Ray task failed after its retries: {type(exc).__name__}: {last}")
