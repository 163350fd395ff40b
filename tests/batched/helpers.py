"""Pendulum attempts for the batched learner's tests: tiny budgets, real MuJoCo."""

from __future__ import annotations

from pathlib import Path

from acg_pendulum.parametriser import PendulumParametriser
from acg_pendulum.simulators import MujocoSimulator

from acg_core.interfaces import AttemptSpec, EnvFactory
from acg_core.task import Task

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
