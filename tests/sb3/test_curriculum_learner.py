"""What the SB3 learners do for curriculum methods (docs/curricula.md): train on ``make_env``,
evaluate on ``spec.eval_env``, and hand the critic's value estimates to a training environment
that accepts them."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from acg_sb3 import DDPGLearner

from acg_core.interfaces import NullContext
from acg_core.testing.envs import PointMassEnv

from .sb3_helpers import spec

FAST = dict(eval_every=100, eval_episodes=2, learning_starts=50, batch_size=32)


class _Counting(gym.Wrapper):
    """Counts its steps into ``counter``; optionally accepts value estimates."""

    def __init__(self, env: gym.Env, counter: dict[str, Any], accepts: bool) -> None:
        super().__init__(env)
        self.counter = counter
        self.accepts_values = accepts

    def step(self, action):
        self.counter["steps"] = self.counter.get("steps", 0) + 1
        return self.env.step(action)

    def accept_values(self, values) -> None:
        self.counter["values"] = values


class _Make:
    def __init__(self, counter: dict[str, Any], accepts: bool = False, max_steps: int = 50):
        self.counter, self.accepts, self.max_steps = counter, accepts, max_steps

    def __call__(self, render_mode: str | None = None) -> gym.Env:
        self.counter["made"] = self.counter.get("made", 0) + 1
        return _Counting(PointMassEnv(max_steps=self.max_steps), self.counter, self.accepts)


def test_training_on_make_env_and_evaluation_on_the_eval_env(tmp_path: Path) -> None:
    train: dict[str, Any] = {}
    evaluation: dict[str, Any] = {}
    attempt = dataclasses.replace(
        spec(tmp_path, budget=300), eval_env=_Make(evaluation, max_steps=7)
    )
    out = DDPGLearner(**FAST).learn(attempt, _Make(train, accepts=True), NullContext())
    assert train["made"] == 1 and train["steps"] == 300  # every training step, nothing else
    assert evaluation["made"] == 1
    # 3 evaluations of 2 episodes of 7 steps, on the evaluation environment only
    assert evaluation["steps"] == out.eval_timesteps == 3 * 2 * 7
    values = train["values"]
    batch = np.zeros((5, 2), dtype=np.float32)
    estimates = values(batch)
    assert len(estimates) == 5 and all(np.isfinite(estimates))
    assert "values" not in evaluation


def test_without_an_eval_env_the_learner_evaluates_on_make_env(tmp_path: Path) -> None:
    counter: dict[str, Any] = {}
    out = DDPGLearner(**FAST).learn(spec(tmp_path, budget=200), _Make(counter), NullContext())
    assert counter["made"] == 2 and counter["steps"] == 200 + out.eval_timesteps
    assert "values" not in counter  # accepts_values is False


def test_critic_values_read_each_kind_of_network() -> None:
    """``Q₁(s, μ(s))`` for DDPG/TD3/SAC, ``V(s)`` for PPO/A2C, ``max_a Q(s, a)`` for DQN."""
    import torch
    from acg_sb3.values import critic_values
    from stable_baselines3 import DDPG, DQN, PPO, SAC

    box = PointMassEnv(max_steps=10)
    batch = np.array([[0.1, -0.2], [0.5, 0.3], [-1.0, 0.0]], dtype=np.float32)
    for cls in (DDPG, SAC):
        model = cls("MlpPolicy", box, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
        obs = torch.as_tensor(batch)
        expected = model.policy.critic(obs, model.policy._predict(obs, deterministic=True))[0]
        assert critic_values(model)(batch) == pytest.approx(expected.reshape(-1).tolist())
    ppo = PPO("MlpPolicy", box, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
    expected = ppo.policy.predict_values(torch.as_tensor(batch))
    assert critic_values(ppo)(batch) == pytest.approx(expected.reshape(-1).tolist())
    cart = gym.make("CartPole-v1")
    dqn = DQN("MlpPolicy", cart, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
    states = np.zeros((2, 4), dtype=np.float32)
    expected = dqn.policy.q_net(torch.as_tensor(states)).max(dim=1).values
    assert critic_values(dqn)(states) == pytest.approx(expected.tolist())
