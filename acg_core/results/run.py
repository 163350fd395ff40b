"""A run's result files: ``DIR/curriculum.json`` (:class:`Curriculum`, schema
``acg.curriculum/1``), ``DIR/scratch.json`` and ``DIR/direct.json`` (:class:`BaselineResult`,
``acg.baseline/1``), and the rows, totals and settings they are made of.

These files are public: other tools read them. Each record's JSON object is its ``layout``
(:mod:`acg_core.results.fields`), keys in the documented order; no other module indexes these
JSON objects. Fields that older files lack (``eval_timesteps``, ``execution``) read as
``None`` and are left out again when written, so every committed result file round-trips
unchanged.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Self

from acg_core.interfaces import Attempt
from acg_core.results.environment import ENVIRONMENT_FIELD, Environment
from acg_core.results.fields import (
    BOOL,
    FLOAT,
    INT,
    MANY_PARAMS,
    PARAMS,
    Field,
    JsonRecord,
    Layout,
    Params,
    json_object,
    maybe,
    optional_record,
    record,
    records,
)
from acg_core.results.screening import Screening
from acg_core.results.study import MethodSummary

__all__ = [
    "BASELINE_SCHEMA",
    "CURRICULUM_SCHEMA",
    "AttemptRow",
    "BaselineResult",
    "BaselineRow",
    "Curriculum",
    "Execution",
    "IterationRecord",
    "MethodResult",
    "PathStep",
    "RunSettings",
    "ScreenRow",
    "Totals",
    "result_from_json",
]

CURRICULUM_SCHEMA = "acg.curriculum/1"
BASELINE_SCHEMA = "acg.baseline/1"

#: written only when present: older files lack it
_ERROR = Field("error", default=None, omit="none")


# -- rows ---------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class AttemptRow(JsonRecord):
    """One attempt of an iteration: ``cost`` is the cost function's value for a solved task of
    an iteration that chose one, else ``None``."""

    params: Params
    label: str
    solved: bool
    timesteps: int
    cost: float | None = None
    eval_timesteps: int | None = None

    layout = Layout(
        Field("params", PARAMS),
        Field("label"),
        Field("solved", BOOL),
        Field("timesteps", INT),
        Field("cost", default=None),
        Field("eval_timesteps", default=None, omit="none"),
    )

    @classmethod
    def of(cls, attempt: Attempt, cost: float | None = None, **more: Any) -> Self:
        """The row of ``attempt`` (``more``: a subclass's own fields)."""
        return cls(
            params=dict(attempt.task.params),
            label=attempt.label,
            solved=attempt.solved,
            timesteps=attempt.timesteps,
            cost=cost,
            eval_timesteps=attempt.eval_timesteps,
            **more,
        )


@dataclass(frozen=True, kw_only=True)
class BaselineRow(AttemptRow):
    """A baseline's attempt on one task, with its prior (``None``: from scratch), budget and
    policy file (relative to the run directory)."""

    prior: Params | None
    budget: int
    policy: str | None

    layout = AttemptRow.layout + Layout(
        Field("prior", maybe(PARAMS), default=None),
        Field("budget", INT),
        Field("policy", default=None),
        probed=True,
    )

    @classmethod
    def of_attempt(cls, attempt: Attempt, policy: str | None) -> BaselineRow:
        prior = dict(attempt.prior.params) if attempt.prior is not None else None
        return cls.of(attempt, prior=prior, budget=attempt.budget, policy=policy)


@dataclass(frozen=True, kw_only=True)
class ScreenRow(JsonRecord):
    """The prior's zero-shot return on one candidate, measured before the iteration trained
    (``[search] screen``)."""

    params: Params
    label: str
    mean_return: float

    layout = Layout(
        Field("params", PARAMS), Field("label"), Field("mean_return", FLOAT, key="return")
    )

    @classmethod
    def of(cls, screening: Screening) -> ScreenRow:
        return cls(
            params=dict(screening.task.params),
            label=screening.label,
            mean_return=screening.mean_return,
        )


@dataclass(frozen=True, kw_only=True)
class IterationRecord(JsonRecord):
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

    layout = Layout(
        Field("iteration", INT),
        Field("prior", PARAMS),
        Field("prior_label"),
        Field("budget", INT),
        Field("attempts", records(AttemptRow)),
        Field("chosen", maybe(PARAMS), default=None),
        Field("chosen_label", default=None),
        Field("pruned", MANY_PARAMS, default=()),
        Field("difficult", MANY_PARAMS, default=()),
        Field("skipped", MANY_PARAMS, default=(), omit="empty"),
        Field("screening", records(ScreenRow), default=(), omit="empty"),
        probed=True,
    )

    def solved_labels(self) -> list[str]:
        return [a.label for a in self.attempts if a.solved]


@dataclass(frozen=True, kw_only=True)
class PathStep(JsonRecord):
    """One task of the curriculum: the attempt whose policy was transferred onward."""

    params: Params
    label: str
    timesteps: int
    policy: str | None

    layout = Layout(
        Field("params", PARAMS),
        Field("label"),
        Field("timesteps", INT),
        Field("policy", default=None),
    )


# -- totals, execution, settings ------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Totals(JsonRecord):
    """Timesteps of a method: ``path_timesteps`` (Algorithm 1 only) are those on the way to the
    target, ``search_timesteps`` every training timestep, ``eval_timesteps`` those spent
    evaluating."""

    search_timesteps: int
    wall_seconds: float
    path_timesteps: int | None = None
    eval_timesteps: int | None = None

    layout = Layout(
        Field("path_timesteps", default=None, omit="none"),
        Field("search_timesteps", INT),
        Field("eval_timesteps", default=None, omit="none"),
        Field("wall_seconds", FLOAT),
        reads=("search_timesteps", "wall_seconds", "path_timesteps", "eval_timesteps"),
    )


@dataclass(frozen=True, kw_only=True)
class Execution(JsonRecord):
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

    layout = Layout(
        Field("workers", INT),
        Field("speculative_timesteps", default=None, omit="none"),
        Field("reused_attempts", INT),
        Field("skipped_attempts", default=None, omit="none"),
        Field("skipped_budget", default=None, omit="none"),
        Field("screenings", default=None, omit="none"),
        Field("screening_eval_timesteps", default=None, omit="none"),
    )


@dataclass(frozen=True, kw_only=True)
class RunSettings(JsonRecord):
    """The numbers of the configuration a curriculum was found with."""

    fingerprint: str
    seed: int
    budget: int
    threshold: float

    layout = Layout(
        Field("fingerprint"), Field("seed", INT), Field("budget", INT), Field("threshold", FLOAT)
    )


# -- the methods' results -------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Curriculum(JsonRecord):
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

    layout = Layout(
        Field("schema"),
        Field("status"),
        Field("initial", PARAMS),
        Field("target", PARAMS),
        Field("curriculum", records(PathStep)),
        Field("iterations", records(IterationRecord)),
        Field("totals", record(Totals)),
        Field("execution", optional_record(Execution), default=None, omit="none"),
        Field("config", optional_record(RunSettings), default=None, omit="none"),
        _ERROR,
        ENVIRONMENT_FIELD,
        probed=True,
    )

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


@dataclass(frozen=True, kw_only=True)
class BaselineResult(JsonRecord):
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

    layout = Layout(
        Field("schema"),
        Field("method"),
        Field("status"),
        Field("initial", PARAMS),
        Field("target", PARAMS),
        Field("tasks", records(BaselineRow)),
        Field("totals", record(Totals)),
        Field("execution", optional_record(Execution), default=None, omit="none"),
        _ERROR,
        ENVIRONMENT_FIELD,
        probed=True,
    )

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


#: What a method writes: Algorithm 1's curriculum or a baseline's result.
MethodResult = Curriculum | BaselineResult


def result_from_json(d: Mapping[str, Any]) -> MethodResult:
    """A stored result of either schema (``TypeError`` when ``d`` is not a JSON object)."""
    d = json_object(d, "an acg result")
    if d.get("schema") == CURRICULUM_SCHEMA:
        return Curriculum.from_json(d)
    if d.get("schema") == BASELINE_SCHEMA:
        return BaselineResult.from_json(d)
    raise ValueError(
        f"not an acg result (schema {d.get('schema')!r}; accepted: "
        f"{CURRICULUM_SCHEMA}, {BASELINE_SCHEMA})"
    )
