"""A learner plugin that hangs once (issue 24, finding 4): the toy learner, except that its
first attempt on the task ``on`` writes its process id to ``marker`` and then sleeps for ever,
never looking at ``context.cancelled()``; once ``marker`` exists it trains as the toy does (so
that ``--resume`` can finish the run)."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from acg_toy import ToyLearner

from acg_core.interfaces import AttemptContext, AttemptOutcome, AttemptSpec, EnvFactory
from acg_core.plugin import Registry, impl


class HangingLearner(ToyLearner):
    def __init__(self, on: str = "", marker: str = "", **toy: Any) -> None:
        super().__init__(**toy)
        self.on, self.marker = on, marker

    def learn(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        if spec.task.label == self.on and not Path(self.marker).exists():
            Path(self.marker).write_text(str(os.getpid()))
            while True:  # ignores context.cancelled()
                time.sleep(0.2)
        return super().learn(spec, make_env, context)


@impl
def acg_register_learners(register: Registry) -> None:
    register.add("hanging", HangingLearner, description="the toy learner, hanging once")
