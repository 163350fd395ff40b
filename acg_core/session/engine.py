"""Algorithm 1 and the two baselines.

The engine knows only the interfaces of :mod:`acg_core.interfaces`: no simulator, no learning
library, no pendulum. It asks the store for attempts already finished (``--resume``), sends the
rest to an executor, turns each iteration's attempts into a decision with the pure functions of
:mod:`acg_core.decision`, and records the decision as events (for the store, the live view and
the log) and as the typed records of :mod:`acg_core.results`.

Algorithm 1 (``docs/algorithm.md``):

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

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import TypeVar

from acg_core.config.components import Components
from acg_core.decision import Bounds, Decision, Outcome, must_attempt, skip_order
from acg_core.errors import StoreError
from acg_core.events import (
    AttemptFinished,
    AttemptsDiscarded,
    Event,
    IterationFinished,
    IterationStarted,
    PriorScreened,
    RunFinished,
    RunStarted,
    ScreeningUnavailable,
    SkipOutlook,
    TaskChosen,
    TaskScreened,
    TasksPruned,
    TasksSkipped,
)
from acg_core.execution import AttemptJob, Executor, SerialExecutor
from acg_core.execution.api import Skip
from acg_core.interfaces import Attempt
from acg_core.methods import INITIAL, Method, is_curriculum
from acg_core.outcomes import CheckedCost, CostError
from acg_core.results import (
    BASELINE_SCHEMA,
    CURRICULUM_SCHEMA,
    AttemptRow,
    BaselineResult,
    BaselineRow,
    Curriculum,
    Execution,
    IterationRecord,
    MethodResult,
    PathStep,
    RunSettings,
    ScreenRow,
    Totals,
)
from acg_core.results.environment import capture
from acg_core.results.screening import Screening
from acg_core.session.jobs import Jobs
from acg_core.session.jobs import stored as find_stored
from acg_core.storage.store import RunStore
from acg_core.task import Task

__all__ = ["BASELINE_SCHEMA", "CURRICULUM_SCHEMA", "METHODS", "Engine"]

METHODS = tuple(m.value for m in (Method.PLAN, Method.SCRATCH, Method.DIRECT))

_R = TypeVar("_R", Curriculum, BaselineResult)


@dataclass
class _Trace:
    """What Algorithm 1 has done so far in one run."""

    started: float = field(default_factory=time.perf_counter)
    path: list[Attempt] = field(default_factory=list)
    attempts: list[Attempt] = field(default_factory=list)
    speculative: list[Attempt] = field(default_factory=list)
    iterations: list[IterationRecord] = field(default_factory=list)
    skipped: int = 0
    skipped_budget: int = 0
    screenings: list[Screening] = field(default_factory=list)


@dataclass
class _Iteration:
    """One iteration's attempts: those the decision sees (``kept``, in attempt order), the
    candidates skipped, and the attempts that ran on skipped candidates before they were."""

    kept: list[Attempt]
    skipped: tuple[Task, ...] = ()
    spent: list[Attempt] = field(default_factory=list)
    screening: tuple[Screening, ...] = ()


class Engine:
    """Runs Algorithm 1 (:meth:`plan`) and the baselines (:meth:`baseline`) for one run
    directory.

    :param components: the run's task space and components.
    :param store: the run directory's store (finished attempts are reused from it).
    :param executor: where attempts run (default: serially in this process).
    :param listeners: called with every event, after the store.
    :param exact_skip: skip candidates that cannot be chosen (``docs/algorithm.md``, "Exact
        skipping"; default: the configuration's ``search.exact_skip``, on unless set off).
    :param screen: evaluate the prior on every candidate before an iteration trains
        (``docs/algorithm.md``, "Zero-shot screening"; default: ``search.screen``).
    """

    def __init__(
        self,
        components: Components,
        store: RunStore,
        executor: Executor | None = None,
        listeners: Iterable[Callable[[Event], None]] = (),
        exact_skip: bool | None = None,
        screen: bool | None = None,
    ) -> None:
        self.c = components
        self.exact_skip = exact_skip if exact_skip is not None else components.config.exact_skip
        #: exact skipping is used: asked for, and sound for the strategy's decisions
        self.skipping = self.exact_skip and components.strategy.skippable
        self.screen = screen if screen is not None else components.config.screen
        #: screening is done: asked for, and the learner offers ``evaluate()``
        self.screening = self.screen and components.learner.evaluates
        self.config = components.config
        self.space = components.space
        self.store = store
        #: the cost plugin, every answer checked (a non-finite one fails the run, named)
        self.cost = CheckedCost(components.cost, components.config.cost.name)
        self.executor = executor or SerialExecutor()
        self.listeners = [store.listener, *listeners]
        self.directory = store.run_directory
        #: every attempt of this run directory is made here
        self.jobs = Jobs(components, self.directory)
        self._reused = 0
        #: attempts and screenings this session ran (not taken from the store)
        self._ran = 0
        #: the method's result as the store had it when this session began
        self._before: MethodResult | None = None

    def run(self, method: str) -> MethodResult:
        """Run ``method`` (``plan``, ``scratch``, ``direct`` or a configured curriculum
        method) and write its result file."""
        if is_curriculum(method):
            return self.curriculum(method)
        if Method.parse(method) is Method.PLAN:
            return self.plan()
        return self.baseline(method)

    # -- plumbing ----------------------------------------------------------------------------
    def emit(self, event: Event) -> None:
        for listener in self.listeners:
            listener(event)

    def _reuse(self, attempt: Attempt, copied: bool) -> None:
        self._reused += 1
        self.emit(AttemptFinished(attempt, reused=True, copied=copied))

    def _run(
        self,
        jobs: Sequence[AttemptJob],
        stop_when: Callable[[Attempt], bool] | None = None,
        bounds: Bounds | None = None,
    ) -> list[Attempt]:
        """Reuse stored attempts, run the others (skipping those ``bounds`` rule out), return
        attempts in job order."""
        stored = {
            job.key: found for job in jobs if (found := find_stored(self.store, job)) is not None
        }
        # target-first: a stored solved first job ends the batch without running anything
        if jobs and jobs[0].key in stored and stop_when and stop_when(stored[jobs[0].key][0]):
            self._reuse(*stored[jobs[0].key])
            return [stored[jobs[0].key][0]]
        for job in jobs:
            if job.key in stored:
                self._reuse(*stored[job.key])
        todo = [job for job in jobs if job.key not in stored]
        skip = self._skip(bounds, [a for a, _ in stored.values()]) if bounds else None
        emit = self._outlook(bounds, todo, [a for a, _ in stored.values()]) if bounds else None
        ran = (
            {a.task: a for a in self.executor.run(todo, emit or self.emit, stop_when, skip)}
            if todo
            else {}
        )
        self._ran += len(ran)
        out = []
        for job in jobs:
            if job.key in stored:
                out.append(stored[job.key][0])
            elif job.spec.task in ran:
                out.append(ran[job.spec.task])
        return out

    def _costs(self, attempts: Iterable[Attempt]) -> dict[Task, float]:
        """The cost of every solved, finished attempt."""
        space = self.space
        return {
            a.task: self.cost.cost(a, a.task, space.target, space)
            for a in attempts
            if a.solved and not a.cancelled and not a.error
        }

    def _skip(self, bounds: Bounds, stored: list[Attempt]) -> Skip:
        def skip(job: AttemptJob, finished: Sequence[Attempt]) -> bool:
            return bounds.skipped(job.spec.task, self._costs([*stored, *finished]))

        return skip

    def _begin(self, method: str) -> None:
        """Note what the store holds of ``method`` before this session adds to it."""
        self._ran = 0
        try:
            self._before = self.store.result(method)
        except StoreError:  # an unreadable result is replaced, as a missing one is written
            self._before = None

    def _first_run(self, result: _R) -> _R:
        """``result`` with the facts of the sessions before this one.

        A replay (``--resume`` on a finished method: nothing ran, every attempt came from the
        store) keeps what the run that made it recorded -- its wall time, its execution (the
        workers, the attempts it copied) and the environment it ran in -- so the result file,
        the store and the report say what the first run did, not how long the replay took.
        A resume that ran attempts again (a method that had failed) adds this session's wall
        time to the recorded one.
        """
        before = self._before
        if not isinstance(before, type(result)):
            return result
        if self._ran == 0:
            totals = replace(result.totals, wall_seconds=before.totals.wall_seconds)
            return replace(
                result, totals=totals, execution=before.execution, environment=before.environment
            )
        wall = round(before.totals.wall_seconds + result.totals.wall_seconds, 3)
        return replace(result, totals=replace(result.totals, wall_seconds=wall))

    def _outlook(
        self, bounds: Bounds, todo: Sequence[AttemptJob], stored: list[Attempt]
    ) -> Callable[[Event], None] | None:
        """The executor's emit, followed by a :class:`SkipOutlook` (what exact skipping knows)
        now and after every attempt that finishes: the live view's ETA leaves out the
        candidates already ruled out."""
        if not todo:
            return None
        finished, method, iteration = list(stored), todo[0].method, todo[0].iteration

        def outlook() -> None:
            try:
                costs = self._costs(finished)
            except CostError:  # raised again by the skip rule, where the run handles it
                return
            self.emit(SkipOutlook(method, iteration, bounds, tuple(costs.items())))

        def emit(event: Event) -> None:
            self.emit(event)
            if isinstance(event, AttemptFinished):
                finished.append(event.attempt)
                outlook()

        outlook()
        return emit

    @staticmethod
    def _failure(attempt: Attempt) -> str:
        last = (attempt.error or "").strip().splitlines()[-1:] or ["unknown error"]
        return f"attempt on {attempt.label} (iteration {attempt.iteration}) raised: {last[0]}"

    def _initial(self, trace: _Trace | None = None) -> tuple[Attempt, str | None]:
        """Learn ``M_0`` from scratch (or take it from the store); the error that ends the
        run, if any."""
        cfg, initial = self.config, self.space.initial
        a0 = self._run([self.jobs.attempt(INITIAL, 0, initial, None, cfg.initial_budget)])[0]
        if trace is not None:
            trace.attempts.append(a0)
        if a0.error:
            return a0, self._failure(a0)
        if not a0.solved:
            return a0, (
                f"the initial task {a0.label} was not solved from scratch within "
                f"run.initial_budget = {cfg.initial_budget} timesteps"
            )
        return a0, None

    # -- Algorithm 1 ---------------------------------------------------------------------------
    def plan(self) -> Curriculum:
        """Run Algorithm 1 and write ``DIR/curriculum.json``; return it."""
        method, space, cfg = Method.PLAN.value, self.space, self.config
        self._begin(method)
        trace = _Trace()
        self.emit(RunStarted(method, space, cfg.seed, cfg.budget, self.executor.workers))
        if self.screen and not self.screening:
            self.emit(ScreeningUnavailable(method, cfg.learner.name))
        self.emit(IterationStarted(method, 0, None, (space.initial,), cfg.initial_budget))
        a0, error = self._initial(trace)
        if error:
            return self._finish_plan(trace, "failed", error)
        self.emit(IterationFinished(method, 0, (a0.task,), ()))
        trace.path.append(a0)
        try:
            return self._iterations(trace, a0)
        except CostError as exc:
            return self._finish_plan(trace, "failed", str(exc))

    def _iterations(self, trace: _Trace, a0: Attempt) -> Curriculum:
        """Algorithm 1's iterations 1, 2, … from π₀, to the end of the run."""
        space, cfg = self.space, self.config
        candidates = tuple(t for t in space.tasks if t != space.initial)
        prior, budget, iteration = a0, cfg.budget, 1
        while True:
            done = self._iterate(iteration, prior, candidates, budget)
            decision = self._decide(done, candidates, budget)
            late = must_attempt(decision, done.skipped, space)
            if late:  # a cost function whose bound does not imply "outside the box"
                done = self._attempt_late(iteration, prior, budget, done, late)
                decision = self._decide(done, candidates, budget)
            self._record(trace, iteration, prior, budget, done, decision)
            if decision.ends_run:
                status, error = _ending(iteration, decision, self._failure)
                return self._finish_plan(trace, status, error)
            if decision.outcome is Outcome.CHOSEN:
                prior = next(a for a in done.kept if a.task == decision.chosen)
                trace.path.append(prior)
            candidates, budget, iteration = decision.candidates, decision.budget, iteration + 1

    def _decide(self, done: _Iteration, candidates: Sequence[Task], budget: int) -> Decision:
        cfg = self.config
        return self.c.strategy.decide(
            done.kept,
            candidates,
            self.space,
            self.cost,
            budget,
            growth=cfg.budget_growth,
            max_budget=cfg.max_budget,
        )

    def _iterate(
        self, iteration: int, prior: Attempt, candidates: Sequence[Task], budget: int
    ) -> _Iteration:
        """Attempt every candidate from ``prior`` (the target first, stopping the rest when it
        is solved), skipping those that cannot be chosen when exact skipping is on."""
        space, target = self.space, self.space.target
        ordered = self.c.strategy.select(candidates, prior.task, space)
        if self.skipping:
            ordered = skip_order(ordered, space)
        self.emit(
            IterationStarted(Method.PLAN.value, iteration, prior.task, tuple(ordered), budget)
        )
        screened = self._screen(iteration, prior, candidates, budget) if self.screening else ()
        jobs = [self.jobs.attempt(Method.PLAN.value, iteration, t, prior, budget) for t in ordered]
        bounds = Bounds.of(ordered, space, self.cost, budget) if self.skipping else None
        results = self._run(jobs, stop_when=lambda a: a.task == target and a.solved, bounds=bounds)
        if bounds is None or (results and results[0].task == target and results[0].solved):
            return _Iteration(results, screening=screened)
        skipped = bounds.skipped_set(self._costs(results))
        return _Iteration(
            [a for a in results if a.task not in skipped],
            skipped,
            [a for a in results if a.task in skipped],
            screened,
        )

    def _screen(
        self, iteration: int, prior: Attempt, candidates: Sequence[Task], budget: int
    ) -> tuple[Screening, ...]:
        """Zero-shot screening: the prior evaluated on every remaining candidate with the
        candidate's own attempt spec (same seed, so the same evaluation the attempt starts
        with), through the executor; evaluations already in the store are reused."""
        started, method = time.perf_counter(), Method.PLAN.value
        jobs = [
            self.jobs.screening(method, iteration, task, prior, budget)
            for task in sorted(candidates, key=self.space.index)
        ]
        stored = {j.key: found for j in jobs if (found := self.store.screening(j.key)) is not None}
        for found in stored.values():
            self.emit(TaskScreened(found, reused=True))
        todo = [j for j in jobs if j.key not in stored]
        ran = self.executor.evaluate(todo, self.emit) if todo else []
        self._ran += len(ran)
        by_key = stored | {j.key: s for j, s in zip(todo, ran, strict=True)}
        screened = tuple(by_key[j.key] for j in jobs)
        wall = time.perf_counter() - started
        self.emit(PriorScreened(method, iteration, prior.task, screened, len(stored), wall))
        return screened

    def _attempt_late(
        self, iteration: int, prior: Attempt, budget: int, done: _Iteration, late: list[Task]
    ) -> _Iteration:
        """Attempt skipped tasks the decision needs after all (see :func:`must_attempt`)."""
        jobs = [self.jobs.attempt(Method.PLAN.value, iteration, t, prior, budget) for t in late]
        ran = {a.task: a for a in self._run(jobs)}
        order = [*(a.task for a in done.kept), *late]
        kept = {a.task: a for a in done.kept} | ran
        return _Iteration(
            [kept[t] for t in order if t in kept],
            tuple(t for t in done.skipped if t not in ran),
            [a for a in done.spent if a.task not in ran],
            done.screening,
        )

    def _record(
        self,
        trace: _Trace,
        iteration: int,
        prior: Attempt,
        budget: int,
        done: _Iteration,
        decision: Decision,
    ) -> None:
        """Turn an iteration's decision into events and its :class:`IterationRecord`."""
        method, space, results = Method.PLAN.value, self.space, done.kept
        traced = results[:1] if decision.outcome is Outcome.COMPLETE else results
        trace.attempts.extend(traced)
        self._record_skipped(trace, iteration, budget, done)
        record = IterationRecord(
            iteration=iteration,
            prior=dict(prior.task.params),
            prior_label=prior.label,
            budget=budget,
            attempts=tuple(AttemptRow.of(a, decision.cost_of(a.task)) for a in traced),
            chosen=dict(decision.chosen.params) if decision.chosen else None,
            chosen_label=decision.chosen.label if decision.chosen else None,
            pruned=tuple(dict(t.params) for t in decision.pruned),
            difficult=tuple(dict(t.params) for t in decision.difficult),
            skipped=tuple(dict(t.params) for t in done.skipped),
            screening=tuple(ScreenRow.of(s) for s in done.screening if s.error is None),
        )
        trace.screenings.extend(s for s in done.screening if s.error is None)
        trace.iterations.append(record)
        if decision.outcome is Outcome.FAILED:
            return
        if decision.outcome is Outcome.COMPLETE:
            if decision.discarded:
                trace.speculative.extend(decision.discarded)
                self.emit(AttemptsDiscarded(method, iteration, decision.discarded))
            self.emit(TaskChosen(method, iteration, space.target, None))
            trace.path.append(results[0])
        elif decision.chosen is not None:
            self.emit(
                TaskChosen(method, iteration, decision.chosen, decision.costs[decision.chosen])
            )
            self.emit(
                TasksPruned(
                    method,
                    iteration,
                    tuple(sorted(decision.solved, key=space.index)),
                    decision.pruned,
                )
            )
        self.emit(IterationFinished(method, iteration, decision.solved, decision.difficult))

    def _record_skipped(self, trace: _Trace, iteration: int, budget: int, done: _Iteration) -> None:
        """Skipped candidates: attempts that ran on them are discarded (their timesteps are
        speculative, like those beside a solved target), the rest is the budget saved."""
        method = Method.PLAN.value
        if done.spent:
            trace.speculative.extend(done.spent)
            self.emit(AttemptsDiscarded(method, iteration, tuple(done.spent)))
        if done.skipped:
            spent = sum(a.timesteps for a in done.spent)
            trace.skipped += len(done.skipped)
            trace.skipped_budget += budget * len(done.skipped) - spent
            self.emit(TasksSkipped(method, iteration, done.skipped))

    def _finish_plan(self, trace: _Trace, status: str, error: str | None) -> Curriculum:
        a = trace.attempts
        result = Curriculum(
            status=status,
            initial=dict(self.space.initial.params),
            target=dict(self.space.target.params),
            curriculum=tuple(
                PathStep(
                    params=dict(s.task.params),
                    label=s.label,
                    timesteps=s.timesteps,
                    policy=self.directory.relative(s.policy),
                )
                for s in trace.path
            ),
            iterations=tuple(trace.iterations),
            totals=Totals(
                path_timesteps=sum(s.timesteps for s in trace.path),
                search_timesteps=sum(x.timesteps for x in a),
                eval_timesteps=sum(x.eval_timesteps for x in a),
                wall_seconds=round(time.perf_counter() - trace.started, 3),
            ),
            execution=Execution(
                workers=self.executor.workers,
                reused_attempts=self._reused,
                speculative_timesteps=sum(x.timesteps for x in trace.speculative),
                skipped_attempts=trace.skipped if self.skipping else None,
                skipped_budget=trace.skipped_budget if self.skipping else None,
                screenings=len(trace.screenings) if self.screening else None,
                screening_eval_timesteps=(
                    sum(s.eval_timesteps for s in trace.screenings) if self.screening else None
                ),
            ),
            config=RunSettings(
                fingerprint=self.store.fingerprint,
                seed=self.config.seed,
                budget=self.config.budget,
                threshold=self.config.threshold,
            ),
            error=error,
            environment=capture(),
        )
        result = self._first_run(result)
        self.directory.write_result(Method.PLAN, result.to_json())
        self.emit(RunFinished(Method.PLAN.value, status, result))
        return result

    # -- baselines -----------------------------------------------------------------------------
    def baseline(self, kind: str) -> BaselineResult:
        """``scratch``: every task from scratch (``scratch_budget``). ``direct``: ``M_0`` from
        scratch, then every other task from π_0 (budget ``B``). Writes ``DIR/KIND.json``."""
        if kind not in (Method.SCRATCH, Method.DIRECT):
            raise ValueError(f"unknown baseline {kind!r}")
        self._begin(kind)
        started = time.perf_counter()
        cfg, space = self.config, self.space
        self.emit(RunStarted(kind, space, cfg.seed, cfg.budget, self.executor.workers))
        if kind == Method.SCRATCH:
            rows, error = self._scratch(), None
        else:
            rows, error = self._direct()
        failed = [a for a in rows if a.error]
        if failed and error is None:
            error = self._failure(failed[0])
        target_row = next((a for a in rows if a.task == space.target), None)
        status = "failed" if error else "solved" if target_row and target_row.solved else "unsolved"
        result = BaselineResult(
            method=kind,
            status=status,
            initial=dict(space.initial.params),
            target=dict(space.target.params),
            tasks=tuple(BaselineRow.of_attempt(a, self.directory.relative(a.policy)) for a in rows),
            totals=Totals(
                search_timesteps=sum(a.timesteps for a in rows),
                eval_timesteps=sum(a.eval_timesteps for a in rows),
                wall_seconds=round(time.perf_counter() - started, 3),
            ),
            execution=Execution(workers=self.executor.workers, reused_attempts=self._reused),
            error=error,
            environment=capture(),
        )
        result = self._first_run(result)
        self.directory.write_result(kind, result.to_json())
        self.emit(RunFinished(kind, status, result))
        return result

    # -- curriculum methods --------------------------------------------------------------------
    def curriculum(self, method: str) -> BaselineResult:
        """Train one agent with the learner for at most ``study.curriculum_budget`` timesteps
        while the curriculum of ``[curricula.<method>]`` chooses every episode's task; it is
        evaluated on the target with the learner's own solve rule. One attempt (on the target,
        from scratch), stored and reused like any other; writes ``DIR/<method>.json``
        (``docs/curricula.md``)."""
        self._begin(method)
        started = time.perf_counter()
        cfg, space = self.config, self.space
        job = self.jobs.curriculum(method)
        self.emit(RunStarted(method, space, cfg.seed, cfg.curriculum_budget, self.executor.workers))
        self.emit(IterationStarted(method, 0, None, (space.target,), cfg.curriculum_budget))
        found = self.store.lookup(job.key)
        if found is not None:
            self._reuse(found, False)
            attempt = found
        else:
            attempt = self.executor.run([job], self.emit)[0]
            self._ran += 1
        error = self._failure(attempt) if attempt.error else None
        status = "failed" if error else "solved" if attempt.solved else "unsolved"
        result = BaselineResult(
            method=method,
            status=status,
            initial=dict(space.initial.params),
            target=dict(space.target.params),
            tasks=(BaselineRow.of_attempt(attempt, self.directory.relative(attempt.policy)),),
            totals=Totals(
                search_timesteps=attempt.timesteps,
                eval_timesteps=attempt.eval_timesteps,
                wall_seconds=round(time.perf_counter() - started, 3),
            ),
            execution=Execution(workers=self.executor.workers, reused_attempts=self._reused),
            error=error,
            environment=capture(),
        )
        result = self._first_run(result)
        self.directory.write_result(method, result.to_json())
        self.emit(RunFinished(method, status, result))
        return result

    def _scratch(self) -> list[Attempt]:
        cfg, space, kind = self.config, self.space, Method.SCRATCH.value
        # a box without a grid has no tasks but its target to train
        tasks = space.grid if cfg.scratch_tasks == "all" and space.grid else (space.target,)
        self.emit(IterationStarted(kind, 0, None, tasks, cfg.scratch_budget))
        return self._run([self.jobs.attempt(kind, 0, t, None, cfg.scratch_budget) for t in tasks])

    def _direct(self) -> tuple[list[Attempt], str | None]:
        cfg, space, kind = self.config, self.space, Method.DIRECT.value
        self.emit(IterationStarted(kind, 0, None, (space.initial,), cfg.initial_budget))
        a0, error = self._initial()
        if error:
            return [a0], error
        others = [t for t in space.tasks if t != space.initial]
        self.emit(IterationStarted(kind, 1, a0.task, tuple(others), cfg.budget))
        return [
            a0,
            *self._run([self.jobs.attempt(kind, 1, t, a0, cfg.budget) for t in others]),
        ], None


def _ending(
    iteration: int, decision: Decision, failure: Callable[[Attempt], str]
) -> tuple[str, str | None]:
    """The run's status and error for a decision that ends it."""
    if decision.outcome is Outcome.COMPLETE:
        return "solved", None
    if decision.outcome is Outcome.FAILED:
        assert decision.failure is not None
        return "failed", failure(decision.failure)
    labels = ", ".join(t.label for t in decision.difficult)
    return "stuck", (
        f"iteration {iteration} solved no task within budget {decision.budget} "
        f"(difficult: {labels})"
    )
