"""Evaluate a method's stored policies on the held-out test set, through the executor, and
record each evaluation in the run's store as it finishes.

One evaluation is :meth:`Learner.evaluate <acg_core.interfaces.Learner.evaluate>` on an
:class:`~acg_core.interfaces.AttemptSpec` whose ``task`` is the test task, ``prior_policy`` the
stored policy (its SHA-256 checked against the store's,
:meth:`~acg_core.storage.directory.RunDirectory.prior_policy`), ``seed`` =
``derive_seed(run seed, "held-out", task label)`` and ``threshold`` the run's; ``budget`` and
``policy_path`` are unused (evaluate trains nothing and writes no file). The jobs are
:class:`~acg_core.execution.ScreeningJob` s, so every executor runs them as it runs zero-shot
screening (spread over its workers). An evaluation already stored (same
:func:`~acg_core.results.held_out.held_out_key`) is not run again: an interrupted evaluation
resumes with ``--resume``. An evaluation whose learner raised is not stored (logged, and
missing from the report).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from acg_core.config.components import Components
from acg_core.evaluation.policies import PolicyPoint, policy_points
from acg_core.evaluation.testset import HeldOutSet, held_out_set
from acg_core.events import Event, TaskScreened
from acg_core.execution import Executor, ScreeningJob
from acg_core.interfaces import AttemptSpec
from acg_core.results.held_out import HeldOutEvaluation, held_out_key
from acg_core.seeding import derive_seed
from acg_core.storage.store import RunStore

__all__ = ["HeldOutRun", "evaluate_held_out", "held_out_jobs"]

log = logging.getLogger("acg")


@dataclass(frozen=True)
class HeldOutRun:
    """What :func:`evaluate_held_out` did for one method of one run directory.

    :param method: the method.
    :param points: its policies over its training.
    :param tasks: the size of the test set.
    :param stored: evaluations already in the store (not run again).
    :param ran: evaluations run and recorded now.
    :param failed: evaluations whose learner raised (not stored), and the first error.
    """

    method: str
    points: tuple[PolicyPoint, ...]
    tasks: int
    stored: int
    ran: int
    failed: int = 0
    error: str | None = None


def held_out_jobs(
    components: Components,
    store: RunStore,
    method: str,
    points: Sequence[PolicyPoint],
    test_set: HeldOutSet,
    seed: int,
) -> list[tuple[ScreeningJob, PolicyPoint]]:
    """One job per (policy point, test task), in that order, for the evaluations the store
    does not hold yet. A job's ``iteration`` is its index in the list (it finds its point
    again when the executor reports it)."""
    done = store.held_out_keys()
    directory, cfg = store.run_directory, components.config
    unused = str(directory.path / "held-out.unused")
    out: list[tuple[ScreeningJob, PolicyPoint]] = []
    for point in points:
        seeded = [(task, derive_seed(seed, "held-out", task.label)) for task in test_set.tasks]
        todo = [(t, s) for t, s in seeded if held_out_key(method, point.policy, t, s) not in done]
        if not todo:
            continue
        prior = directory.prior_policy(point.policy, point.files)  # checked once per policy
        for task, task_seed in todo:
            spec = AttemptSpec(
                task=task,
                budget=1,
                seed=task_seed,
                threshold=cfg.threshold,
                policy_path=unused,
                prior_policy=prior,
            )
            key = held_out_key(method, point.policy, task, task_seed)
            job = ScreeningJob(
                method, len(out), spec, components.learner, components.env_factory(task), key
            )
            out.append((job, point))
    return out


def evaluate_held_out(
    components: Components,
    store: RunStore,
    executor: Executor,
    method: str,
    *,
    emit: Callable[[HeldOutEvaluation], None] | None = None,
) -> HeldOutRun | None:
    """Evaluate ``method``'s stored policies on the test set of the configuration's
    ``[evaluation]`` (``None``: no table, nothing done), recording each in ``store`` as it
    finishes; ``emit`` is called with each recorded one."""
    evaluation = components.config.evaluation
    if evaluation is None:
        return None
    test_set = held_out_set(evaluation, components.space)
    points = policy_points(store, method, components.space.target)
    seed = components.config.seed
    jobs = held_out_jobs(components, store, method, points, test_set, seed)
    total = len(points) * len(test_set)
    failures: list[str] = []

    def finished(event: Event) -> None:
        if not isinstance(event, TaskScreened):
            return
        s = event.screening
        point = jobs[s.iteration][1]
        if s.error is not None:
            failures.append(s.error)
            return
        e = HeldOutEvaluation(
            method=method,
            timesteps=point.timesteps,
            policy=point.policy,
            task=s.task,
            seed=s.seed,
            mean_return=s.mean_return,
            eval_timesteps=s.eval_timesteps,
            threshold=s.threshold,
            wall_seconds=s.wall_seconds,
        )
        store.record_held_out(e)
        if emit is not None:
            emit(e)

    started = time.perf_counter()
    if jobs:
        executor.evaluate([job for job, _ in jobs], finished)
    if failures:
        log.warning(
            "%s: %d of %d held-out evaluations of '%s' failed (not stored; the first: %s)",
            store.directory,
            len(failures),
            len(jobs),
            method,
            failures[0],
        )
    log.debug("held-out evaluations of %s took %.1f s", method, time.perf_counter() - started)
    return HeldOutRun(
        method,
        points,
        len(test_set),
        total - len(jobs),
        len(jobs) - len(failures),
        len(failures),
        failures[0] if failures else None,
    )
