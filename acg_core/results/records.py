"""What the engine produces, as typed records: the one place the result schemas are written and
read.

``DIR/curriculum.json`` (:class:`Curriculum`, schema ``acg.curriculum/1``), ``DIR/scratch.json``
and ``DIR/direct.json`` (:class:`BaselineResult`, ``acg.baseline/1``) and ``DIR/study.json``
(:class:`StudyRecord`, ``acg.study/1``) are public: other tools read them. Each record has
``to_json()`` (the exact JSON object, keys in the documented order) and ``from_json()``; no
other module indexes these JSON objects. Fields that older files lack (``eval_timesteps``,
``execution``) read as ``None`` and are left out again when written, so every committed result
file round-trips unchanged.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from acg_core.interfaces import Attempt
from acg_core.results.environment import Environment
from acg_core.results.screening import Screening
from acg_core.task import Task

__all__ = [
    "BASELINE_SCHEMA",
    "CURRICULUM_SCHEMA",
    "STUDY_SCHEMA",
    "TRAIN_SCHEMA",
    "AttemptRow",
    "BaselineResult",
    "BaselineRow",
    "Curriculum",
    "Execution",
    "IterationRecord",
    "MethodResult",
    "MethodSummary",
    "Params",
    "PathStep",
    "RunSettings",
    "ScreenRow",
    "SeedRecord",
    "StudyRecord",
    "StudySettings",
    "Totals",
    "TrainPath",
    "TrainResult",
    "TrainSeed",
    "TrainSettings",
    "TrainSource",
    "TrainStep",
    "result_from_json",
]

CURRICULUM_SCHEMA = "acg.curriculum/1"
BASELINE_SCHEMA = "acg.baseline/1"
STUDY_SCHEMA = "acg.study/1"

#: A task as the JSON files write it: parameter name → value, in the space's dimension order.
Params = Mapping[str, float]


def _environment(d: Mapping[str, Any]) -> Environment | None:
    env = d.get("environment")
    return Environment.from_json(env) if env else None


def _params(task: Task | None) -> dict[str, float] | None:
    return dict(task.params) if task is not None else None


def _put(out: dict[str, Any], key: str, value: Any) -> None:
    """Add an optional field: older files lack it, and a record read from one writes none."""
    if value is not None:
        out[key] = value


# -- rows ---------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class AttemptRow:
    """One attempt of an iteration: ``cost`` is the cost function's value for a solved task of
    an iteration that chose one, else ``None``."""

    params: Params
    label: str
    solved: bool
    timesteps: int
    cost: float | None = None
    eval_timesteps: int | None = None

    @classmethod
    def of(cls, attempt: Attempt, cost: float | None = None) -> AttemptRow:
        return cls(
            params=dict(attempt.task.params),
            label=attempt.label,
            solved=attempt.solved,
            timesteps=attempt.timesteps,
            cost=cost,
            eval_timesteps=attempt.eval_timesteps,
        )

    def _fields(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "params": dict(self.params),
            "label": self.label,
            "solved": self.solved,
            "timesteps": self.timesteps,
            "cost": self.cost,
        }
        _put(out, "eval_timesteps", self.eval_timesteps)
        return out

    def to_json(self) -> dict[str, Any]:
        return self._fields()

    @staticmethod
    def _read(d: Mapping[str, Any]) -> dict[str, Any]:
        return {
            "params": dict(d["params"]),
            "label": d["label"],
            "solved": bool(d["solved"]),
            "timesteps": int(d["timesteps"]),
            "cost": d.get("cost"),
            "eval_timesteps": d.get("eval_timesteps"),
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> AttemptRow:
        return cls(**cls._read(d))


@dataclass(frozen=True, kw_only=True)
class BaselineRow(AttemptRow):
    """A baseline's attempt on one task, with its prior (``None``: from scratch), budget and
    policy file (relative to the run directory)."""

    prior: Params | None
    budget: int
    policy: str | None

    @classmethod
    def of_attempt(cls, attempt: Attempt, policy: str | None) -> BaselineRow:
        row = AttemptRow.of(attempt)
        return cls(
            **row._fields(), prior=_params(attempt.prior), budget=attempt.budget, policy=policy
        )

    def to_json(self) -> dict[str, Any]:
        prior = dict(self.prior) if self.prior is not None else None
        return {**self._fields(), "prior": prior, "budget": self.budget, "policy": self.policy}

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> BaselineRow:
        prior = d.get("prior")
        return cls(
            **AttemptRow._read(d),
            prior=dict(prior) if prior is not None else None,
            budget=int(d["budget"]),
            policy=d.get("policy"),
        )


@dataclass(frozen=True, kw_only=True)
class ScreenRow:
    """The prior's zero-shot return on one candidate, measured before the iteration trained
    (``[search] screen``)."""

    params: Params
    label: str
    mean_return: float

    @classmethod
    def of(cls, screening: Screening) -> ScreenRow:
        return cls(
            params=dict(screening.task.params),
            label=screening.label,
            mean_return=screening.mean_return,
        )

    def to_json(self) -> dict[str, Any]:
        return {"params": dict(self.params), "label": self.label, "return": self.mean_return}

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> ScreenRow:
        return cls(params=dict(d["params"]), label=d["label"], mean_return=float(d["return"]))


@dataclass(frozen=True, kw_only=True)
class IterationRecord:
    """One iteration of Algorithm 1: its prior and budget, its attempts, and the decision."""

    iteration: int
    prior: Params
    prior_label: str
    budget: int
    attempts: tuple[AttemptRow, ...]
    chosen: Params | None = None
    chosen_label: str | None = None
    pruned: tuple[Params, ...] = ()
    difficult: tuple[Params, ...] = ()
    #: candidates not attempted (or stopped) because they could not be chosen; written only
    #: when there are some
    skipped: tuple[Params, ...] = ()
    #: the prior's zero-shot return on each candidate, in the space's order; written only with
    #: screening on
    screening: tuple[ScreenRow, ...] = ()

    def to_json(self) -> dict[str, Any]:
        out = {
            "iteration": self.iteration,
            "prior": dict(self.prior),
            "prior_label": self.prior_label,
            "budget": self.budget,
            "attempts": [a.to_json() for a in self.attempts],
            "chosen": dict(self.chosen) if self.chosen is not None else None,
            "chosen_label": self.chosen_label,
            "pruned": [dict(p) for p in self.pruned],
            "difficult": [dict(p) for p in self.difficult],
        }
        if self.skipped:
            out["skipped"] = [dict(p) for p in self.skipped]
        if self.screening:
            out["screening"] = [r.to_json() for r in self.screening]
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> IterationRecord:
        chosen = d.get("chosen")
        return cls(
            iteration=int(d["iteration"]),
            prior=dict(d["prior"]),
            prior_label=d["prior_label"],
            budget=int(d["budget"]),
            attempts=tuple(AttemptRow.from_json(a) for a in d["attempts"]),
            chosen=dict(chosen) if chosen is not None else None,
            chosen_label=d.get("chosen_label"),
            pruned=tuple(dict(p) for p in d.get("pruned", [])),
            difficult=tuple(dict(p) for p in d.get("difficult", [])),
            skipped=tuple(dict(p) for p in d.get("skipped", [])),
            screening=tuple(ScreenRow.from_json(r) for r in d.get("screening", [])),
        )

    def solved_labels(self) -> list[str]:
        return [a.label for a in self.attempts if a.solved]


@dataclass(frozen=True, kw_only=True)
class PathStep:
    """One task of the curriculum: the attempt whose policy was transferred onward."""

    params: Params
    label: str
    timesteps: int
    policy: str | None

    def to_json(self) -> dict[str, Any]:
        return {
            "params": dict(self.params),
            "label": self.label,
            "timesteps": self.timesteps,
            "policy": self.policy,
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> PathStep:
        return cls(
            params=dict(d["params"]),
            label=d["label"],
            timesteps=int(d["timesteps"]),
            policy=d.get("policy"),
        )


# -- totals, execution, settings ------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Totals:
    """Timesteps of a method: ``path_timesteps`` (Algorithm 1 only) are those on the way to the
    target, ``search_timesteps`` every training timestep, ``eval_timesteps`` those spent
    evaluating."""

    search_timesteps: int
    wall_seconds: float
    path_timesteps: int | None = None
    eval_timesteps: int | None = None

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        _put(out, "path_timesteps", self.path_timesteps)
        out["search_timesteps"] = self.search_timesteps
        _put(out, "eval_timesteps", self.eval_timesteps)
        out["wall_seconds"] = self.wall_seconds
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> Totals:
        return cls(
            search_timesteps=int(d["search_timesteps"]),
            wall_seconds=float(d["wall_seconds"]),
            path_timesteps=d.get("path_timesteps"),
            eval_timesteps=d.get("eval_timesteps"),
        )


@dataclass(frozen=True, kw_only=True)
class Execution:
    """How a method ran, which does not change its result: workers, attempts taken from the
    store, and (Algorithm 1) timesteps of attempts that ran in parallel and were discarded
    (beside a solved target, or skipped after they had started); with exact skipping on, the
    candidates skipped and the budget they were not given (the most skipping saved); with
    screening on, the evaluations it made and their environment steps (not in ``totals``)."""

    workers: int
    reused_attempts: int
    speculative_timesteps: int | None = None
    skipped_attempts: int | None = None
    skipped_budget: int | None = None
    screenings: int | None = None
    screening_eval_timesteps: int | None = None

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"workers": self.workers}
        _put(out, "speculative_timesteps", self.speculative_timesteps)
        out["reused_attempts"] = self.reused_attempts
        _put(out, "skipped_attempts", self.skipped_attempts)
        _put(out, "skipped_budget", self.skipped_budget)
        _put(out, "screenings", self.screenings)
        _put(out, "screening_eval_timesteps", self.screening_eval_timesteps)
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> Execution:
        return cls(
            workers=int(d["workers"]),
            reused_attempts=int(d["reused_attempts"]),
            speculative_timesteps=d.get("speculative_timesteps"),
            skipped_attempts=d.get("skipped_attempts"),
            skipped_budget=d.get("skipped_budget"),
            screenings=d.get("screenings"),
            screening_eval_timesteps=d.get("screening_eval_timesteps"),
        )


@dataclass(frozen=True, kw_only=True)
class RunSettings:
    """The numbers of the configuration a curriculum was found with."""

    fingerprint: str
    seed: int
    budget: int
    threshold: float

    def to_json(self) -> dict[str, Any]:
        return {
            "fingerprint": self.fingerprint,
            "seed": self.seed,
            "budget": self.budget,
            "threshold": self.threshold,
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> RunSettings:
        return cls(
            fingerprint=d["fingerprint"],
            seed=int(d["seed"]),
            budget=int(d["budget"]),
            threshold=float(d["threshold"]),
        )


# -- the methods' results -------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class MethodSummary:
    """What one method achieved on the target (a row of ``study.json``).

    ``target_timesteps`` are those of the attempt that solved the target (``None`` when it was
    not solved: never the budget); ``path_timesteps`` those on the way to it — scratch: the
    target's own; direct: π₀'s plus the target's; plan: the curriculum's path — also ``None``
    when not solved; ``search_timesteps`` every timestep the method trained.
    """

    status: str
    target_solved: bool = False
    target_timesteps: int | None = None
    path_timesteps: int | None = None
    search_timesteps: int | None = None
    wall_seconds: float | None = None
    curriculum: tuple[str, ...] | None = None

    @classmethod
    def pending(cls) -> MethodSummary:
        return cls(status="pending", wall_seconds=0.0)

    def updated(self, other: MethodSummary) -> MethodSummary:
        """This row with ``other``'s result (its own wall time kept)."""
        return replace(other, wall_seconds=self.wall_seconds)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "status": self.status,
            "target_solved": self.target_solved,
            "target_timesteps": self.target_timesteps,
            "path_timesteps": self.path_timesteps,
            "search_timesteps": self.search_timesteps,
        }
        _put(out, "wall_seconds", self.wall_seconds)
        if self.curriculum is not None:
            out["curriculum"] = list(self.curriculum)
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> MethodSummary:
        curriculum = d.get("curriculum")
        return cls(
            status=d["status"],
            target_solved=bool(d.get("target_solved", False)),
            target_timesteps=d.get("target_timesteps"),
            path_timesteps=d.get("path_timesteps"),
            search_timesteps=d.get("search_timesteps"),
            wall_seconds=d.get("wall_seconds"),
            curriculum=tuple(curriculum) if curriculum is not None else None,
        )


