"""Pendulum attempts for the batched learner's tests: tiny budgets, real MuJoCo."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from acg_pendulum.parametriser import PendulumParametriser
from acg_pendulum.simulators import MujocoSimulator

from acg_core.interfaces import AttemptOutcome, AttemptSpec, EnvFactory, NullContext
from acg_core.task import Task
from acg_core.testing import LearnerContract, point_mass_factory

#: small enough for tests: warm-up, updates and three evaluations within 600 steps
TINY = dict(
    learning_starts=100, batch_size=64, eval_every=200, eval_episodes=1, lanes=4, buffer_size=2000
)


def pendulum(l1: float = 0.3, l2: float = 0.3) -> EnvFactory:
    task = Task.of({"length1": l1, "length2": l2})
    physics = PendulumParametriser(preset="gymnasium").physics(task)
    return EnvFactory(MujocoSimulator(), task, physics, "mujoco")


def spec(
    directory: Path,
    name: str,
    seed: int,
    *,
    budget: int = 600,
    threshold: float = 1e9,
    prior: str | None = None,
    make_env: EnvFactory | None = None,
) -> AttemptSpec:
    task = (make_env or pendulum()).task
    return AttemptSpec(
        task=task,
        budget=budget,
        seed=seed,
        threshold=threshold,
        policy_path=str(directory / name),
        prior_policy=prior,
        prior_task=task if prior else None,
    )


#: the core's point mass, for the learner contract suite: 200 timesteps per attempt
POINT = dict(eval_every=100, eval_episodes=1, learning_starts=50, batch_size=32, lanes=4)


class PointMassContract(LearnerContract):
    """The learner contract suite on the core's point mass; subclasses give the learner."""

    def make_env_factory(self) -> EnvFactory:
        return point_mass_factory()

    def budget(self) -> int:
        return 200


def curve_key(outcome: AttemptOutcome) -> tuple[Any, ...]:
    """What must be equal for two runs of a member to be the same run."""
    return outcome.solved, outcome.timesteps, outcome.curve, outcome.eval_timesteps


def run_batch(
    learner: Any,
    specs: Sequence[AttemptSpec],
    envs: Sequence[EnvFactory] | None = None,
    contexts: Sequence[Any] | None = None,
) -> list[AttemptOutcome]:
    """``learn_batch`` on ``specs`` (on the 0.3-0.3 pendulum unless ``envs``), its outcomes in
    the specs' order; every member yielded once."""
    envs = envs if envs is not None else [pendulum()] * len(specs)
    contexts = contexts if contexts is not None else [NullContext() for _ in specs]
    pairs = list(learner.learn_batch(specs, envs, contexts))
    assert sorted(i for i, _ in pairs) == list(range(len(specs)))
    out = dict(pairs)
    return [out[i] for i in range(len(specs))]
