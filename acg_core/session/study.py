"""The paper's study: for each seed, the scratch baseline, the direct baseline and Algorithm 1.

Each seed ``s`` (``run.seed + 0 .. K-1``) gets its own run directory ``DIR/seed-<s>/`` with one
:class:`~acg_core.storage.store.RunStore` holding all three methods, so the direct baseline and the
plan share π₀ and an interrupted study resumes where it stopped: the engine reuses every finished
attempt, and a method whose result is already stored is not run again (its stored wall time
stays what it was). ``DIR/study.json`` (:class:`~acg_core.results.StudyRecord`, schema
``acg.study/1``) is rewritten after every method and when the study is interrupted.

The study emits its own events (:class:`~acg_core.events.StudyStarted`, ``MethodStarted``,
``MethodFinished``, ``StudyFinished``) beside the engine's, so the live view can show which
seed and method are running and estimate the time left.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait
from dataclasses import replace
from pathlib import Path

from acg_core.config.components import build_components
from acg_core.config.loader import Config
from acg_core.errors import ConfigError, StoreError
from acg_core.events import (
    AttemptFinished,
    Event,
    MethodFinished,
    MethodStarted,
    StudyFinished,
    StudyStarted,
)
from acg_core.execution import Executor, executor_for
from acg_core.files import check_folder
from acg_core.methods import BUILT_IN, RUN_ORDER, STUDY_METHODS, run_order, study_methods
from acg_core.plugin.manager import PluginManager
from acg_core.results import MethodSummary, SeedRecord, StudyRecord, StudySettings, parse_json
from acg_core.results.environment import capture
from acg_core.session.run import (
    GRID_METHODS,
    check,
    check_grid,
    check_libraries,
    evaluate_method,
    open_store,
    run_method,
)
from acg_core.storage.directory import StudyDirectory, study_fingerprint, write_json
from acg_core.storage.lock import RunLock
from acg_core.validate import is_integer

__all__ = ["RUN_ORDER", "STUDY_METHODS", "Study", "parse_methods"]


def _accepted(config: Config | None) -> str:
    names = study_methods(c.method for c in config.curricula) if config else BUILT_IN
    return "a comma-separated list of " + ", ".join(names)


def parse_methods(text: str, config: Config | None = None) -> tuple[str, ...]:
    """``--methods plan,direct`` → the methods, in any order; a name that is neither built in
    nor a curriculum method of ``config`` is refused."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    known = set(BUILT_IN) | {c.method for c in (config.curricula if config else ())}
    for name in names:
        if name not in known:
            raise ConfigError(
                "unknown method", key="--methods", value=text, accepted=_accepted(config)
            )
    return tuple(names)


