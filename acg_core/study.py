"""The paper's study: for each seed, the scratch baseline, the direct baseline and Algorithm 1.

Each seed ``s`` (``run.seed + 0 .. K-1``) gets its own run directory ``DIR/seed-<s>/`` with one
:class:`~acg_core.store.RunStore` holding all three methods, so the direct baseline and the plan
share π₀ and an interrupted study resumes where it stopped: the engine reuses every finished
attempt, and a method whose result is already stored is not run again (its stored wall time
stays what it was). ``DIR/study.json`` (schema ``acg.study/1``) is rewritten after every method
and when the study is interrupted.

The study adds its own events (:class:`StudyStarted`, :class:`MethodStarted`,
:class:`MethodFinished`, :class:`StudyFinished`) to the engine's, so the live view can show
which seed and method are running and estimate the time left.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .components import build_components
from .config import Config
from .engine import Engine
from .errors import ConfigError, StoreError
from .events import AttemptFinished, Event
from .executor import Executor, make_executor
from .plugin.manager import PluginManager
from .store import STORE_FILE, RunStore

__all__ = [
    "Study",
    "STUDY_SCHEMA",
    "STUDY_FILE",
    "STUDY_METHODS",
    "StudyStarted",
    "MethodStarted",
    "MethodFinished",
    "StudyFinished",
    "study_fingerprint",
    "seed_directory",
    "summarise_method",
]

STUDY_SCHEMA = "acg.study/1"
STUDY_FILE = "study.json"
#: the order in which a seed's methods run: the baselines first, as in the paper's figures
STUDY_METHODS = ("scratch", "direct", "plan")
#: The order runs are made in: every seed's Algorithm 1 first, then the direct baselines, then
#: the scratch baselines (by far the most timesteps), so that a study cut short by a session's
#: end has the comparisons that matter most and resumes with the rest.
RUN_ORDER = ("plan", "direct", "scratch")


@dataclass(frozen=True)
class StudyStarted(Event):
    """The study's plan: every (seed, method) run, and those already finished in the store."""

    seeds: tuple[int, ...]
    methods: tuple[str, ...]
    finished: tuple[tuple[int, str], ...]
    tasks: int
    budget: int
    initial_budget: int
    scratch_budget: int
    workers: int
    kind: str = field(init=False, default="study started")


@dataclass(frozen=True)
class MethodStarted(Event):
    seed: int
    method: str
    index: int  # 1-based position among the study's runs
    total: int
    kind: str = field(init=False, default="method started")


@dataclass(frozen=True)
class MethodFinished(Event):
    """A (seed, method) run ended; ``trained`` are the timesteps trained in this session,
    ``reused`` the attempts taken from the store."""

    seed: int
    method: str
    status: str
    seconds: float
    trained: int
    reused: int
    kind: str = field(init=False, default="method finished")


@dataclass(frozen=True)
class StudyFinished(Event):
    status: str  # complete | incomplete
    seconds: float
    kind: str = field(init=False, default="study finished")


def study_fingerprint(config: Config) -> str:
    """A hash of everything that changes results except the seed: every seed of one study
    shares it (each seed's store has its own, seed included)."""
    data = config.to_dict()
    data["run"] = {k: v for k, v in data["run"].items() if k != "seed"}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def seed_directory(directory: str | Path, seed: int) -> Path:
    """``DIR/seed-<s>``: one run directory per seed."""
    return Path(directory) / f"seed-{seed}"