@dataclass(frozen=True, kw_only=True)
class Curriculum:
    """``DIR/curriculum.json``: Algorithm 1's result (``status``: solved, stuck or failed)."""

    status: str
    initial: Params
    target: Params
    curriculum: tuple[PathStep, ...]
    iterations: tuple[IterationRecord, ...]
    totals: Totals
    execution: Execution | None = None
    config: RunSettings | None = None
    error: str | None = None
    environment: Environment | None = None
    schema: str = CURRICULUM_SCHEMA

    method = "plan"

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    @property
    def labels(self) -> list[str]:
        return [step.label for step in self.curriculum]

    def summary(self) -> MethodSummary:
        last = self.curriculum[-1] if self.curriculum else None
        return MethodSummary(
            status=self.status,
            search_timesteps=self.totals.search_timesteps,
            target_solved=self.solved,
            target_timesteps=last.timesteps if self.solved and last else None,
            path_timesteps=self.totals.path_timesteps if self.solved else None,
            curriculum=tuple(self.labels),
        )

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "schema": self.schema,
            "status": self.status,
            "initial": dict(self.initial),
            "target": dict(self.target),
            "curriculum": [s.to_json() for s in self.curriculum],
            "iterations": [i.to_json() for i in self.iterations],
            "totals": self.totals.to_json(),
        }
        _put(out, "execution", self.execution.to_json() if self.execution else None)
        _put(out, "config", self.config.to_json() if self.config else None)
        _put(out, "error", self.error)
        _put(out, "environment", self.environment.to_json() if self.environment else None)
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> Curriculum:
        execution, config = d.get("execution"), d.get("config")
        return cls(
            schema=d["schema"],
            status=d["status"],
            initial=dict(d["initial"]),
            target=dict(d["target"]),
            curriculum=tuple(PathStep.from_json(s) for s in d["curriculum"]),
            iterations=tuple(IterationRecord.from_json(i) for i in d["iterations"]),
            totals=Totals.from_json(d["totals"]),
            execution=Execution.from_json(execution) if execution else None,
            config=RunSettings.from_json(config) if config else None,
            error=d.get("error"),
            environment=_environment(d),
        )


