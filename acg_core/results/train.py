"""``acg train``'s result file: ``DIR/train.json`` (:class:`TrainResult`, schema
``acg.train/1``): found curricula replayed with new seeds, beside the direct and scratch
baselines on their target.

Each record's JSON object is its ``layout`` (:mod:`acg_core.results.fields`), keys in the
documented order.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Self

from acg_core.results.environment import ENVIRONMENT_FIELD, Environment
from acg_core.results.fields import (
    BOOL,
    FLOAT,
    INT,
    INTS,
    LIST,
    PARAMS,
    WALL_TOTALS,
    Field,
    JsonRecord,
    Layout,
    Params,
    json_object,
    record,
    records,
)

__all__ = [
    "TRAIN_SCHEMA",
    "TrainPath",
    "TrainResult",
    "TrainSeed",
    "TrainSettings",
    "TrainSource",
    "TrainStep",
]

TRAIN_SCHEMA = "acg.train/1"


@dataclass(frozen=True, kw_only=True)
class TrainStep(JsonRecord):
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

    layout = Layout(
        Field("params", PARAMS),
        Field("label"),
        Field("prior", default=None),
        Field("budget", INT),
        Field("seed", INT),
        Field("solved", BOOL),
        Field("timesteps", INT),
        Field("policy", default=None),
    )


@dataclass(frozen=True, kw_only=True)
class TrainPath(JsonRecord):
    """One method on one seed: the tasks it trains along (``tasks``: labels, in order) and the
    attempts it made (``steps``; a path stops at its first task not solved within its budget).

    ``status``: ``solved`` (every task, the target last), ``unsolved`` (a task was not solved
    within its budget), ``failed`` (an attempt raised) or ``pending`` (not run yet).
    """

    method: str
    tasks: tuple[str, ...]
    steps: tuple[TrainStep, ...] = ()
    status: str = "pending"

    layout = Layout(
        Field("method"),
        Field("tasks", LIST),
        Field("status"),
        Field("path_timesteps", computed=True),
        Field("steps", records(TrainStep)),
        reads=("method", "tasks", "steps", "status"),
    )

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


@dataclass(frozen=True, kw_only=True)
class TrainSeed(JsonRecord):
    """One new seed of a replay: its run directory (relative to the replay's) and each
    method's path (the curricula first, then ``direct`` and ``scratch``)."""

    seed: int
    directory: str
    paths: tuple[TrainPath, ...]

    layout = Layout(Field("seed", INT), Field("directory"), Field("paths", records(TrainPath)))

    def path(self, method: str) -> TrainPath | None:
        return next((p for p in self.paths if p.method == method), None)


@dataclass(frozen=True, kw_only=True)
class TrainSource(JsonRecord):
    """A curriculum being replayed: the file it came from, its tasks (labels), the method name
    its replays are stored under, and the run seed and fingerprint it was found with."""

    path: str
    method: str
    labels: tuple[str, ...]
    found_seed: int | None = None
    found_fingerprint: str | None = None

    layout = Layout(
        Field("path"),
        Field("method"),
        Field("labels", LIST),
        Field("found_seed", default=None),
        Field("found_fingerprint", default=None),
    )


@dataclass(frozen=True, kw_only=True)
class TrainSettings(JsonRecord):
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

    layout = Layout(
        Field("path", default=None),
        Field("fingerprint"),
        Field("learner"),
        Field("budget", INT),
        Field("initial_budget", INT),
        Field("scratch_budget", INT),
        Field("threshold", FLOAT),
    )


@dataclass(frozen=True, kw_only=True)
class TrainResult(JsonRecord):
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

    layout = Layout(
        Field("schema"),
        Field("status"),
        Field("sources", records(TrainSource)),
        Field("config", record(TrainSettings)),
        Field("seeds", INTS),
        Field("runs", records(TrainSeed)),
        WALL_TOTALS,
        ENVIRONMENT_FIELD,
    )

    @property
    def methods(self) -> tuple[str, ...]:
        return (*(s.method for s in self.sources), "direct", "scratch")

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> Self:
        """The replay ``d`` writes (``ValueError`` first when it is not of this schema,
        ``TypeError`` when it is not a JSON object)."""
        d = json_object(d, "an acg train result")
        if d.get("schema") != TRAIN_SCHEMA:
            raise ValueError(
                f"not an acg train result (schema {d.get('schema')!r}; accepted: {TRAIN_SCHEMA})"
            )
        return super().from_json(d)
