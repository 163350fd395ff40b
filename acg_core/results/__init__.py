"""The typed, frozen result records and their JSON schemas, the only code that reads or writes
the result files: a run's (`run`: ``curriculum.json``, ``scratch.json``, ``direct.json``), a
study's (`study`: ``study.json``), a replay's (`train`: ``train.json``), screening
(`screening`) and the machine a run was made on (`environment`); `fields` is how each record
lists its JSON object once.
"""

from __future__ import annotations

from acg_core.results.environment import (
    PACKAGES,
    THREAD_LIMITS,
    THREAD_VARIABLES,
    Environment,
    capture,
    differences,
    limit_threads,
)
from acg_core.results.fields import Params, json_object, parse_json
from acg_core.results.run import (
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
    result_from_json,
)
from acg_core.results.screening import (
    Screening,
    screening_key,
)
from acg_core.results.study import (
    STUDY_SCHEMA,
    MethodSummary,
    SeedRecord,
    StudyRecord,
    StudySettings,
)
from acg_core.results.train import (
    TRAIN_SCHEMA,
    TrainPath,
    TrainResult,
    TrainSeed,
    TrainSettings,
    TrainSource,
    TrainStep,
)

__all__ = [
    "BASELINE_SCHEMA",
    "CURRICULUM_SCHEMA",
    "PACKAGES",
    "STUDY_SCHEMA",
    "THREAD_LIMITS",
    "THREAD_VARIABLES",
    "TRAIN_SCHEMA",
    "AttemptRow",
    "BaselineResult",
    "BaselineRow",
    "Curriculum",
    "Environment",
    "Execution",
    "IterationRecord",
    "MethodResult",
    "MethodSummary",
    "Params",
    "PathStep",
    "RunSettings",
    "ScreenRow",
    "Screening",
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
    "capture",
    "differences",
    "json_object",
    "limit_threads",
    "parse_json",
    "result_from_json",
    "screening_key",
]
