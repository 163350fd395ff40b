"""The environments the core builds around a plugin's: a curriculum method's training
environment (`curriculum`: the picklable recipe; `switching`: the env that asks the curriculum
at every reset; `samples`: what a curriculum sampled on a box, as its attempt records it).
"""

from __future__ import annotations

from acg_core.envs.curriculum import (
    CurriculumEnvFactory,
    CurriculumError,
)
from acg_core.envs.samples import SampledTasks
from acg_core.envs.switching import (
    TaskSwitchingEnv,
)

__all__ = [
    "CurriculumEnvFactory",
    "CurriculumError",
    "SampledTasks",
    "TaskSwitchingEnv",
]
