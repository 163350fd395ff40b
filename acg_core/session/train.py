"""``acg train``: a found curriculum replayed with new seeds, beside the baselines on its target.

Does the curriculum found with one seed (or learner) still beat direct transfer with others?
For each new seed ``s`` the replay trains

* every curriculum given, in order: its initial task from scratch (``run.initial_budget``), then
  each later task from the previous one's policy within ``run.budget``; a curriculum stops at
  its first task not solved within its budget;
* **direct**: the target from π₀ within ``run.budget`` (π₀ is the same attempt as the
  curricula's first step);
* **scratch**: the target from scratch within ``run.scratch_budget``.

Each attempt's seed is ``derive_seed(s, step, task label)``, the engine's rule with the step as
the iteration: a curriculum's step ``k`` is the attempt Algorithm 1 would make on that task in
iteration ``k`` with run seed ``s``, direct's attempt is the direct baseline's and scratch's the
scratch baseline's. A replay directory::

    train.json            the result (acg.train/1), rewritten as attempts finish
    seed-<s>/run.sqlite   one run store per seed: every attempt, reused on --resume
    seed-<s>/policies/    the policy files

Attempts run in waves (every path's next attempt, over all seeds, through one executor), so
``--workers 2`` keeps two attempts running while the paths are sequential.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acg_core.config.components import Components, build_components, probe_environments
from acg_core.config.loader import Config, parse_recorded
from acg_core.errors import ConfigError, StoreError
from acg_core.events import AttemptFinished, Event
from acg_core.execution import AttemptJob, Executor
from acg_core.files import make_folder
from acg_core.interfaces import Attempt
from acg_core.methods import INITIAL
from acg_core.results import (
    CURRICULUM_SCHEMA,
    Curriculum,
    TrainPath,
    TrainResult,
    TrainSeed,
    TrainSettings,
    TrainSource,
    TrainStep,
    parse_json,
)
from acg_core.results.environment import capture
from acg_core.session.jobs import Jobs
from acg_core.session.jobs import stored as find_stored
from acg_core.session.run import check_libraries, open_store
from acg_core.storage.directory import RunDirectory, study_fingerprint, write_json
from acg_core.storage.identity import AttemptIdentity
from acg_core.storage.store import RunStore
from acg_core.task import Task

__all__ = [
    "DEFAULT_FIRST_SEED",
    "TRAIN_FILE",
    "Replay",
    "Trainer",
    "is_train_directory",
    "load_curriculum",
    "load_train",
    "prepare",
    "stored_config",
]

TRAIN_FILE = "train.json"
#: The first new seed by default: far from the seeds a study numbers from 0.
DEFAULT_FIRST_SEED = 100
DIRECT, SCRATCH = "direct", "scratch"


# -- input ----------------------------------------------------------------------------------------
def load_curriculum(path: str | Path) -> Curriculum:
    """Read a ``curriculum.json``; anything else is a :class:`ConfigError` naming the file."""
    name = str(path)
    accepted = f"a curriculum.json written by acg plan (schema {CURRICULUM_SCHEMA})"
    p = Path(path)
    if not p.is_file():
        raise ConfigError("no such file", file=name, accepted=accepted)
    try:
        data = parse_json(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(f"not readable JSON ({exc})", file=name, accepted=accepted) from None
    schema = data.get("schema") if isinstance(data, dict) else None
    if schema != CURRICULUM_SCHEMA:
        raise ConfigError(
            "not a curriculum", file=name, key="schema", value=schema, accepted=accepted
        )
    try:
        curriculum = Curriculum.from_json(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(
            f"not a readable curriculum ({type(exc).__name__}: {exc})", file=name, accepted=accepted
        ) from None
    if not curriculum.solved or len(curriculum.curriculum) < 1:
        raise ConfigError(
            "the curriculum did not reach its target; only a solved one can be replayed",
            file=name,
            key="status",
            value=curriculum.status,
            accepted="status 'solved'",
        )
    return curriculum


def stored_config(curriculum_path: str | Path) -> Config:
    """The configuration a curriculum was found with: the one recorded in the run store
    beside it."""
    directory = Path(curriculum_path).parent
    store_path = RunDirectory(directory).store
    if not store_path.exists():
        raise ConfigError(
            f"no run store beside it ({store_path}) to take the configuration from",
            file=str(curriculum_path),
            accepted="a curriculum.json in its run directory, or --learner-config CONFIG",
        )
    store = RunStore.read_only(directory)
    try:
        stored = store.config
    finally:
        store.close()
    return parse_recorded(stored, path=str(store_path))


@dataclass(frozen=True)
class Replay:
    """What to replay: the curricula (their sources and tasks) and the configuration."""

    config: Config
    sources: tuple[TrainSource, ...]
    paths: tuple[tuple[Task, ...], ...]

    @property
    def initial(self) -> Task:
        return self.paths[0][0]

    @property
    def target(self) -> Task:
        return self.paths[0][-1]


def _method_names(count: int) -> list[str]:
    return ["curriculum"] if count == 1 else [f"curriculum-{i + 1}" for i in range(count)]


def _check_tasks(path: str, tasks: Sequence[Task], components: Components) -> None:
    space = components.space
    for i, task in enumerate(tasks):
        if task not in space:
            raise ConfigError(
                f"task not in the space of {components.config.path}",
                file=path,
                key=f"curriculum[{i}]",
                value=task.label,
                accepted=f"its tasks ({len(space)}: {space.tasks[0].label} ... "
                f"{space.tasks[-1].label}, values {_values(components)})",
            )


def _values(components: Components) -> str:
    return "; ".join(
        f"{d.name} {', '.join(map(str, d.values))}" for d in components.space.dimensions
    )


def prepare(
    curricula: Sequence[str], config: Config | None = None, manager: Any = None
) -> tuple[Replay, Components]:
    """Read the curricula and the configuration (default: the first curriculum's stored one)
    and check that every task is in its space and that the curricula share initial and target.
    """
    if not curricula:
        raise ConfigError("no curriculum given", accepted="one or more curriculum.json files")
    found = [load_curriculum(p) for p in curricula]
    config = config or stored_config(curricula[0])
    components = build_components(config, manager)
    check_libraries(components)  # a path's steps transfer
    probe_environments(components)
    sources: list[TrainSource] = []
    paths: list[tuple[Task, ...]] = []
    for path, method, c in zip(curricula, _method_names(len(found)), found, strict=True):
        tasks = tuple(Task.of(step.params) for step in c.curriculum)
        _check_tasks(path, tasks, components)
        if paths and (tasks[0], tasks[-1]) != (paths[0][0], paths[0][-1]):
            raise ConfigError(
                "its initial and target tasks differ from the first curriculum's",
                file=path,
                key="curriculum",
                value=f"{tasks[0].label} ... {tasks[-1].label}",
                accepted=f"{paths[0][0].label} ... {paths[0][-1].label}",
            )
        paths.append(tasks)
        sources.append(
            TrainSource(
                path=str(path),
                method=method,
                labels=tuple(t.label for t in tasks),
                found_seed=c.config.seed if c.config else None,
                found_fingerprint=c.config.fingerprint if c.config else None,
            )
        )
    return Replay(config, tuple(sources), tuple(paths)), components


# -- the paths of one seed ------------------------------------------------------------------------
@dataclass(frozen=True)
class _Step:
    """A step of a path: the task, the method its attempt is stored under, the iteration (the
    seed's derivation part) and the budget; the prior is the path's previous step."""

    task: Task
    method: str
    iteration: int
    budget: int
    scratch: bool = False


def _plans(replay: Replay) -> dict[str, tuple[_Step, ...]]:
    """Every method's steps: the curricula, direct and scratch."""
    cfg, initial, target = replay.config, replay.initial, replay.target
    first = _Step(initial, INITIAL, 0, cfg.initial_budget, scratch=True)
    plans = {
        source.method: (
            first,
            *(_Step(t, source.method, k, cfg.budget) for k, t in enumerate(tasks) if k > 0),
        )
        for source, tasks in zip(replay.sources, replay.paths, strict=True)
    }
    plans[DIRECT] = (first, _Step(target, DIRECT, 1, cfg.budget))
    plans[SCRATCH] = (_Step(target, SCRATCH, 0, cfg.scratch_budget, scratch=True),)
    return plans


@dataclass
class _Seed:
    """One seed's store, directory and progress along every path."""

    seed: int
    directory: RunDirectory
    store: RunStore
    jobs: Jobs
    done: dict[str, list[Attempt]] = field(default_factory=dict)

    def job(self, step: _Step, prior: Attempt | None) -> AttemptJob:
        """The step's attempt from ``prior`` (the engine's rule: :class:`Jobs`)."""
        return self.jobs.attempt(step.method, step.iteration, step.task, prior, step.budget)

    def stored(self, job: AttemptJob) -> tuple[Attempt, bool] | None:
        """The job's attempt from the store, or another method's identical one (copied)."""
        return find_stored(self.store, job)

    def step_record(self, attempt: Attempt) -> TrainStep:
        return TrainStep(
            params=dict(attempt.task.params),
            label=attempt.label,
            prior=attempt.prior.label if attempt.prior else None,
            budget=attempt.budget,
            seed=attempt.seed,
            solved=attempt.solved,
            timesteps=attempt.timesteps,
            policy=self.directory.relative(attempt.policy),
        )


def _status(attempts: Sequence[Attempt], planned: int) -> str:
    if any(a.error for a in attempts):
        return "failed"
    if any(not a.solved for a in attempts):
        return "unsolved"
    return "solved" if len(attempts) == planned else "pending"


class Trainer:
    """Replays ``replay`` with ``seeds`` in ``out``.

    :param resume: continue a replay already in ``out`` (its attempts are reused); without it
        a directory holding a replay is refused.
    :param listeners: called with every event (the stores come first).
    """

    def __init__(
        self,
        replay: Replay,
        components: Components,
        out: str | Path,
        seeds: Sequence[int],
        *,
        resume: bool = False,
        config_path: str | None = None,
        listeners: Iterable[Callable[[Event], None]] = (),
    ) -> None:
        self.replay, self.components = replay, components
        self.out = Path(out)
        self.seeds = tuple(seeds)
        self.config_path = config_path
        self.listeners = list(listeners)
        self.plans = _plans(replay)
        self.settings = TrainSettings(
            path=config_path,
            fingerprint=study_fingerprint(replay.config.to_dict()),
            learner=replay.config.learner.name,
            budget=replay.config.budget,
            initial_budget=replay.config.initial_budget,
            scratch_budget=replay.config.scratch_budget,
            threshold=replay.config.threshold,
        )
        self._check_out(resume)
        self._started = time.perf_counter()
        self._seeds: list[_Seed] = []

    @property
    def path(self) -> Path:
        return self.out / TRAIN_FILE

    def _check_out(self, resume: bool) -> None:
        if not self.path.exists():
            return
        if not resume:
            raise StoreError(
                f"{self.out}: already holds a replay ({TRAIN_FILE}); nothing was changed: pass "
                "--resume to continue it, or use another --out"
            )
        old = load_train(self.path)
        same = [s.labels for s in old.sources] == [s.labels for s in self.replay.sources]
        if not same or old.config.fingerprint != self.settings.fingerprint:
            raise StoreError(
                f"{self.out}: holds a replay of other curricula or another configuration "
                f"(fingerprint {old.config.fingerprint}, this one {self.settings.fingerprint}); "
                "nothing was changed: use another --out"
            )

    def _open(self, seed: int) -> _Seed:
        directory = RunDirectory(make_folder(self.out.resolve(), f"seed-{seed}"))
        config = self.replay.config.with_overrides(seed=seed)
        store = open_store(config, directory, resume=True)
        jobs = Jobs(self.components, directory, seed)
        return _Seed(seed, directory, store, jobs, {m: [] for m in self.plans})

    def run(self, executor: Executor) -> TrainResult:
        """Train every path of every seed; write ``train.json`` after each wave."""
        self.out.mkdir(parents=True, exist_ok=True)
        seeds = self._seeds = [self._open(s) for s in self.seeds]
        try:
            self._write(seeds, "running")
            while True:
                wave = self._wave(seeds)
                if not wave:
                    break
                self._run_wave(wave, executor)
            failed = any(
                _status(s.done[m], len(p)) == "failed" for s in seeds for m, p in self.plans.items()
            )
            return self._write(seeds, "failed" if failed else "complete")
        finally:
            for s in seeds:
                s.store.close()

    def _next(self, seed: _Seed, method: str) -> _Step | None:
        done, plan = seed.done[method], self.plans[method]
        if len(done) == len(plan) or any(not a.solved for a in done):
            return None
        return plan[len(done)]

    def _wave(self, seeds: Sequence[_Seed]) -> dict[str, tuple[_Seed, AttemptJob, list[str]]]:
        """Every path's next attempt (by key: paths sharing π₀ share its job); scratch, by far
        the most timesteps, once the other paths are done, so that a replay cut short has the
        comparison that matters most (as ``acg study`` orders its methods)."""
        wave: dict[str, tuple[_Seed, AttemptJob, list[str]]] = {}
        for methods in ([m for m in self.plans if m != SCRATCH], [SCRATCH]):
            self._add_steps(wave, seeds, methods)
            if wave:
                break
        return wave

    def _add_steps(
        self,
        wave: dict[str, tuple[_Seed, AttemptJob, list[str]]],
        seeds: Sequence[_Seed],
        methods: Sequence[str],
    ) -> None:
        for seed in seeds:
            for method in methods:
                step = self._next(seed, method)
                if step is None:
                    continue
                prior = None if step.scratch else seed.done[method][-1]
                job = seed.job(step, prior)
                wave.setdefault(job.key, (seed, job, []))[2].append(method)

    def _run_wave(
        self, wave: Mapping[str, tuple[_Seed, AttemptJob, list[str]]], executor: Executor
    ) -> None:
        """Reuse stored attempts, run the others; each lands on its paths (and ``train.json``
        is rewritten) as it finishes, so an interrupted replay keeps what it trained."""
        landed: set[str] = set()

        def land(attempt: Attempt) -> None:
            key = _key_of(attempt)
            if key in landed:
                return
            landed.add(key)
            seed, _, methods = wave[key]
            for method in methods:
                seed.done[method].append(attempt)
            self._write(self._seeds, "running")

        def emit(event: Event) -> None:
            if isinstance(event, AttemptFinished):
                wave[_key_of(event.attempt)][0].store.listener(event)
            for listener in self.listeners:
                listener(event)
            if isinstance(event, AttemptFinished):
                land(event.attempt)

        todo = []
        for seed, job, _ in wave.values():
            found = seed.stored(job)
            if found is None:
                todo.append(job)
            else:
                emit(AttemptFinished(found[0], reused=True, copied=found[1]))
        for attempt in executor.run(todo, emit) if todo else []:
            land(attempt)

    def _write(self, seeds: Sequence[_Seed], status: str) -> TrainResult:
        runs = tuple(
            TrainSeed(
                seed=s.seed,
                directory=s.directory.path.name,
                paths=tuple(
                    TrainPath(
                        method=m,
                        tasks=tuple(step.task.label for step in plan),
                        steps=tuple(s.step_record(a) for a in s.done[m]),
                        status=_status(s.done[m], len(plan)),
                    )
                    for m, plan in self.plans.items()
                ),
            )
            for s in seeds
        )
        result = TrainResult(
            status=status,
            sources=self.replay.sources,
            config=self.settings,
            seeds=self.seeds,
            runs=runs,
            wall_seconds=round(time.perf_counter() - self._started, 3),
            environment=capture(),
        )
        write_json(self.path, result.to_json())
        return result


def _key_of(a: Attempt) -> str:
    return AttemptIdentity.of(a).key


# -- reading --------------------------------------------------------------------------------------
def load_train(path: str | Path) -> TrainResult:
    """Read a ``train.json``; a file that is not one is a :class:`StoreError`."""
    try:
        return TrainResult.from_json(parse_json(Path(path).read_text(encoding="utf-8")))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise StoreError(f"{path}: not a readable acg train result ({exc})") from None


def is_train_directory(path: str | Path) -> bool:
    """``path`` holds a replay (``train.json``)."""
    return (Path(path) / TRAIN_FILE).is_file()
