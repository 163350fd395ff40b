"""The batched learners refuse what their compiled program cannot take (issue 22, item 4): a
``Dict`` or image observation, or a non-``Box`` action, is refused by ``check_spaces`` with one
line naming the space -- so ``acg config check`` (and every run command, before training) exits
2 with that line -- while an SB3 learner takes the same ``Dict`` env (``MultiInputPolicy``) and
refuses a policy that cannot take it.

The env is :class:`tests.sb3.observation_envs.GoalEnv`, registered as a gymnasium id in this
process for the ``gymnasium`` parametriser; no JAX is needed (the check runs before any)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from acg_batched import BatchedDDPGLearner, BatchedSACLearner, BatchedTD3Learner

from acg_core.errors import OptionError
from acg_core.testing.kit import acg, config, error_line, to_toml
from tests.sb3.observation_envs import GoalEnv, ImageEnv

ENV_ID = "acg_observations/Goal-v0"
DICT_SPACE = GoalEnv().observation_space
IMAGE_SPACE = ImageEnv().observation_space
FLAT = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
ACTION = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


@pytest.mark.parametrize("cls", [BatchedDDPGLearner, BatchedTD3Learner, BatchedSACLearner])
@pytest.mark.parametrize(
    ("space", "named"),
    [(DICT_SPACE, "Dict('goal': Box("), (IMAGE_SPACE, "Box(0, 255, (36, 36, 3), uint8)")],
)
def test_a_dict_or_image_observation_is_refused_naming_it(cls, space, named) -> None:
    with pytest.raises(OptionError) as info:
        cls().check_spaces(space, ACTION, "goal_scale=0.5")
    text = str(info.value)
    assert info.value.key == "name" and info.value.value == f"batched-{cls.algorithm}"
    assert named in text and "task goal_scale=0.5" in text and "\n" not in text
    assert "MultiInputPolicy" in str(info.value.accepted)


def test_a_flat_observation_is_taken_and_a_discrete_action_refused() -> None:
    BatchedDDPGLearner().check_spaces(FLAT, ACTION, "x")
    with pytest.raises(OptionError, match=r"Box action spaces.*Discrete"):
        BatchedDDPGLearner().check_spaces(FLAT, gym.spaces.Discrete(2), "x")


@pytest.fixture
def goal_id():
    """``ENV_ID`` registered (the parametriser sets ``goal_scale`` on the env)."""
    gym.register(id=ENV_ID, entry_point=GoalEnv, max_episode_steps=20)
    yield ENV_ID
    gym.registry.pop(ENV_ID, None)


def _check(tmp_path: Path, learner: dict):
    data = config(
        "tiny-gymnasium",
        parametriser={
            "env_id": ENV_ID,
            "parameters": {
                "goal_scale": {
                    "set": "attribute",
                    "default": 0.5,
                    "low": 0.2,
                    "high": 2.0,
                    "unit": "m",
                }
            },
        },
    )
    data["space"] = {"initial": {"goal_scale": 0.5}, "target": {"goal_scale": 1.0}, "n": 2}
    data["learner"] = learner
    path = tmp_path / "acg.toml"
    path.write_text(to_toml(data))
    return acg("config", "check", path)


@pytest.mark.slow
def test_config_check_refuses_the_batched_learner_on_a_dict_env(tmp_path, goal_id) -> None:
    line = error_line(_check(tmp_path, {"name": "batched-ddpg"}))
    assert "acg.toml" in line and "learner.name = 'batched-ddpg'" in line
    assert "Dict('goal': Box(" in line and "task 0.5" in line


@pytest.mark.slow
def test_config_check_takes_the_dict_env_with_sac_and_refuses_mlp(tmp_path, goal_id) -> None:
    ok = _check(tmp_path, {"name": "sac"})
    assert ok.exit_code == 0, ok.output
    line = error_line(_check(tmp_path, {"name": "sac", "policy": "MlpPolicy"}))
    assert "learner.policy = 'MlpPolicy'" in line and "Dict(" in line
    assert "MultiInputPolicy" in line
