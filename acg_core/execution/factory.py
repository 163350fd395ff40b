"""The one place that chooses an executor: by ``run.executor`` (``local`` or ``ray``) and
``run.workers``. Ray is imported here only when it is asked for, so the local executors work
without it."""

from __future__ import annotations

from typing import TYPE_CHECKING

from acg_core.errors import ConfigError
from acg_core.execution.api import Executor
from acg_core.execution.local import ProcessExecutor, SerialExecutor

if TYPE_CHECKING:  # pragma: no cover
    from acg_core.config.loader import Config

__all__ = ["executor_for", "make_executor"]


def make_executor(
    workers: int,
    *,
    kind: str = "local",
    ray_address: str | None = None,
    cpus_per_attempt: float = 1.0,
    attempt_timeout: float | None = None,
) -> Executor:
    """``kind = "local"``: :class:`~acg_core.execution.local.SerialExecutor` for one worker,
    :class:`~acg_core.execution.local.ProcessExecutor` for more, or for one when
    ``attempt_timeout`` is set (so that a hung attempt can be killed). ``kind = "ray"``:
    :class:`~acg_core.execution.ray.executor.RayExecutor` (Ray is imported only then; a missing
    ``ray`` is a :class:`~acg_core.errors.ConfigError`)."""
    if kind == "ray":
        from acg_core.execution.ray.executor import RayExecutor  # Ray only when asked for

        return RayExecutor(
            address=ray_address, cpus_per_attempt=cpus_per_attempt, attempt_timeout=attempt_timeout
        )
    if kind != "local":
        raise ConfigError("unknown executor", key="executor", value=kind, accepted="local, ray")
    if workers <= 1 and attempt_timeout is None:
        return SerialExecutor()
    # with a timeout, even one worker: an attempt in this process could not be ended by force
    return ProcessExecutor(max(1, workers), attempt_timeout)


def executor_for(config: Config) -> Executor:
    """The executor ``config``'s ``[run]`` table asks for; what the cluster refuses is a
    :class:`ConfigError` naming the file and the ``run.`` key."""
    try:
        return make_executor(
            config.workers,
            kind=config.executor,
            ray_address=config.ray_address,
            cpus_per_attempt=config.cpus_per_attempt,
            attempt_timeout=config.attempt_timeout,
        )
    except ConfigError as exc:
        raise exc.located(config.path, prefix="run") from None