@dataclass(frozen=True, kw_only=True)
class BaselineResult:
    """``DIR/scratch.json`` or ``DIR/direct.json``: a baseline's attempt on every task
    (``status``: solved or unsolved — the target's — or failed)."""

    method: str
    status: str
    initial: Params
    target: Params
    tasks: tuple[BaselineRow, ...]
    totals: Totals
    execution: Execution | None = None
    error: str | None = None
    environment: Environment | None = None
    schema: str = BASELINE_SCHEMA

    def row(self, params: Params) -> BaselineRow | None:
        return next((r for r in self.tasks if dict(r.params) == dict(params)), None)

    @property
    def target_row(self) -> BaselineRow | None:
        return self.row(self.target)

    @property
    def initial_row(self) -> BaselineRow | None:
        return self.row(self.initial)

    @property
    def solved_count(self) -> int:
        return sum(1 for r in self.tasks if r.solved)

    def summary(self) -> MethodSummary:
        target = self.target_row
        solved = bool(target and target.solved)
        path = None
        if target is not None and solved:
            initial = self.initial_row
            path = target.timesteps + (
                initial.timesteps if self.method == "direct" and initial else 0
            )
        return MethodSummary(
            status=self.status,
            search_timesteps=self.totals.search_timesteps,
            target_solved=solved,
            target_timesteps=target.timesteps if target and solved else None,
            path_timesteps=path,
        )

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "schema": self.schema,
            "method": self.method,
            "status": self.status,
            "initial": dict(self.initial),
            "target": dict(self.target),
            "tasks": [t.to_json() for t in self.tasks],
            "totals": self.totals.to_json(),
        }
        _put(out, "execution", self.execution.to_json() if self.execution else None)
        _put(out, "error", self.error)
        _put(out, "environment", self.environment.to_json() if self.environment else None)
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> BaselineResult:
        execution = d.get("execution")
        return cls(
            schema=d["schema"],
            method=d["method"],
            status=d["status"],
            initial=dict(d["initial"]),
            target=dict(d["target"]),
            tasks=tuple(BaselineRow.from_json(t) for t in d["tasks"]),
            totals=Totals.from_json(d["totals"]),
            execution=Execution.from_json(execution) if execution else None,
            error=d.get("error"),
            environment=_environment(d),
        )


