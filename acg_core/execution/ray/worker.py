"""What runs on a Ray worker, and the board it talks to the driver through.

* :class:`Board`: a Ray actor on the driver's node: the attempts' messages for the driver
  (started, progress, a batch member finished), stop flags for the workers, both kept per run
  ``token``;
* :class:`RayContext`: an attempt's context in a worker, reporting to and reading the board;
* :func:`attempt_task`: the Ray task of one attempt, run in a temporary directory of the worker
  that mirrors the run directory's layout (:func:`mirrored`, :func:`inside`), so that the
  attempt's relative paths and checksums come out as the driver's own would;
* :func:`watch_raylet`: a worker process (and the board) leaves within a second of its parent,
  the node's raylet: a local Ray instance dies with a driver killed by SIGKILL (Ray's services
  share its fate), and a worker in the middle of a task would notice only a minute later.

The batch's task is in ``acg_core/execution/ray/batches.py``; the driver's side in
``acg_core/execution/ray/executor.py``.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path, PurePosixPath
from typing import Any

from acg_core.execution.api import run_job
from acg_core.execution.job import AttemptJob
from acg_core.execution.ray.policy_files import PolicyFiles
from acg_core.interfaces import Attempt, AttemptSpec
from acg_core.results.environment import THREAD_LIMITS

__all__ = [
    "CHECK",
    "FINISHED",
    "POLL",
    "STARTED",
    "Board",
    "RayContext",
    "attempt_task",
    "inside",
    "limit_task_threads",
    "mirrored",
    "policy_of",
    "watch_raylet",
]

#: seconds between the driver's looks at the cluster (and between a worker's reports)
POLL = 0.1
#: seconds between a worker's looks at its stop flag
CHECK = 0.2
#: a board message's kind: an attempt started (its value: the pid, its extra: the node)
STARTED = -1
#: a board message's kind: a batch's member finished (its extra: the attempt and its files)
FINISHED = 1


#: seconds between a worker's looks at its parent process
_WATCH_INTERVAL = 1.0
_watching = threading.Lock()
_watched: list[int] = []


def watch_raylet() -> None:
    """End this worker process soon after its parent (the raylet that started it) is gone,
    as the local pool's workers do (``acg_core/execution/pool.py``): its parent pid changes
    then. Once per process; a worker whose parent is already init (1) is left alone."""
    with _watching:
        parent = os.getppid()
        if _watched or parent == 1:
            return
        _watched.append(parent)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(_WATCH_INTERVAL)
        os._exit(1)

    threading.Thread(target=watch, name="acg-watch-raylet", daemon=True).start()


class Board:
    """A Ray actor: attempts' progress for the driver, stop flags for the workers. Messages are
    kept per batch ``token`` (one executor may serve several engines at once: a study); each is
    ``(key, kind, value, extra)``, ``kind`` one of :data:`STARTED`, ``0`` (progress: the
    timesteps and the mean return) and :data:`FINISHED`."""

    def __init__(self) -> None:
        watch_raylet()
        self.messages: dict[str, list[tuple[str, int, int, Any]]] = {}
        self.stops: set[tuple[str, str]] = set()

    def started(self, token: str, key: str, pid: int, node: str) -> None:
        self.messages.setdefault(token, []).append((key, STARTED, pid, node))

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

    def ping(self) -> None:
        """Nothing: a caller that waits for it knows every call it made before is applied."""

    def forget(self, token: str) -> None:
        self.messages.pop(token, None)
        self.stops = {s for s in self.stops if s[0] != token}


class RayContext:
    """The attempt's context in a Ray worker: progress to the board (fire and forget, at most
    every :data:`POLL` seconds as in the process pool), its stop flag read at most every
    :data:`CHECK` seconds."""

    def __init__(self, ray: Any, board: Any, token: str, key: str) -> None:
        self.ray, self.board, self.token, self.key = ray, board, token, key
        self._last_report = self._last_check = 0.0
        self._stopped = False

    def report(self, timesteps: int, mean_return: float | None = None) -> None:
        now = time.monotonic()
        if mean_return is None and now - self._last_report < POLL:
            return
        self._last_report = now
        with contextlib.suppress(Exception):  # the driver may be gone: keep training
            self.board.progress.remote(self.token, self.key, int(timesteps), mean_return)

    def flush(self) -> None:
        """Wait until the board has applied this worker's reports. Ray runs an actor's calls
        from one caller in order, but they are fire and forget: without this, the task's
        result can reach the driver before its last evaluations, which the driver then
        drops with the finished attempt."""
        with contextlib.suppress(Exception):  # the driver may be gone
            self.ray.get(self.board.ping.remote(), timeout=30)

    def cancelled(self) -> bool:
        now = time.monotonic()
        if not self._stopped and now - self._last_check >= CHECK:
            self._last_check = now
            with contextlib.suppress(Exception):
                ref = self.board.stopped.remote(self.token, self.key)
                self._stopped = bool(self.ray.get(ref, timeout=30))
        return self._stopped


def limit_task_threads(cpus: float) -> None:
    """torch/BLAS threads = the CPUs the attempt was given."""
    n = str(max(1, int(cpus)))
    for var in THREAD_LIMITS:
        os.environ[var] = n
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(int(n))


@contextlib.contextmanager
def inside(folder: str) -> Iterator[None]:
    """The current directory is ``folder`` for the block's time."""
    before = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(before)


def mirrored(job: AttemptJob, prior: PolicyFiles | None, root: Path) -> AttemptSpec:
    """The job's spec with its paths moved from the driver's run directory to ``root``, the
    prior's bytes written where the run directory holds them."""
    spec, home = job.spec, Path(job.directory)
    policy_path = root / Path(spec.policy_path).relative_to(home)
    policy_path.parent.mkdir(parents=True, exist_ok=True)
    prior_path = None
    if prior is not None and spec.prior_policy is not None:
        prior_path = str(prior.write(root / Path(spec.prior_policy).parent.relative_to(home)))
    return replace(spec, policy_path=str(policy_path), prior_policy=prior_path)


def policy_of(root: Path, attempt: Attempt) -> tuple[Attempt, PolicyFiles | None]:
    """``attempt`` and the bytes of the policy it wrote under ``root`` with every file beside
    it that the attempt recorded (checkpoints); a policy that cannot be read makes the attempt
    an error."""
    if attempt.policy is None:
        return attempt, None
    folder = PurePosixPath(attempt.policy).parent
    beside = [
        PurePosixPath(f.path).name for f in attempt.files if PurePosixPath(f.path).parent == folder
    ]
    try:
        return attempt, PolicyFiles.read(root / attempt.policy, beside)
    except (OSError, ValueError) as exc:
        return attempt.with_(error=f"{type(exc).__name__}: {exc}", solved=False), None


def attempt_task(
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

    watch_raylet()
    limit_task_threads(cpus)
    board.started.remote(token, job.key, os.getpid(), ray.get_runtime_context().get_node_id())
    with tempfile.TemporaryDirectory(prefix="acg-attempt-") as tmp, inside(tmp):
        # a copy of the run directory's layout: the attempt's relative paths and checksums come
        # out as the driver's own would
        root = Path(tmp) / "mirror"
        here = replace(job, spec=mirrored(job, prior, root), directory=str(root))
        context = RayContext(ray, board, token, job.key)
        attempt = run_job(here, context, timeout)
        context.flush()
        return policy_of(root, attempt)
