"""A package of faulty plugins (issue 12's test double for plugin misbehaviour), registered
through the plugin manager like any third-party plugin (``faulty_manager`` in conftest).

``faulty`` learner: the toy learner, then one field of its outcome replaced (``field`` =
``value``) on the tasks listed in ``on`` (all tasks when empty), or ``raise_on`` a task.
``step_env`` steps: the learner first resets the task's environment and steps it that many
times (so that a simulator's observations reach it, as a real learner's would).
``faulty`` cost: the linear cost, except ``value`` (``"nan"``, ``"inf"``, ``"raise"``,
``"text"``, ``"huge"``: 10**400) on the tasks in ``on``.
``faulty`` simulator: the toy simulator, whose environments on the tasks in ``on`` (all when
empty) observe ``value`` (``"nan"``, ``"inf"``) from step ``at_step`` on (0: at ``reset``).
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

import gymnasium
import numpy as np
from acg_costs import LinearCost
from acg_toy import ToyLearner, ToySimulator

from acg_core.interfaces import Attempt, AttemptContext, AttemptOutcome, AttemptSpec, EnvFactory
from acg_core.plugin import Registry, impl
from acg_core.task import Task, TaskSpace

_SPECIAL = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "huge": 10**400}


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
        step_env: int = 0,
        **toy: Any,
    ) -> None:
        super().__init__(**toy)
        self.step_env = step_env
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
        if self.step_env:
            _steps(make_env, self.step_env, spec.seed)
        outcome = super().learn(spec, make_env, context)
        if not self.field or (self.on and spec.task.label not in self.on):
            return outcome
        if self.field == "return":
            return self.value  # type: ignore[no-any-return]
        if self.field == "curve_value":
            return dataclasses.replace(outcome, curve=((100, self.value),))
        return dataclasses.replace(outcome, **{self.field: self.value})


def _steps(make_env: EnvFactory, steps: int, seed: int) -> None:
    env = make_env()
    try:
        env.reset(seed=seed)
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                env.reset()
    finally:
        env.close()


class _Observes(gymnasium.Wrapper):
    """An environment whose observations become ``value`` from step ``at_step`` on."""

    def __init__(self, env: gymnasium.Env, value: float, at_step: int) -> None:
        super().__init__(env)
        self.value, self.at_step, self.steps = value, at_step, 0

    def _spoil(self, obs: Any) -> Any:
        return np.full_like(obs, self.value) if self.steps >= self.at_step else obs

    def reset(self, **kwargs: Any) -> Any:
        obs, info = self.env.reset(**kwargs)
        self.steps = 0
        return self._spoil(obs), info

    def step(self, action: Any) -> Any:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        return self._spoil(obs), reward, terminated, truncated, info


class FaultySimulator(ToySimulator):
    def __init__(
        self, value: str = "nan", on: Sequence[str] = (), at_step: int = 3, **toy: Any
    ) -> None:
        super().__init__(**toy)
        self.value, self.on, self.at_step = _SPECIAL[value], tuple(on), at_step

    def make_env(self, physics: Any, *, render_mode: str | None = None) -> Any:
        env = super().make_env(physics, render_mode=render_mode)
        label = Task.of(physics["params"]).label
        if self.on and label not in self.on:
            return env
        return _Observes(env, self.value, self.at_step)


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
def acg_register_simulators(register: Registry) -> None:
    register.add("faulty", FaultySimulator, description="the toy simulator observing nan or inf")


@impl
def acg_register_costs(register: Registry) -> None:
    register.add("faulty", FaultyCost, description="the linear cost returning nan, inf, text")
