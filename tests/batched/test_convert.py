"""Policies between the batched learners and SB3: a batched policy converted to an SB3 zip of
its algorithm (DDPG, TD3, SAC) acts the same in ``stable_baselines3.<ALGO>.load`` (and the DDPG
one transfers in the ``ddpg`` learner); an SB3 zip converted back is the same file's arrays; an
SB3-trained policy is a batched prior that acts as SB3 did; a file of another kind is refused."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("jax")

import stable_baselines3
from acg_batched import BatchedDDPGLearner, BatchedSACLearner, BatchedTD3Learner
from acg_batched.convert import from_sb3, main, to_sb3
from acg_batched.policy import read_policy
from acg_sb3 import DDPGLearner, SACLearner, TD3Learner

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


# -- TD3 and SAC --------------------------------------------------------------------------------
def _mean_action(arrays, header, obs):
    """The batched policy's deterministic action on ``obs`` in the action bounds: ``tanh`` of
    the actor's last layer (TD3's output, SAC's mean head)."""
    x = obs.astype(np.float32)
    n = len(header.net_arch)
    for i in range(n + 1):
        x = x @ arrays[f".actor[{i}][0]"] + arrays[f".actor[{i}][1]"]
        x = np.maximum(x, 0) if i < n else np.tanh(x)
    low, high = np.asarray(header.action_low), np.asarray(header.action_high)
    return low + (x + 1.0) * 0.5 * (high - low)


@pytest.mark.parametrize("algorithm", ["td3", "sac"])
def test_td3_and_sac_policies_as_sb3_zips_and_back(tmp_path, algorithm):
    learner = {"td3": BatchedTD3Learner, "sac": BatchedSACLearner}[algorithm](**TINY)
    env = pendulum()
    trained = learner.learn(spec(tmp_path, "b", seed=4), env, NullContext())
    gym_env = env()
    zipped = to_sb3(
        trained.policy,
        str(tmp_path / "as-sb3.zip"),
        observation_space=gym_env.observation_space,
        action_space=gym_env.action_space,
        algorithm=algorithm,
    )
    arrays, header = read_policy(trained.policy)
    assert header.algorithm == algorithm
    obs = np.random.default_rng(0).normal(size=(6, header.obs_dim))
    model = getattr(stable_baselines3, algorithm.upper()).load(zipped, device="cpu")
    theirs, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(theirs, _mean_action(arrays, header, obs), rtol=1e-5, atol=1e-5)
    if algorithm == "sac":  # the learned entropy coefficient went along
        assert model.log_ent_coef.item() == pytest.approx(float(arrays[".log_ent_coef"]))
        assert float(arrays[".log_ent_coef"]) != 0.0
    # the zip is a prior for the SB3 learner of its algorithm: it evaluates as the batched one
    sb3 = {"td3": TD3Learner, "sac": SACLearner}[algorithm](
        eval_episodes=1, policy_kwargs={"net_arch": [64, 64]}
    )
    theirs_eval = sb3.evaluate(spec(tmp_path, "e", seed=5, prior=zipped), env)
    ours_eval = learner.evaluate(spec(tmp_path, "u", seed=5, prior=trained.policy), env)
    assert theirs_eval.mean_return == pytest.approx(ours_eval.mean_return, rel=1e-4)

    back, back_header = read_policy(from_sb3(zipped, str(tmp_path / "back.npz")))
    assert (back_header.net_arch, back_header.algorithm) == (header.net_arch, algorithm)
    assert set(back) == set(arrays)
    for name, value in arrays.items():  # networks, targets, Adam states, entropy: all of them
        np.testing.assert_allclose(back[name], value, rtol=1e-6, atol=1e-7, err_msg=name)

    # a zip of the wrong kind is refused in one line naming the file and what is accepted
    with pytest.raises(ValueError, match=r"as-sb3.zip: an SB3 \w+ policy; accepted: SB3 ddpg"):
        from_sb3(zipped, str(tmp_path / "x.npz"), algorithm="ddpg")
    with pytest.raises(ValueError, match=r"b.npz: a batched \w+ policy; accepted: batched ddpg"):
        to_sb3(trained.policy, str(tmp_path / "x.zip"), algorithm="ddpg")
    assert main([trained.policy, str(tmp_path / "y.zip"), "--algorithm", "ddpg"]) == 2
    assert main([trained.policy, str(tmp_path / "y.zip"), "--algorithm", "ppo"]) == 2


@pytest.mark.parametrize("algorithm", ["td3", "sac"])
def test_sb3_trained_td3_and_sac_policies_are_batched_priors(tmp_path, algorithm):
    env = pendulum()
    sb3 = {"td3": TD3Learner, "sac": SACLearner}[algorithm](
        eval_every=200, eval_episodes=1, learning_starts=50, policy_kwargs={"net_arch": [64, 64]}
    )
    trained = sb3.learn(spec(tmp_path, "sb3", seed=1, budget=200), env, NullContext())
    npz = str(tmp_path / "prior.npz")
    assert main([trained.policy, npz, "--algorithm", algorithm]) == 0
    arrays, header = read_policy(npz)
    obs = np.random.default_rng(1).normal(size=(6, header.obs_dim))
    model = getattr(stable_baselines3, algorithm.upper()).load(trained.policy, device="cpu")
    theirs, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(_mean_action(arrays, header, obs), theirs, rtol=1e-5, atol=1e-5)
    batched = {"td3": BatchedTD3Learner, "sac": BatchedSACLearner}[algorithm](**TINY)
    out = batched.learn(spec(tmp_path, "t", seed=2, budget=200, prior=npz), env, NullContext())
    assert out.info["transfer"] and out.timesteps == 200
    # the prior's first evaluation is the SB3 policy's own (same weights, same seed)
    first = sb3.evaluate(spec(tmp_path, "e", seed=2, prior=trained.policy), env)
    assert out.curve[0][1] == pytest.approx(first.mean_return, rel=1e-4)
