"""``context_in_observation``: the task's parameters appended to the pendulum's observation,
as the ``gymnasium`` families append theirs (``acg_gym``'s ``ContextObservation``): the raw
values, in the task's dimension order, the observation space extended by each parameter's
declared range, so every task of a family has the same space and a policy transfers."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from acg_pendulum import (
    PARAMETERS,
    DoubleInvertedPendulumEnv,
    MujocoSimulator,
    PendulumParametriser,
    PybulletSimulator,
)

from acg_core.errors import OptionError
from acg_core.task import Task
from acg_core.testing import ParametriserContract, SimulatorContract, kit

SIMULATORS = {"mujoco": MujocoSimulator, "pybullet": PybulletSimulator}
TASK = Task.of({"length1": 0.5, "length2": 0.9})


def _env(backend: str, task: Task, **options: object) -> DoubleInvertedPendulumEnv:
    physics = PendulumParametriser(**options).physics(task)
    return SIMULATORS[backend]().make_env(physics)


def test_the_observation_ends_with_the_tasks_parameters(backend):
    env = _env(backend, TASK, context_in_observation=True)
    plain = _env(backend, TASK)
    try:
        space = env.observation_space
        assert space.shape == (10,) and space.dtype == np.float64
        assert space.low[8:].tolist() == [PARAMETERS["length1"].low, PARAMETERS["length2"].low]
        assert space.high[8:].tolist() == [PARAMETERS["length1"].high, PARAMETERS["length2"].high]
        assert np.all(np.isinf(space.low[:8])) and np.all(np.isinf(space.high[:8]))
        obs, _ = env.reset(seed=4)
        reference, _ = plain.reset(seed=4)
        rng = np.random.default_rng(0)
        for _ in range(5):
            assert obs[8:].tolist() == [0.5, 0.9]
            assert obs[:8].tolist() == reference.tolist()  # the physics is untouched
            assert space.contains(obs)
            action = rng.uniform(-1, 1, size=1).astype(np.float32)
            obs, *_ = env.step(action)
            reference, *_ = plain.step(action)
    finally:
        env.close()
        plain.close()


def test_the_context_follows_the_tasks_dimension_order(backend):
    task = Task.of({"pole_mass": 5.0, "length2": 0.7, "length1": 0.3})
    env = _env(backend, task, context_in_observation=True)
    try:
        obs, _ = env.reset(seed=0)
        assert obs[8:].tolist() == [5.0, 0.7, 0.3]
        assert env.observation_space.low[8:].tolist() == [
            PARAMETERS[n].low for n in ("pole_mass", "length2", "length1")
        ]
    finally:
        env.close()


def test_every_task_of_the_family_has_the_same_space(backend):
    spaces = []
    for task in (TASK, Task.of({"length1": 1.1, "length2": 0.3})):
        env = _env(backend, task, context_in_observation=True)
        spaces.append(env.observation_space)
        env.close()
    assert spaces[0] == spaces[1]


def test_off_by_default_the_observation_is_the_eight_floats(backend):
    env = _env(backend, TASK)
    assert env.observation_space.shape == (8,)
    env.close()
    assert "context" not in PendulumParametriser().physics(TASK)


def test_the_context_is_not_a_dimension():
    p = PendulumParametriser(context_in_observation=True)
    assert "context_in_observation" not in p.parameters()
    assert p != PendulumParametriser() and "context_in_observation=True" in repr(p)


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_a_bad_value_is_refused_naming_the_key(value):
    with pytest.raises(OptionError) as info:
        PendulumParametriser(context_in_observation=value)
    assert info.value.key == "context_in_observation" and info.value.value == value


def test_a_bad_value_is_one_line_exit_2(tmp_path):
    project = kit.Project(tmp_path, "tiny-pendulum", parametriser={"context_in_observation": "yes"})
    line = kit.error_line(project.acg("config", "check", "CONFIG"))
    assert "acg.toml: parametriser.context_in_observation = 'yes'" in line, line
    assert "must be true or false (accepted: true, false)" in line, line


def test_the_env_refuses_a_context_name_that_is_not_a_number():
    with pytest.raises(OptionError) as info:
        DoubleInvertedPendulumEnv(context=["pole_shape"])
    assert info.value.key == "context" and info.value.value == "pole_shape"


@pytest.mark.slow
def test_a_transfer_with_the_context_in_the_observation(tmp_path):
    project = kit.Project(
        tmp_path,
        "tiny-pendulum",
        parametriser={"context_in_observation": True},
        learner={"evaluate_prior": False},  # train on the target from the prior's policy
    )
    result = project.acg("plan", "CONFIG", "--out", "run", "--plain")
    assert result.exit_code == 0, result.output
    curriculum = json.loads(project.path("run", "curriculum.json").read_text())
    transfer = next(i for i in curriculum["iterations"] if i["iteration"] == 1)
    assert transfer["prior_label"] == "0.3-0.3"
    attempt = transfer["attempts"][0]
    assert attempt["label"] == "0.5-0.5" and attempt["timesteps"] > 0
    from stable_baselines3 import DDPG

    for policy in sorted(Path(project.path("run", "policies")).rglob("*.zip")):
        space = DDPG.load(policy, device="cpu").observation_space
        assert space.shape == (10,), (policy, space)


def _context_physics() -> Mapping[str, Any]:
    return PendulumParametriser(context_in_observation=True).physics(TASK)


class TestContextParametriser(ParametriserContract):
    def make_parametriser(self) -> PendulumParametriser:
        return PendulumParametriser(context_in_observation=True)


class TestContextMujocoSimulator(SimulatorContract):
    def make_simulator(self) -> MujocoSimulator:
        return MujocoSimulator()

    def physics(self) -> Mapping[str, Any]:
        return _context_physics()


class TestContextPybulletSimulator(SimulatorContract):
    def make_simulator(self) -> PybulletSimulator:
        return PybulletSimulator()

    def physics(self) -> Mapping[str, Any]:
        return _context_physics()
