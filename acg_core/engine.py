"""Algorithm 1 and the two baselines.

The engine knows only the interfaces of :mod:`acg_core.interfaces`: no simulator, no learning
library, no pendulum. It asks the store for attempts already finished (``--resume``), sends the
rest to an executor, and emits events for the store, the live view and the log.

Algorithm 1 (DESIGN.md):

1. the task space: ``n`` values per dimension from the initial to the target task;
2. learn ``M_0`` from scratch with ``initial_budget``; not solved → status ``failed``;
3. an iteration with prior π attempts every remaining candidate within budget ``B`` starting
   from π, the target first: if the target is solved the curriculum is complete and the other
   attempts are not started (or are cancelled and discarded);
4. otherwise the solved task of minimum cost is chosen (ties: the first in the space's order);
5. the tasks solved in this iteration and those no longer between the chosen task and the
   target are removed from the candidates; difficult tasks still between stay; the chosen
   task's policy becomes the prior;
6. an iteration that solves nothing ends the run as ``stuck`` — unless ``budget_growth > 1``,
   in which case it is retried with ``B * budget_growth`` while that stays within
   ``max_budget`` (the grown budget then stays for the rest of the run).

Attempt seeds come from (run seed, iteration, task label), not the method. ``M_0``'s attempt
belongs to the method ``initial``, so the plan and the direct baseline share π_0 in one run
directory; the direct baseline's attempts (iteration 1, from π_0) are the same training runs as
Algorithm 1's first iteration, and are copied from the store when the plan made them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from .components import Components
from .events import (
    AttemptFinished,
    AttemptsDiscarded,
    Event,
    IterationFinished,
    IterationStarted,
    RunFinished,
    RunStarted,
    TaskChosen,
    TasksPruned,
)
from .executor import AttemptJob, Executor, SerialExecutor
from .interfaces import Attempt, AttemptSpec
from .seeding import derive_seed
from .store import RunStore, attempt_key
from .task import Task

__all__ = ["Engine", "CURRICULUM_SCHEMA", "BASELINE_SCHEMA", "METHODS"]

CURRICULUM_SCHEMA = "acg.curriculum/1"
BASELINE_SCHEMA = "acg.baseline/1"
METHODS = ("plan", "scratch", "direct")
INITIAL = "initial"


class Engine:
    """Runs Algorithm 1 (:meth:`plan`) and the baselines (:meth:`baseline`) for one run
    directory.

    :param components: the run's task space and components.
    :param store: the run directory's store (finished attempts are reused from it).
    :param executor: where attempts run (default: serially in this process).
    :param listeners: called with every event, after the store.
    """

    def __init__(self, components: Components, store: RunStore, executor: Executor | None = None,
                 listeners: Iterable[Callable[[Event], None]] = ()) -> None:
        self.c = components
        self.config = components.config
        self.space = components.space
        self.store = store
        self.executor = executor or SerialExecutor()
        self.listeners = [store.listener, *listeners]
        self.directory = Path(store.directory)
        self._reused = 0

    # -- plumbing ----------------------------------------------------------------------------
    def emit(self, event: Event) -> None:
        for listener in self.listeners:
            listener(event)

    def _job(self, method: str, iteration: int, task: Task, prior: Attempt | None,
             budget: int) -> AttemptJob:
        # DESIGN.md: the seed comes from (run seed, iteration, task), not the method, so the
        # direct baseline's attempt on a task is the same training run as Algorithm 1's first
        # iteration's, and the scratch baseline's on M_0 is π₀ (common random numbers: the
        # methods' differences are the methods', not the seeds'), and is done once.
        seed = derive_seed(self.config.seed, iteration, task.label)
        prior_task = prior.task if prior else None
        key = attempt_key(method, iteration, task, prior_task, budget, seed)
        folder = self.directory / "policies" / method
        folder.mkdir(parents=True, exist_ok=True)
        spec = AttemptSpec(
            task=task,
            budget=budget,
            seed=seed,
            threshold=self.config.threshold,
            policy_path=str(folder / f"{iteration:02d}-{task.label}-{key[:8]}"),
            prior_policy=prior.policy if prior else None,
            prior_task=prior_task,
        )
        return AttemptJob(method, iteration, spec, self.c.learner, self.c.env_factory(task), key)

    def _run(self, jobs: Sequence[AttemptJob],
             stop_when: Callable[[Attempt], bool] | None = None) -> list[Attempt]:
        """Reuse stored attempts, run the others, return attempts in job order."""
        reused: dict[str, Attempt] = {}
        for job in jobs:
            found = self.store.lookup(job.key)
            if found is None:
                found = self._same_work(job)
            if found is not None:
                reused[job.key] = found
        # target-first: a stored solved first job ends the batch without running anything
        if jobs and jobs[0].key in reused and stop_when and stop_when(reused[jobs[0].key]):
            self._reused += 1
            self.emit(AttemptFinished(reused[jobs[0].key], reused=True))
            return [reused[jobs[0].key]]
        for job in jobs:
            if job.key in reused:
                self._reused += 1
                self.emit(AttemptFinished(reused[job.key], reused=True))
        todo = [job for job in jobs if job.key not in reused]
        ran = {a.task: a for a in self.executor.run(todo, self.emit, stop_when)} if todo else {}
        out = []
        for job in jobs:
            if job.key in reused:
                out.append(reused[job.key])
            elif job.spec.task in ran:
                out.append(ran[job.spec.task])
        return out

    def _same_work(self, job: AttemptJob) -> Attempt | None:
        """The attempt another method made with exactly this job's work, copied into this
        method (and committed as its own), or ``None``."""
        spec = job.spec
        other = self.store.same_work(job.iteration, spec.task, spec.prior_task, spec.budget,
                                     spec.seed, spec.prior_policy)
        if other is None or other.method == job.method:
            return None
        copy = other.with_(method=job.method,
                           info={**other.info, "same_as": {"method": other.method,
                                                           "iteration": other.iteration}})
        self.store.record(copy)
        return copy

    @staticmethod
    def _failure(attempt: Attempt) -> str:
        last = (attempt.error or "").strip().splitlines()[-1:] or ["unknown error"]
        return f"attempt on {attempt.label} (iteration {attempt.iteration}) raised: {last[0]}"

    # -- Algorithm 1 ---------------------------------------------------------------------------
    def plan(self) -> dict[str, Any]:
        """Run Algorithm 1 and write ``DIR/curriculum.json``; return its content."""
        method = "plan"
        started = time.perf_counter()
        space, target = self.space, self.space.target
        cfg = self.config
        self.emit(RunStarted(method, space, cfg.seed, cfg.budget, self.executor.workers))

        attempts_done: list[Attempt] = []
        speculative: list[Attempt] = []
        iterations: list[dict[str, Any]] = []

        def finish(status: str, path: list[Attempt], **extra: Any) -> dict[str, Any]:
            result = self._curriculum(status, path, iterations, attempts_done, speculative,
                                      time.perf_counter() - started, **extra)
            self._write("curriculum.json", result)
            self.emit(RunFinished(method, status, result))
            return result

        # step 2: M_0 from scratch
        self.emit(IterationStarted(method, 0, None, (space.initial,), cfg.initial_budget))
        a0 = self._run([self._job(INITIAL, 0, space.initial, None, cfg.initial_budget)])[0]
        attempts_done.append(a0)
        if a0.error:
            return finish("failed", [], error=self._failure(a0))
        if not a0.solved:
            return finish("failed", [], error=(
                f"the initial task {a0.label} was not solved from scratch within "
                f"run.initial_budget = {cfg.initial_budget} timesteps"))
        self.emit(IterationFinished(method, 0, (a0.task,), ()))

        path = [a0]
        prior = a0
        candidates = [t for t in space.tasks if t != space.initial]
        budget = cfg.budget
        iteration = 1
        while True:
            ordered = [target, *(t for t in candidates if t != target)]
            self.emit(IterationStarted(method, iteration, prior.task, tuple(ordered), budget))
            jobs = [self._job(method, iteration, t, prior, budget) for t in ordered]
            is_target_solved = (lambda a: a.task == target and a.solved)
            results = self._run(jobs, stop_when=is_target_solved)
            failed = [a for a in results if a.error]
            first = results[0]
            record: dict[str, Any] = {"iteration": iteration, "prior": prior.task.params,
                                      "prior_label": prior.label, "budget": budget}
            if first.solved and first.task == target:
                extra = [a for a in results[1:]]
                if extra:
                    speculative.extend(extra)
                    self.emit(AttemptsDiscarded(method, iteration, tuple(extra)))
                attempts_done.append(first)
                record.update(attempts=[self._attempt_row(first, None)], chosen=target.params,
                              chosen_label=target.label, pruned=[], difficult=[])
                iterations.append(record)
                self.emit(TaskChosen(method, iteration, target, math.nan))
                self.emit(IterationFinished(method, iteration, (target,), ()))
                path.append(first)
                return finish("solved", path)
            attempts_done.extend(results)
            if failed:
                record.update(attempts=[self._attempt_row(a, None) for a in results], chosen=None,
                              chosen_label=None, pruned=[], difficult=[])
                iterations.append(record)
                return finish("failed", path, error=self._failure(failed[0]))
            solved = [a for a in results if a.solved]
            difficult = [a for a in results if a.difficult]
            if not solved:
                record.update(attempts=[self._attempt_row(a, None) for a in results], chosen=None,
                              chosen_label=None, pruned=[],
                              difficult=[a.task.params for a in difficult])
                iterations.append(record)
                self.emit(IterationFinished(method, iteration, (), tuple(a.task for a in difficult)))
                grown = math.ceil(budget * cfg.budget_growth)
                if cfg.budget_growth > 1 and grown <= cfg.max_budget:
                    budget = grown
                    iteration += 1
                    continue
                labels = ", ".join(a.label for a in difficult)
                return finish("stuck", path, error=(
                    f"iteration {iteration} solved no task within budget {budget} "
                    f"(difficult: {labels})"))
            costs = {a.task: float(self.c.cost.cost(a, a.task, target, space)) for a in solved}
            chosen = min(solved, key=lambda a: (costs[a.task], space.index(a.task)))
            solved_tasks = {a.task for a in solved}
            not_between = [t for t in candidates if t not in solved_tasks
                           and not space.between(t, chosen.task, target)]
            self.emit(TaskChosen(method, iteration, chosen.task, costs[chosen.task]))
            self.emit(TasksPruned(method, iteration, tuple(sorted(solved_tasks, key=space.index)),
                                  tuple(not_between)))
            self.emit(IterationFinished(method, iteration, tuple(a.task for a in solved),
                                        tuple(a.task for a in difficult)))
            record.update(
                attempts=[self._attempt_row(a, costs.get(a.task)) for a in results],
                chosen=chosen.task.params, chosen_label=chosen.label,
                pruned=[t.params for t in not_between],
                difficult=[a.task.params for a in difficult],
            )
            iterations.append(record)
            removed = solved_tasks | set(not_between)
            candidates = [t for t in candidates if t not in removed]
            path.append(chosen)
            prior = chosen
            iteration += 1
            if target not in candidates:  # pragma: no cover - the target is always between
                return finish("stuck", path, error="the target left the candidates")

    # -- baselines -----------------------------------------------------------------------------
    def baseline(self, kind: str) -> dict[str, Any]:
        """``scratch``: every task from scratch (``scratch_budget``). ``direct``: ``M_0`` from
        scratch, then every other task from π_0 (budget ``B``). Writes ``DIR/KIND.json``."""
        if kind not in ("scratch", "direct"):
            raise ValueError(f"unknown baseline {kind!r}")
        started = time.perf_counter()
        cfg, space = self.config, self.space
        self.emit(RunStarted(kind, space, cfg.seed, cfg.budget, self.executor.workers))
        rows: list[Attempt] = []
        error = None
        if kind == "scratch":
            self.emit(IterationStarted(kind, 0, None, space.tasks, cfg.scratch_budget))
            jobs = [self._job(kind, 0, t, None, cfg.scratch_budget) for t in space.tasks]
            rows = self._run(jobs)
        else:
            self.emit(IterationStarted(kind, 0, None, (space.initial,), cfg.initial_budget))
            a0 = self._run([self._job(INITIAL, 0, space.initial, None, cfg.initial_budget)])[0]
            rows = [a0]
            if a0.error:
                error = self._failure(a0)
            elif not a0.solved:
                error = (f"the initial task {a0.label} was not solved from scratch within "
                         f"run.initial_budget = {cfg.initial_budget} timesteps")
            else:
                others = [t for t in space.tasks if t != space.initial]
                self.emit(IterationStarted(kind, 1, a0.task, tuple(others), cfg.budget))
                rows += self._run([self._job(kind, 1, t, a0, cfg.budget) for t in others])
        failed = [a for a in rows if a.error]
        if failed and error is None:
            error = self._failure(failed[0])
        target_row = next((a for a in rows if a.task == space.target), None)
        status = "failed" if error else ("solved" if target_row and target_row.solved else "unsolved")
        result: dict[str, Any] = {
            "schema": BASELINE_SCHEMA,
            "method": kind,
            "status": status,
            "initial": space.initial.params,
            "target": space.target.params,
            "tasks": [{**self._attempt_row(a, None), "prior": a.prior.params if a.prior else None,
                       "budget": a.budget, "policy": self._rel(a.policy)} for a in rows],
            "totals": {"search_timesteps": sum(a.timesteps for a in rows),
                       "eval_timesteps": sum(a.eval_timesteps for a in rows),
                       "wall_seconds": round(time.perf_counter() - started, 3)},
            "execution": {"workers": self.executor.workers, "reused_attempts": self._reused},
        }
        if error:
            result["error"] = error
        self._write(f"{kind}.json", result)
        self.emit(RunFinished(kind, status, result))
        return result

    # -- output ----------------------------------------------------------------------------------
    def _rel(self, policy: str | None) -> str | None:
        if not policy:
            return None
        try:
            return str(Path(policy).resolve().relative_to(self.directory.resolve()))
        except ValueError:
            return policy

    @staticmethod
    def _attempt_row(a: Attempt, cost: float | None) -> dict[str, Any]:
        return {"params": a.task.params, "label": a.label, "solved": a.solved,
                "timesteps": a.timesteps, "cost": cost, "eval_timesteps": a.eval_timesteps}

    def _curriculum(self, status: str, path: list[Attempt], iterations: list[dict[str, Any]],
                    attempts: list[Attempt], speculative: list[Attempt], wall: float,
                    **extra: Any) -> dict[str, Any]:
        result: dict[str, Any] = {
            "schema": CURRICULUM_SCHEMA,
            "status": status,
            "initial": self.space.initial.params,
            "target": self.space.target.params,
            "curriculum": [{"params": a.task.params, "label": a.label, "timesteps": a.timesteps,
                            "policy": self._rel(a.policy)} for a in path],
            "iterations": iterations,
            "totals": {
                "path_timesteps": sum(a.timesteps for a in path),
                "search_timesteps": sum(a.timesteps for a in attempts),
                "eval_timesteps": sum(a.eval_timesteps for a in attempts),
                "wall_seconds": round(wall, 3),
            },
            "execution": {
                "workers": self.executor.workers,
                "speculative_timesteps": sum(a.timesteps for a in speculative),
                "reused_attempts": self._reused,
            },
            "config": {"fingerprint": self.store.fingerprint, "seed": self.config.seed,
                       "budget": self.config.budget, "threshold": self.config.threshold},
        }
        result.update(extra)
        return result

    def _write(self, name: str, data: dict[str, Any]) -> None:
        import json

        path = self.directory / name
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(data, indent=2, allow_nan=False, default=_nan_to_none) + "\n")
        tmp.replace(path)


def _nan_to_none(value: Any) -> Any:  # pragma: no cover - json's default is for non-floats
    return None
