"""A package of faulty plugins (issue 12's test double for plugin misbehaviour), registered
through the plugin manager like any third-party plugin (``faulty_manager`` in conftest).

``faulty`` learner: the toy learner, then one field of its outcome replaced (``field`` =
``value``) on the tasks listed in ``on`` (all tasks when empty), or ``raise_on`` a task.
``faulty`` cost: the linear cost, except ``value`` (``"nan"``, ``"inf"``, ``"raise"``,
``"text"``) on the tasks in ``on``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import signal
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from acg_costs import LinearCost
from acg_toy import ToyLearner

from acg_core.interfaces import Attempt, AttemptContext, AttemptOutcome, AttemptSpec, EnvFactory
from acg_core.plugin import Registry, impl
from acg_core.task import Task, TaskSpace

_SPECIAL = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


class FaultyLearner(ToyLearner):
    def __init__(
        self,
        field: str = "",
        value: Any = None,
        on: Sequence[str] = (),
        raise_on: str = "",
        die_on: str = "",
        die_marker: str = "",
        hang_on: str = "",
        **toy: Any,
    ) -> None:
        super().__init__(**toy)
        self.field, self.on, self.raise_on = field, tuple(on), raise_on
        self.die_on, self.die_marker, self.hang_on = die_on, die_marker, hang_on
        self.value = _SPECIAL.get(value, value) if isinstance(value, str) else value

    def learn(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        if spec.task.label == self.raise_on:
            raise RuntimeError(f"faulty learner raised on {spec.task.label}")
        if spec.task.label == self.die_on and not Path(self.die_marker).exists():
            if self.die_marker != "always":
                Path(self.die_marker).write_text(str(os.getpid()))  # the next try lives
            os.kill(os.getpid(), signal.SIGKILL)
        if spec.task.label == self.hang_on:
            Path(self.die_marker).write_text(str(os.getpid()))
            while True:  # ignores context.cancelled()
                time.sleep(1)
        outcome = super().learn(spec, make_env, context)
        if not self.field or (self.on and spec.task.label not in self.on):
            return outcome
        if self.field == "return":
            return self.value  # type: ignore[no-any-return]
        if self.field == "curve_value":
            return dataclasses.replace(outcome, curve=((100, self.value),))
        return dataclasses.replace(outcome, **{self.field: self.value})


class FaultyCost(LinearCost):
    def __init__(self, value: str = "nan", on: Sequence[str] = (), **linear: Any) -> None:
        super().__init__(**linear)
        self.value, self.on = value, tuple(on)

    def cost(self, attempt: Attempt, task: Task, target: Task, space: TaskSpace) -> Any:
        if self.on and task.label not in self.on:
            return super().cost(attempt, task, target, space)
        if self.value == "raise":
            raise ZeroDivisionError("faulty cost raised")
        if self.value == "text":
            return "cheap"
        return _SPECIAL[self.value]


@impl
def acg_register_learners(register: Registry) -> None:
    register.add("faulty", FaultyLearner, description="the toy learner with one field broken")


@impl
def acg_register_costs(register: Registry) -> None:
    register.add("faulty", FaultyCost, description="the linear cost returning nan, inf, text")