class Study:
    """Runs the three methods for every seed and keeps ``DIR/study.json`` current.

    :param config: the study's configuration (``run.seed`` is the first seed).
    :param seeds: how many seeds (K ≥ 1): ``run.seed + 0 .. K-1``.
    :param directory: the study directory; each seed's run directory is ``seed-<s>`` in it.
    :param resume: continue a study already in ``directory`` (reusing finished attempts); without
        it an existing study directory is refused and nothing is changed.
    :param manager: the plugin manager (default: the installed plugins).
    :param listeners: called with every engine and study event, after the store.
    :param config_path: recorded in ``study.json`` (default: ``config.path``).
    :param methods: the methods to run now (default: ``[study] methods``, which defaults to
        the three and every curriculum method); the others stay ``pending`` in ``study.json``
        and the study ``incomplete``, to be run later with ``resume``.
    """

    def __init__(
        self,
        config: Config,
        seeds: int,
        directory: str | Path,
        *,
        resume: bool = False,
        manager: PluginManager | None = None,
        listeners: Iterable[Callable[[Event], None]] = (),
        config_path: str | None = None,
        methods: Iterable[str] | None = None,
    ) -> None:
        if not is_integer(seeds) or seeds < 1:
            raise ConfigError(
                "must be >= 1", key="--seeds", value=seeds, accepted="an integer >= 1"
            )
        self.config = config
        self.seeds = tuple(config.seed + i for i in range(seeds))
        self.directory = StudyDirectory(directory)
        self.resume = resume
        self.manager = manager
        self.listeners = list(listeners)
        self.config_path = config_path or config.path
        #: every method of this study, in ``study.json``'s order: the three, then the
        #: configured curriculum methods
        self.all_methods = tuple(
            m
            for m in study_methods(c.method for c in config.curricula)
            if config.space.gridded or m not in GRID_METHODS  # a box without a grid: none
        )
        chosen = config.methods if methods is None else tuple(methods)
        check_grid(config, chosen)  # Algorithm 1 on a box without a grid: named, exit 2
        unknown = [m for m in chosen if m not in self.all_methods]
        if unknown:
            raise ConfigError(
                "unknown method", key="--methods", value=unknown[0], accepted=_accepted(config)
            )
        self.methods = run_order(chosen)
        if not self.methods:
            raise ConfigError(
                "no method chosen", key="--methods", value="", accepted=_accepted(config)
            )
        self.fingerprint = study_fingerprint(config.to_dict())
        self._runs: dict[int, SeedRecord] = {}
        self._status = "running"
        self._lock = threading.RLock()
        #: the study's elapsed wall time in earlier sittings, when this one started, and
        #: whether it has run anything (a sitting that only replays adds nothing)
        self._wall_before = 0.0
        self._sitting: float | None = None
        self._worked = False

    # -- the study file --------------------------------------------------------------------------
    @property
    def path(self) -> Path:
        return self.directory.record

    def _check_directory(self) -> StudyRecord | None:
        """Refuse what cannot be continued before anything is written (a configuration whose
        components cannot be built, curricula included; another study in the directory);
        return the stored study record, if any."""
        check_grid(self.config, self.methods)
        check_libraries(build_components(self.config, self.manager), self.methods)
        stored = None
        if self.path.exists():
            try:
                stored = StudyRecord.from_json(parse_json(self.path.read_text()))
            except (OSError, ValueError, KeyError, TypeError) as exc:
                raise StoreError(f"{self.path}: not a readable acg study file ({exc})") from None
            if not self.resume:
                raise StoreError(
                    f"{self.directory.path}: already holds a study; nothing was "
                    "changed: pass --resume to continue it, or use another --out"
                )
            theirs = stored.config.fingerprint
            if theirs != self.fingerprint:
                raise StoreError(
                    f"{self.directory.path}: holds a study of a different "
                    f"configuration (fingerprint {theirs}, this config "
                    f"{self.fingerprint}); nothing was changed: use another --out, "
                    "or the configuration that made it"
                )
        for seed in self.seeds:
            folder = self.directory.seed(seed)
            check_folder(self.directory.path, folder.path.name)  # a link there: refused
            if folder.exists():
                cfg = self.config.with_overrides(seed=seed)
                for method in self.all_methods:  # the store's own refusals, read only
                    check(cfg, folder, resume=self.resume, method=method)
        return stored

    def _settings(self) -> StudySettings:
        cfg = self.config
        return StudySettings(
            path=self.config_path,
            fingerprint=self.fingerprint,
            first_seed=cfg.seed,
            budget=cfg.budget,
            initial_budget=cfg.initial_budget,
            scratch_budget=cfg.scratch_budget,
            threshold=cfg.threshold,
            tasks=cfg.space.size,
            curriculum_budget=cfg.curriculum_budget if cfg.curricula else None,
        )

    def _initial_runs(self, stored: StudyRecord | None) -> dict[int, SeedRecord]:
        runs = {r.seed: self._with_every_method(r) for r in (stored.runs if stored else ())}
        for seed in self.seeds:
            runs.setdefault(
                seed,
                SeedRecord(
                    seed=seed,
                    directory=self.directory.seed(seed).path.name,
                    fingerprint=self.config.with_overrides(seed=seed).fingerprint(),
                    wall_seconds=0.0,
                    methods={m: MethodSummary.pending() for m in self.all_methods},
                ),
            )
        return dict(sorted(runs.items()))

    def _with_every_method(self, run: SeedRecord) -> SeedRecord:
        """A stored seed's row with a ``pending`` slot for every method it lacks (a curriculum
        method added to a study made without it)."""
        missing = {m: MethodSummary.pending() for m in self.all_methods if m not in run.methods}
        return replace(run, methods={**run.methods, **missing}) if missing else run

    def record(self) -> StudyRecord:
        """``study.json`` as it stands."""
        runs = tuple(self._runs.values())
        return StudyRecord(
            status=self._status,
            config=self._settings(),
            seeds=tuple(self._runs),
            methods=self.all_methods,
            runs=runs,
            wall_seconds=self._wall(),
            updated=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            environment=capture(),
        )

    def _wall(self) -> float:
        """The study's elapsed wall time over its sittings: with seeds at once less than the
        sum of the seeds' (each seed's ``wall_seconds`` is its own methods')."""
        now = time.perf_counter() - self._sitting if self._worked and self._sitting else 0.0
        return round(self._wall_before + now, 3)

    def _write(self) -> None:
        with self._lock:
            write_json(self.path, self.record().to_json())

    def _update(
        self, seed: int, method: str, summary: MethodSummary | None = None, seconds: float = 0.0
    ) -> None:
        """Put a method's summary (and the wall time it took now) into its seed's row."""
        with self._lock:
            self._put(seed, method, summary, seconds)

    def _put(self, seed: int, method: str, summary: MethodSummary | None, seconds: float) -> None:
        run = self._runs[seed]
        slot = run.methods[method]
        if summary is not None:
            slot = slot.updated(summary)
        if seconds:
            slot = replace(slot, wall_seconds=round((slot.wall_seconds or 0.0) + seconds, 3))
        self._runs[seed] = replace(
            run,
            methods={**run.methods, method: slot},
            wall_seconds=round(run.wall_seconds + seconds, 3),
        )

    # -- running -------------------------------------------------------------------------------
    def emit(self, event: Event) -> None:
        with self._lock:  # seeds may run in threads of their own: one event at a time
            for listener in self.listeners:
                listener(event)

    def _engine_events(self, seed: int, method: str) -> Callable[[Event], None]:
        """The listener for one method's engine: its events go to the study's listeners,
        each listener with a ``focus(seed, method)`` told first whose they are (seeds may run
        at once)."""

        def forward(event: Event) -> None:
            with self._lock:
                for listener in self.listeners:
                    focus = getattr(listener, "focus", None)
                    if focus is not None:
                        focus(seed, method)
                    listener(event)

        return forward

    def run(self, executor: Executor | None = None) -> StudyRecord:
        """Run (or continue) the study; return ``study.json``'s record.

        A ``KeyboardInterrupt`` (or any error) leaves ``study.json`` describing what finished,
        the interrupted method marked ``interrupted``, and propagates.
        """
        stored = self._check_directory()
        self._runs = self._initial_runs(stored)
        self._wall_before = stored.wall_seconds if stored else 0.0
        self._status = "running"
        lock = RunLock(self.directory.path)
        try:
            self.directory.path.mkdir(parents=True, exist_ok=True)
            lock.acquire()  # held for the study's lifetime: "running" means someone holds it
            self._write()
        except OSError as exc:
            lock.release()
            raise StoreError(
                f"{self.directory.path}: study directory is not writable "
                f"({exc.strerror or exc}); choose another --out"
            ) from None
        try:
            return self._run_units(executor)
        finally:
            lock.release()

    def _run_units(self, executor: Executor | None) -> StudyRecord:
        started = self._sitting = time.perf_counter()
        self._worked = False
        owned = executor is None
        executor = executor or executor_for(self.config)
        finished = {(s, m) for s, m in self._finished_in_stores() if m in self.methods}
        total = len(self.seeds) * len(self.methods)
        cfg = self.config
        self.emit(
            StudyStarted(
                self.seeds,
                tuple(m for m in self.all_methods if m in self.methods),
                tuple(sorted(finished)),
                self._settings().tasks,
                cfg.budget,
                cfg.initial_budget,
                cfg.scratch_budget,
                executor.workers,
            )
        )
        try:
            units = [(m, s) for m in self.methods for s in self.seeds]
            todo = [
                (index, method, seed)
                for index, (method, seed) in enumerate(units, start=1)
                if (seed, method) not in finished
            ]
            for method, seed in units:  # finished before: evaluated if they were not
                if (seed, method) in finished:
                    self._evaluate(seed, method, executor)
            if executor.concurrent and len(self.seeds) > 1:
                self._run_seeds_at_once(todo, total, executor)
            else:
                for index, method, seed in todo:
                    self._run_one(seed, method, index, total, executor)
            left = {
                m
                for run in self._runs.values()
                for m, v in run.methods.items()
                if v.status == "pending"
            }
            self._status = "incomplete" if left else "complete"
        except BaseException:
            self._status = "incomplete"
            raise
        finally:
            if owned:
                executor.close()
            self._wall_before, self._worked = self._wall(), False  # this sitting's, frozen
            self._write()
            self.emit(StudyFinished(self._status, time.perf_counter() - started))
        return self.record()

    def _run_seeds_at_once(
        self, todo: list[tuple[int, str, int]], total: int, executor: Executor
    ) -> None:
        """Every seed's methods (in order) in a thread of its own, all submitting to the one
        executor (a cluster, or the local process pool of several workers, whose slots the
        seeds share): the results are the same as seed by seed, since every seed has its own
        run directory and its attempts' seeds do not depend on what else runs. When one seed
        ends with an error (Ctrl-C included), :meth:`Executor.abort` stops the others."""
        by_seed: dict[int, list[tuple[int, str]]] = {}
        for index, method, seed in todo:
            by_seed.setdefault(seed, []).append((index, method))

        def one_seed(seed: int) -> None:
            for index, method in by_seed[seed]:
                self._run_one(seed, method, index, total, executor)

        with ThreadPoolExecutor(max_workers=len(by_seed), thread_name_prefix="acg-seed") as pool:
            futures = [pool.submit(one_seed, seed) for seed in by_seed]
            try:
                # the first seed that ends with an error stops the others now, not after the
                # seeds listed before it have finished
                wait(futures, return_when=FIRST_EXCEPTION)
                failed = [f for f in futures if f.done() and f.exception() is not None]
                for future in failed or futures:
                    future.result()
            except BaseException:
                executor.abort()  # the other seeds' engines stop too (their attempts ended)
                wait(futures)
                raise

    def _finished_in_stores(self) -> set[tuple[int, str]]:
        """(seed, method) whose result is stored and not ``failed``: not run again."""
        done: set[tuple[int, str]] = set()
        for seed in self.seeds:
            folder = self.directory.seed(seed)
            if not folder.exists():
                continue
            # the refusals were checked in _check_directory, before anything was written
            store = open_store(self.config.with_overrides(seed=seed), folder, resume=True)
            try:
                for method in self.all_methods:
                    result = store.result(method)
                    if result is not None and result.status != "failed":
                        done.add((seed, method))
                        self._update(seed, method, result.summary())
            finally:
                store.close()
        return done

    def _run_one(self, seed: int, method: str, index: int, total: int, executor: Executor) -> None:
        counts = {"trained": 0, "reused": 0}

        def count(event: Event) -> None:
            if isinstance(event, AttemptFinished):
                if event.reused:
                    counts["reused"] += 1
                else:
                    counts["trained"] += event.attempt.timesteps

        self.emit(MethodStarted(seed, method, index, total))
        self._worked = True
        t0 = time.perf_counter()
        status = "interrupted"
        summary = None
        try:
            result = run_method(
                self.config.with_overrides(seed=seed),
                self.directory.seed(seed),
                method,
                resume=True,
                listeners=[count, self._engine_events(seed, method)],
                executor=executor,
                manager=self.manager,
            )
            status, summary = result.status, result.summary()
        finally:
            seconds = time.perf_counter() - t0
            if status == "interrupted":
                summary = replace(self._runs[seed].methods[method], status="interrupted")
            self._update(seed, method, summary, seconds)
            self._write()
        self.emit(
            MethodFinished(seed, method, status, seconds, counts["trained"], counts["reused"])
        )
        self._evaluate(seed, method, executor)

    def _evaluate(self, seed: int, method: str, executor: Executor) -> None:
        """The held-out test set's evaluations of ``method``'s policies in seed ``seed``'s run
        directory (``[evaluation]``; those stored are not run again)."""
        if self.config.evaluation is None:
            return
        done = evaluate_method(
            self.config.with_overrides(seed=seed),
            self.directory.seed(seed),
            method,
            executor=executor,
            manager=self.manager,
            listeners=[self.emit],
        )
        if done is not None and (done.ran or done.failed):
            self._worked = True