#: What a method writes: Algorithm 1's curriculum or a baseline's result.
MethodResult = Curriculum | BaselineResult


def result_from_json(d: Mapping[str, Any]) -> MethodResult:
    """A stored result of either schema."""
    if d.get("schema") == CURRICULUM_SCHEMA:
        return Curriculum.from_json(d)
    if d.get("schema") == BASELINE_SCHEMA:
        return BaselineResult.from_json(d)
    raise ValueError(
        f"not an acg result (schema {d.get('schema')!r}; accepted: "
        f"{CURRICULUM_SCHEMA}, {BASELINE_SCHEMA})"
    )


# -- the study ------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class SeedRecord:
    """One seed of a study: its run directory and each method's summary."""

    seed: int
    directory: str
    fingerprint: str
    wall_seconds: float
    methods: Mapping[str, MethodSummary]

    def to_json(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "directory": self.directory,
            "fingerprint": self.fingerprint,
            "wall_seconds": self.wall_seconds,
            "methods": {m: s.to_json() for m, s in self.methods.items()},
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> SeedRecord:
        return cls(
            seed=int(d["seed"]),
            directory=d["directory"],
            fingerprint=d["fingerprint"],
            wall_seconds=float(d["wall_seconds"]),
            methods={m: MethodSummary.from_json(s) for m, s in d["methods"].items()},
        )


@dataclass(frozen=True, kw_only=True)
class StudySettings:
    """The configuration a study ran, as ``study.json`` records it."""

    path: str | None
    fingerprint: str
    first_seed: int
    budget: int
    initial_budget: int
    scratch_budget: int
    threshold: float
    tasks: int
    #: ``[study] curriculum_budget`` when the study has curriculum methods
    curriculum_budget: int | None = None

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "path": self.path,
            "fingerprint": self.fingerprint,
            "first_seed": self.first_seed,
            "budget": self.budget,
            "initial_budget": self.initial_budget,
            "scratch_budget": self.scratch_budget,
            "threshold": self.threshold,
            "tasks": self.tasks,
        }
        _put(out, "curriculum_budget", self.curriculum_budget)
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> StudySettings:
        return cls(
            path=d.get("path"),
            fingerprint=d["fingerprint"],
            first_seed=int(d["first_seed"]),
            budget=int(d["budget"]),
            initial_budget=int(d["initial_budget"]),
            scratch_budget=int(d["scratch_budget"]),
            threshold=float(d["threshold"]),
            tasks=int(d["tasks"]),
            curriculum_budget=d.get("curriculum_budget"),
        )


