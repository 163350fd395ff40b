"""The services a command runs: `run_method` (`run`: the one assembler of a run),
Algorithm 1 and the baselines (`engine`), every attempt's job (`jobs`), `acg study`
(`study`), `acg train` (`train`), `acg render` (`render`).
"""

from __future__ import annotations

from acg_core.session.engine import (
    METHODS,
    Engine,
)
from acg_core.session.jobs import (
    Jobs,
)
from acg_core.session.render import (
    FORMATS,
    MAX_FPS,
    RenderError,
    Rollout,
    Watch,
    encode,
    rollout,
    scaled_size,
    video_format,
)
from acg_core.session.run import (
    check,
    open_store,
    run_method,
)
from acg_core.session.study import (
    RUN_ORDER,
    STUDY_METHODS,
    Study,
    parse_methods,
)
from acg_core.session.train import (
    DEFAULT_FIRST_SEED,
    TRAIN_FILE,
    Replay,
    Trainer,
    is_train_directory,
    load_curriculum,
    load_train,
    prepare,
    stored_config,
)

__all__ = [
    "DEFAULT_FIRST_SEED",
    "FORMATS",
    "MAX_FPS",
    "METHODS",
    "RUN_ORDER",
    "STUDY_METHODS",
    "TRAIN_FILE",
    "Engine",
    "Jobs",
    "RenderError",
    "Replay",
    "Rollout",
    "Study",
    "Trainer",
    "Watch",
    "check",
    "encode",
    "is_train_directory",
    "load_curriculum",
    "load_train",
    "open_store",
    "parse_methods",
    "prepare",
    "rollout",
    "run_method",
    "scaled_size",
    "stored_config",
    "video_format",
]
