"""The environments the core builds around a plugin's: a curriculum method's training
environment (`curriculum`: the picklable recipe; `switching`: the env that asks the curriculum
at every reset).
"""

from __future__ import annotations

from acg_core.envs.curriculum import (
    CurriculumEnvFactory,
    CurriculumError,
)
from acg_core.envs.switching import (
    TaskSwitchingEnv,
)

__all__ = [
    "CurriculumEnvFactory",
    "CurriculumError",
    "TaskSwitchingEnv",
]