@dataclass(frozen=True, kw_only=True)
class StudyRecord:
    """``DIR/study.json``: every seed's summary per method (``status``: running, complete or
    incomplete; ``acg report`` reads a ``running`` file whose study holds no lock as
    ``interrupted``: the study was killed)."""

    status: str
    config: StudySettings
    seeds: tuple[int, ...]
    methods: tuple[str, ...]
    runs: tuple[SeedRecord, ...]
    wall_seconds: float = 0.0
    updated: str | None = None
    environment: Environment | None = None
    schema: str = STUDY_SCHEMA

    def run(self, seed: int) -> SeedRecord | None:
        return next((r for r in self.runs if r.seed == seed), None)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "schema": self.schema,
            "status": self.status,
            "config": self.config.to_json(),
            "seeds": list(self.seeds),
            "methods": list(self.methods),
            "runs": [r.to_json() for r in self.runs],
            "totals": {"wall_seconds": self.wall_seconds},
        }
        _put(out, "updated", self.updated)
        _put(out, "environment", self.environment.to_json() if self.environment else None)
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> StudyRecord:
        return cls(
            schema=d["schema"],
            status=d["status"],
            config=StudySettings.from_json(d["config"]),
            seeds=tuple(int(s) for s in d["seeds"]),
            methods=tuple(d["methods"]),
            runs=tuple(SeedRecord.from_json(r) for r in d["runs"]),
            wall_seconds=float(d.get("totals", {}).get("wall_seconds", 0.0)),
            updated=d.get("updated"),
            environment=_environment(d),
        )


