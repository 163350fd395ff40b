"""A study's result file: ``DIR/study.json`` (:class:`StudyRecord`, schema ``acg.study/1``),
every seed's :class:`MethodSummary` per method, and the settings the study ran with.

The file is public: other tools read it. Each record's JSON object is its ``layout``
(:mod:`acg_core.results.fields`), keys in the documented order; fields that older files lack
read as ``None`` and are left out again when written.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

from acg_core.results.environment import ENVIRONMENT_FIELD, Environment
from acg_core.results.fields import (
    BOOL,
    FLOAT,
    INT,
    INTS,
    LIST,
    WALL_TOTALS,
    Field,
    JsonRecord,
    Layout,
    maybe,
    record,
    record_map,
    records,
)

__all__ = [
    "STUDY_SCHEMA",
    "MethodSummary",
    "SeedRecord",
    "StudyRecord",
    "StudySettings",
]

STUDY_SCHEMA = "acg.study/1"


@dataclass(frozen=True, kw_only=True)
class MethodSummary(JsonRecord):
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

    layout = Layout(
        Field("status"),
        Field("target_solved", BOOL, default=False),
        Field("target_timesteps", default=None),
        Field("path_timesteps", default=None),
        Field("search_timesteps", default=None),
        Field("wall_seconds", default=None, omit="none"),
        Field("curriculum", maybe(LIST), default=None, omit="none"),
        probed=True,
    )

    @classmethod
    def pending(cls) -> MethodSummary:
        return cls(status="pending", wall_seconds=0.0)

    def updated(self, other: MethodSummary) -> MethodSummary:
        """This row with ``other``'s result (its own wall time kept)."""
        return replace(other, wall_seconds=self.wall_seconds)


@dataclass(frozen=True, kw_only=True)
class SeedRecord(JsonRecord):
    """One seed of a study: its run directory and each method's summary."""

    seed: int
    directory: str
    fingerprint: str
    wall_seconds: float
    methods: Mapping[str, MethodSummary]

    layout = Layout(
        Field("seed", INT),
        Field("directory"),
        Field("fingerprint"),
        Field("wall_seconds", FLOAT),
        Field("methods", record_map(MethodSummary)),
    )


@dataclass(frozen=True, kw_only=True)
class StudySettings(JsonRecord):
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

    layout = Layout(
        Field("path", default=None),
        Field("fingerprint"),
        Field("first_seed", INT),
        Field("budget", INT),
        Field("initial_budget", INT),
        Field("scratch_budget", INT),
        Field("threshold", FLOAT),
        Field("tasks", INT),
        Field("curriculum_budget", default=None, omit="none"),
    )


@dataclass(frozen=True, kw_only=True)
class StudyRecord(JsonRecord):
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

    layout = Layout(
        Field("schema"),
        Field("status"),
        Field("config", record(StudySettings)),
        Field("seeds", INTS),
        Field("methods", LIST),
        Field("runs", records(SeedRecord)),
        WALL_TOTALS,
        Field("updated", default=None, omit="none"),
        ENVIRONMENT_FIELD,
    )

    def run(self, seed: int) -> SeedRecord | None:
        return next((r for r in self.runs if r.seed == seed), None)