def summarise_method(method: str, result: dict[str, Any] | None) -> dict[str, Any]:
    """What one method achieved on the target, from its stored result (``curriculum.json`` or
    ``<baseline>.json`` content).

    ``target_timesteps`` are the timesteps of the attempt that solved the target (``None``
    when it was not solved: never the budget). ``path_timesteps`` are the timesteps on the way
    to the target — scratch: the target's own; direct: π₀'s plus the target's; plan: the
    curriculum's path — also ``None`` when the target was not solved. ``search_timesteps`` are
    every timestep the method trained (for the baselines: on every task of the space).
    """
    if result is None:
        return {"status": "pending", "target_solved": False, "target_timesteps": None,
                "path_timesteps": None, "search_timesteps": None}
    totals = result.get("totals", {})
    out: dict[str, Any] = {"status": result["status"], "search_timesteps": totals.get("search_timesteps")}
    if method == "plan":
        solved = result["status"] == "solved"
        last = result["curriculum"][-1] if result.get("curriculum") else None
        out.update(target_solved=solved,
                   target_timesteps=last["timesteps"] if solved and last else None,
                   path_timesteps=totals.get("path_timesteps") if solved else None,
                   curriculum=[step["label"] for step in result.get("curriculum", [])])
        return out
    rows = result.get("tasks", [])
    target = next((r for r in rows if r["params"] == result["target"]), None)
    solved = bool(target and target["solved"])
    initial = next((r for r in rows if r["params"] == result["initial"]), None)
    path = None
    if solved:
        path = target["timesteps"] + (initial["timesteps"] if method == "direct" and initial else 0)
    out.update(target_solved=solved, target_timesteps=target["timesteps"] if solved else None,
               path_timesteps=path)
    return out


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
    """

    def __init__(self, config: Config, seeds: int, directory: str | Path, *, resume: bool = False,
                 manager: PluginManager | None = None,
                 listeners: Iterable[Callable[[Event], None]] = (),
                 config_path: str | None = None) -> None:
        if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
            raise ConfigError("must be >= 1", key="--seeds", value=seeds, accepted="an integer >= 1")
        self.config = config
        self.seeds = tuple(config.seed + i for i in range(seeds))
        self.directory = Path(directory)
        self.resume = resume
        self.manager = manager
        self.listeners = list(listeners)
        self.config_path = config_path or config.path
        self.fingerprint = study_fingerprint(config)
        self._record: dict[str, Any] = {}

    # -- the study file --------------------------------------------------------------------------
    @property
    def path(self) -> Path:
        return self.directory / STUDY_FILE

    def _check_directory(self) -> dict[str, Any] | None:
        """Refuse what cannot be continued before anything is written; return the stored
        study record, if any."""
        stored = None
        if self.path.exists():
            try:
                stored = json.loads(self.path.read_text())
            except (OSError, ValueError) as exc:
                raise StoreError(f"{self.path}: not a readable acg study file ({exc})") from None
            if not self.resume:
                raise StoreError(f"{self.directory}: already holds a study; nothing was changed: pass "
                                 "--resume to continue it, or use another --out")
            theirs = stored.get("config", {}).get("fingerprint")
            if theirs != self.fingerprint:
                raise StoreError(f"{self.directory}: holds a study of a different configuration "
                                 f"(fingerprint {theirs}, this config {self.fingerprint}); nothing was "
                                 "changed: use another --out, or the configuration that made it")
        for seed in self.seeds:
            folder = seed_directory(self.directory, seed)
            if (folder / STORE_FILE).exists():
                cfg = self.config.with_overrides(seed=seed)
                for method in STUDY_METHODS:  # the store's own refusals, with its messages
                    RunStore(folder, cfg.fingerprint(), cfg.to_dict(), resume=self.resume,
                             method=method).close()
        return stored

    def _initial_record(self, stored: dict[str, Any] | None) -> dict[str, Any]:
        cfg = self.config
        runs = {r["seed"]: r for r in (stored or {}).get("runs", [])}
        for seed in self.seeds:
            runs.setdefault(seed, {
                "seed": seed, "directory": seed_directory(self.directory, seed).name,
                "fingerprint": cfg.with_overrides(seed=seed).fingerprint(), "wall_seconds": 0.0,
                "methods": {m: {**summarise_method(m, None), "wall_seconds": 0.0} for m in STUDY_METHODS},
            })
        return {
            "schema": STUDY_SCHEMA,
            "status": "running",
            "config": {"path": self.config_path, "fingerprint": self.fingerprint,
                       "first_seed": cfg.seed, "budget": cfg.budget,
                       "initial_budget": cfg.initial_budget, "scratch_budget": cfg.scratch_budget,
                       "threshold": cfg.threshold, "tasks": len(cfg.space.build().tasks)},
            "seeds": sorted(runs),
            "methods": list(STUDY_METHODS),
            "runs": [runs[s] for s in sorted(runs)],
            "totals": {"wall_seconds": 0.0},
        }

    def _write(self) -> None:
        record = self._record
        record["totals"]["wall_seconds"] = round(sum(r["wall_seconds"] for r in record["runs"]), 3)
        record["updated"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        tmp = self.path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(record, indent=2) + "\n")
        tmp.replace(self.path)

    def _run_record(self, seed: int) -> dict[str, Any]:
        return next(r for r in self._record["runs"] if r["seed"] == seed)

    # -- running -------------------------------------------------------------------------------
    def emit(self, event: Event) -> None:
        for listener in self.listeners:
            listener(event)

    def run(self, executor: Executor | None = None) -> dict[str, Any]:
        """Run (or continue) the study; return the content of ``study.json``.

        A ``KeyboardInterrupt`` (or any error) leaves ``study.json`` describing what finished,
        the interrupted method marked ``interrupted``, and propagates.
        """
        stored = self._check_directory()
        self._record = self._initial_record(stored)
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            self._write()
        except OSError as exc:
            raise StoreError(f"{self.directory}: study directory is not writable "
                             f"({exc.strerror or exc}); choose another --out") from None
        started = time.perf_counter()
        owned = executor is None
        executor = executor or make_executor(self.config.workers)
        stores: dict[int, RunStore] = {}
        finished = self._finished_in_stores(stores)
        total = len(self.seeds) * len(STUDY_METHODS)
        cfg = self.config
        self.emit(StudyStarted(self.seeds, STUDY_METHODS, tuple(sorted(finished)),
                               self._record["config"]["tasks"], cfg.budget, cfg.initial_budget,
                               cfg.scratch_budget, executor.workers))
        index = 0
        try:
            for method in RUN_ORDER:
                for seed in self.seeds:
                    index += 1
                    if (seed, method) in finished:
                        continue
                    self._run_one(seed, method, index, total, stores, executor)
            status = "complete"
        except BaseException:
            status = "incomplete"
            raise
        finally:
            self._record["status"] = status
            for store in stores.values():
                store.close()
            if owned:
                executor.close()
            self._write()
            self.emit(StudyFinished(status, time.perf_counter() - started))
        return self._record

    def _store(self, seed: int, stores: dict[int, RunStore]) -> RunStore:
        if seed not in stores:
            cfg = self.config.with_overrides(seed=seed)
            # the refusals were checked in _check_directory, before anything was written
            stores[seed] = RunStore(seed_directory(self.directory, seed), cfg.fingerprint(),
                                    cfg.to_dict(), resume=True)
        return stores[seed]

    def _finished_in_stores(self, stores: dict[int, RunStore]) -> set[tuple[int, str]]:
        """(seed, method) whose result is stored and not ``failed``: not run again."""
        done = set()
        for seed in self.seeds:
            if not (seed_directory(self.directory, seed) / STORE_FILE).exists():
                continue
            store = self._store(seed, stores)
            entry = self._run_record(seed)
            for method in STUDY_METHODS:
                result = store.result(method)
                if result is not None and result["status"] != "failed":
                    done.add((seed, method))
                    entry["methods"][method].update(summarise_method(method, result))
        return done

    def _run_one(self, seed: int, method: str, index: int, total: int,
                 stores: dict[int, RunStore], executor: Executor) -> None:
        cfg = self.config.with_overrides(seed=seed)
        components = build_components(cfg, self.manager)
        store = self._store(seed, stores)
        entry = self._run_record(seed)
        counts = {"trained": 0, "reused": 0}

        def count(event: Event) -> None:
            if isinstance(event, AttemptFinished):
                if event.reused:
                    counts["reused"] += 1
                else:
                    counts["trained"] += event.attempt.timesteps

        self.emit(MethodStarted(seed, method, index, total))
        t0 = time.perf_counter()
        status = "interrupted"
        try:
            engine = Engine(components, store, executor, [count, *self.listeners])
            result = engine.plan() if method == "plan" else engine.baseline(method)
            status = result["status"]
            entry["methods"][method].update(summarise_method(method, result))
        finally:
            seconds = time.perf_counter() - t0
            slot = entry["methods"][method]
            slot["wall_seconds"] = round(slot.get("wall_seconds", 0.0) + seconds, 3)
            if status == "interrupted":
                slot["status"] = "interrupted"
            entry["wall_seconds"] = round(entry["wall_seconds"] + seconds, 3)
            self._write()
        self.emit(MethodFinished(seed, method, status, seconds, counts["trained"], counts["reused"]))