# -- acg train: a found curriculum replayed with new seeds ----------------------------------------
TRAIN_SCHEMA = "acg.train/1"


@dataclass(frozen=True, kw_only=True)
class TrainStep:
    """One attempt of a replay: a task learned from the previous step's policy (``prior``: its
    label; ``None``: from scratch) within ``budget``, with the attempt's ``seed``."""

    params: Params
    label: str
    prior: str | None
    budget: int
    seed: int
    solved: bool
    timesteps: int
    policy: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "params": dict(self.params),
            "label": self.label,
            "prior": self.prior,
            "budget": self.budget,
            "seed": self.seed,
            "solved": self.solved,
            "timesteps": self.timesteps,
            "policy": self.policy,
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> TrainStep:
        return cls(
            params=dict(d["params"]),
            label=d["label"],
            prior=d.get("prior"),
            budget=int(d["budget"]),
            seed=int(d["seed"]),
            solved=bool(d["solved"]),
            timesteps=int(d["timesteps"]),
            policy=d.get("policy"),
        )


@dataclass(frozen=True, kw_only=True)
class TrainPath:
    """One method on one seed: the tasks it trains along (``tasks``: labels, in order) and the
    attempts it made (``steps``; a path stops at its first task not solved within its budget).

    ``status``: ``solved`` (every task, the target last), ``unsolved`` (a task was not solved
    within its budget), ``failed`` (an attempt raised) or ``pending`` (not run yet).
    """

    method: str
    tasks: tuple[str, ...]
    steps: tuple[TrainStep, ...] = ()
    status: str = "pending"

    @property
    def solved(self) -> bool:
        return self.status == "solved"

    @property
    def finished(self) -> bool:
        return self.status in ("solved", "unsolved")

    @property
    def path_timesteps(self) -> int | None:
        """Training timesteps from the initial task to the solved target (``None``: not
        solved)."""
        return self.spent if self.solved else None

    @property
    def spent(self) -> int:
        """Every training timestep of the path's attempts, solved or not."""
        return sum(s.timesteps for s in self.steps)

    def to_json(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "tasks": list(self.tasks),
            "status": self.status,
            "path_timesteps": self.path_timesteps,
            "steps": [s.to_json() for s in self.steps],
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> TrainPath:
        return cls(
            method=d["method"],
            tasks=tuple(d["tasks"]),
            steps=tuple(TrainStep.from_json(s) for s in d["steps"]),
            status=d["status"],
        )


@dataclass(frozen=True, kw_only=True)
class TrainSeed:
    """One new seed of a replay: its run directory (relative to the replay's) and each
    method's path (the curricula first, then ``direct`` and ``scratch``)."""

    seed: int
    directory: str
    paths: tuple[TrainPath, ...]

    def path(self, method: str) -> TrainPath | None:
        return next((p for p in self.paths if p.method == method), None)

    def to_json(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "directory": self.directory,
            "paths": [p.to_json() for p in self.paths],
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> TrainSeed:
        return cls(
            seed=int(d["seed"]),
            directory=d["directory"],
            paths=tuple(TrainPath.from_json(p) for p in d["paths"]),
        )


@dataclass(frozen=True, kw_only=True)
class TrainSource:
    """A curriculum being replayed: the file it came from, its tasks (labels), the method name
    its replays are stored under, and the run seed and fingerprint it was found with."""

    path: str
    method: str
    labels: tuple[str, ...]
    found_seed: int | None = None
    found_fingerprint: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "method": self.method,
            "labels": list(self.labels),
            "found_seed": self.found_seed,
            "found_fingerprint": self.found_fingerprint,
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> TrainSource:
        return cls(
            path=d["path"],
            method=d["method"],
            labels=tuple(d["labels"]),
            found_seed=d.get("found_seed"),
            found_fingerprint=d.get("found_fingerprint"),
        )


@dataclass(frozen=True, kw_only=True)
class TrainSettings:
    """The configuration the replay trained with: where it came from, its seed-independent
    fingerprint (:func:`acg_core.storage.directory.study_fingerprint`), the learner and the budget
    rules (π₀: ``initial_budget``; every later task and direct transfer: ``budget``; scratch:
    ``scratch_budget``)."""

    path: str | None
    fingerprint: str
    learner: str
    budget: int
    initial_budget: int
    scratch_budget: int
    threshold: float

    def to_json(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "fingerprint": self.fingerprint,
            "learner": self.learner,
            "budget": self.budget,
            "initial_budget": self.initial_budget,
            "scratch_budget": self.scratch_budget,
            "threshold": self.threshold,
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> TrainSettings:
        return cls(
            path=d.get("path"),
            fingerprint=d["fingerprint"],
            learner=d["learner"],
            budget=int(d["budget"]),
            initial_budget=int(d["initial_budget"]),
            scratch_budget=int(d["scratch_budget"]),
            threshold=float(d["threshold"]),
        )


@dataclass(frozen=True, kw_only=True)
class TrainResult:
    """``DIR/train.json``: found curricula replayed with new seeds beside the direct and scratch
    baselines on their target (``status``: running, complete or failed)."""

    status: str
    sources: tuple[TrainSource, ...]
    config: TrainSettings
    seeds: tuple[int, ...]
    runs: tuple[TrainSeed, ...]
    wall_seconds: float = 0.0
    environment: Environment | None = None
    schema: str = TRAIN_SCHEMA

    @property
    def methods(self) -> tuple[str, ...]:
        return (*(s.method for s in self.sources), "direct", "scratch")

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "schema": self.schema,
            "status": self.status,
            "sources": [s.to_json() for s in self.sources],
            "config": self.config.to_json(),
            "seeds": list(self.seeds),
            "runs": [r.to_json() for r in self.runs],
            "totals": {"wall_seconds": self.wall_seconds},
        }
        _put(out, "environment", self.environment.to_json() if self.environment else None)
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> TrainResult:
        if d.get("schema") != TRAIN_SCHEMA:
            raise ValueError(
                f"not an acg train result (schema {d.get('schema')!r}; accepted: {TRAIN_SCHEMA})"
            )
        return cls(
            schema=d["schema"],
            status=d["status"],
            sources=tuple(TrainSource.from_json(s) for s in d["sources"]),
            config=TrainSettings.from_json(d["config"]),
            seeds=tuple(int(s) for s in d["seeds"]),
            runs=tuple(TrainSeed.from_json(r) for r in d["runs"]),
            wall_seconds=float(d.get("totals", {}).get("wall_seconds", 0.0)),
            environment=_environment(d),
        )
