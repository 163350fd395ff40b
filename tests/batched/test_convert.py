"""Policies between ``batched-ddpg`` and SB3: a batched policy converted to an SB3 DDPG zip acts
the same in ``stable_baselines3.DDPG.load`` and transfers in the ``ddpg`` learner; an SB3 zip
converted back is the same file's arrays; an SB3-trained policy is a ``batched-ddpg`` prior."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("jax")

from acg_batched import BatchedDDPGLearner
from acg_batched.convert import from_sb3, main, to_sb3
from acg_batched.policy import read_policy
from acg_sb3 import DDPGLearner

from acg_core.interfaces import NullContext

from .helpers import TINY, pendulum, spec

pytestmark = pytest.mark.slow


def _actor(arrays, obs):
    x = obs.astype(np.float32)
    n = sum(1 for k in arrays if k.startswith(".actor[") and k.endswith("[0]"))
    for i in range(n):
        x = x @ arrays[f".actor[{i}][0]"] + arrays[f".actor[{i}][1]"]
        x = np.maximum(x, 0) if i < n - 1 else np.tanh(x)
    return x


def test_a_batched_policy_as_an_sb3_zip_and_back(tmp_path):
    from stable_baselines3 import DDPG

    env = pendulum()
    trained = BatchedDDPGLearner(**TINY).learn(spec(tmp_path, "b", seed=4), env, NullContext())
    gym_env = env()
    zipped = to_sb3(
        trained.policy,
        str(tmp_path / "as-sb3.zip"),
        observation_space=gym_env.observation_space,
        action_space=gym_env.action_space,
    )
    arrays, header = read_policy(trained.policy)
    obs = np.random.default_rng(0).normal(size=(5, header.obs_dim))
    model = DDPG.load(zipped, device="cpu")
    theirs, _ = model.predict(obs, deterministic=True)
    low, high = np.asarray(header.action_low), np.asarray(header.action_high)
    ours = low + (_actor(arrays, obs) + 1.0) * 0.5 * (high - low)
    np.testing.assert_allclose(theirs, ours, rtol=1e-5, atol=1e-5)

    back, back_header = read_policy(from_sb3(zipped, str(tmp_path / "back.npz")))
    assert back_header.net_arch == header.net_arch
    assert set(back) == set(arrays)
    for name, value in arrays.items():  # networks, targets and Adam states, all of them
        np.testing.assert_allclose(back[name], value, rtol=1e-6, atol=1e-7, err_msg=name)

    # the zip is an SB3 prior for the ddpg learner: its first evaluation is the batched policy's
    sb3 = DDPGLearner(eval_every=200, eval_episodes=1, policy_kwargs={"net_arch": [64, 64]})
    out = sb3.learn(spec(tmp_path, "t", seed=5, budget=200, prior=zipped), env, NullContext())
    first = BatchedDDPGLearner(**TINY).learn(
        spec(tmp_path, "u", seed=5, budget=200, prior=trained.policy), env, NullContext()
    )
    assert out.curve[0][0] == first.curve[0][0] == 0
    assert out.curve[0][1] == pytest.approx(first.curve[0][1], rel=1e-4)


def test_an_sb3_trained_policy_is_a_batched_prior(tmp_path):
    env = pendulum()
    sb3 = DDPGLearner(
        eval_every=200, eval_episodes=1, learning_starts=50, policy_kwargs={"net_arch": [64, 64]}
    )
    trained = sb3.learn(spec(tmp_path, "sb3", seed=1, budget=200), env, NullContext())
    npz = str(tmp_path / "prior.npz")
    assert main([trained.policy, npz]) == 0
    out = BatchedDDPGLearner(**TINY).learn(
        spec(tmp_path, "t", seed=2, budget=200, prior=npz), env, NullContext()
    )
    assert out.info["transfer"] and out.timesteps == 200
    assert main(["a.txt", "b.zip"]) == 2
