"""``normalize``: SB3's VecNormalize around the training environment; its statistics saved inside
the policy zip as JSON (no pickle, covered by the policy's SHA-256), carried into a transfer
(where they keep updating), used frozen by evaluation, screening and ``policy()`` (``acg
render``), and read back as untrusted input (docs/learners.md, "Vectorised and normalised
training")."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from acg_sb3 import PPOLearner, SACLearner
from acg_sb3.evaluation import evaluate
from acg_sb3.vecenv import STATS_MEMBER, make_training_env

from acg_core.errors import OptionError
from acg_core.interfaces import NullContext
from acg_core.testing.kit import Project, error_line

from .observation_envs import goal_factory
from .sb3_helpers import point_factory, spec

PPO = dict(n_steps=32, batch_size=32, eval_every=100, eval_episodes=1)
SB3_MEMBERS = {
    "data",
    "pytorch_variables.pth",
    "policy.pth",
    "policy.optimizer.pth",
    "_stable_baselines3_version",
    "system_info.txt",
}


@pytest.fixture(scope="module")
def prior(tmp_path_factory: pytest.TempPathFactory) -> str:
    tmp = tmp_path_factory.mktemp("prior")
    out = PPOLearner(n_envs=2, normalize=True, **PPO).learn(
        spec(tmp, budget=200), point_factory(), NullContext()
    )
    return str(out.policy)


def stats(policy: str) -> dict:
    with zipfile.ZipFile(policy) as archive:
        return json.loads(archive.read(STATS_MEMBER))


def rewrite(prior: str, path: Path, member: bytes) -> str:
    """A copy of ``prior`` whose statistics member is ``member``."""
    with zipfile.ZipFile(prior) as src, zipfile.ZipFile(path, "w") as dst:
        for name in src.namelist():
            if name != STATS_MEMBER:
                dst.writestr(name, src.read(name))
        dst.writestr(STATS_MEMBER, member)
    return str(path)


def build(learner: PPOLearner, tmp_path: Path, prior: str, n_envs: int | None = None):
    env = make_training_env(point_factory(), learner.options, n_envs=n_envs)
    return learner.build_model(spec(tmp_path, "next", prior=prior), env.env)


def test_statistics_are_json_inside_the_policy_zip(prior: str) -> None:
    with zipfile.ZipFile(prior) as archive:
        assert set(archive.namelist()) == SB3_MEMBERS | {STATS_MEMBER}
    record = stats(prior)
    assert record["format"] == "acg-vecnormalize/1"
    assert record["options"] == {
        "norm_obs": True,
        "norm_reward": True,
        "clip_obs": 10.0,
        "clip_reward": 10.0,
        "gamma": 0.99,
        "epsilon": 1e-8,
    }
    obs = record["obs_rms"][""]
    assert len(obs["mean"]) == len(obs["var"]) == 2
    assert obs["count"] > 200  # updated at every step of both environments (and the resets)
    assert record["ret_rms"]["count"] > 0


def test_a_transfer_starts_from_the_priors_statistics_and_keeps_updating(
    prior: str, tmp_path: Path
) -> None:
    record = stats(prior)["obs_rms"][""]
    learner = PPOLearner(n_envs=2, normalize=True, **PPO)
    model = build(learner, tmp_path, prior)
    norm = model.get_vec_normalize_env()
    assert norm.training and norm.obs_rms.count == record["count"]
    assert norm.obs_rms.mean.tolist() == record["mean"]
    assert norm.obs_rms.var.tolist() == record["var"]
    out = learner.learn(
        spec(tmp_path, "after", budget=100, prior=prior), point_factory(), NullContext()
    )
    assert stats(str(out.policy))["obs_rms"][""]["count"] == record["count"] + 100 + 2


def test_evaluation_uses_the_statistics_frozen(prior: str, tmp_path: Path) -> None:
    learner = PPOLearner(n_envs=2, normalize=True, **PPO)
    model = build(learner, tmp_path, prior)
    norm = model.get_vec_normalize_env()
    before = (norm.obs_rms.mean.copy(), norm.obs_rms.var.copy(), norm.obs_rms.count)
    env = point_factory()()
    env.reset(seed=0)
    evaluate(model, env, 2)
    assert np.array_equal(norm.obs_rms.mean, before[0]) and norm.obs_rms.count == before[2]
    screening = learner.evaluate(spec(tmp_path, "s", prior=prior), point_factory())
    again = learner.evaluate(spec(tmp_path, "s", prior=prior), point_factory())
    assert screening.mean_return == again.mean_return


def test_policy_acts_on_normalised_observations(prior: str, tmp_path: Path) -> None:
    from stable_baselines3 import PPO as SB3PPO

    learner = PPOLearner(normalize=True, **PPO)
    policy = learner.policy(spec(tmp_path, "watch", prior=prior), point_factory())
    plain = SB3PPO.load(prior, device="cpu")
    record = stats(prior)["obs_rms"][""]
    mean, var = np.array(record["mean"]), np.array(record["var"])
    for obs in (np.array([1.5, -0.5], np.float32), np.array([-0.2, 2.0], np.float32)):
        seen = np.clip((obs - mean) / np.sqrt(var + 1e-8), -10, 10).astype(np.float32)
        assert np.array_equal(policy.act(obs), plain.predict(seen, deterministic=True)[0])


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda r: r["obs_rms"][""].update(var=[-1.0, 1.0]), "below 0.0"),
        (lambda r: r["obs_rms"][""].update(mean=[0.0, 0.0, 0.0]), "has shape [3]"),
        (lambda r: r["obs_rms"][""].update(mean=[float("nan"), 0.0]), "non-finite"),
        (lambda r: r["obs_rms"][""].update(count=0), "count is 0"),
        (lambda r: r["ret_rms"].update(count="many"), "count is 'many'"),
        (lambda r: r.update(obs_rms={"x": r["obs_rms"][""]}), "obs_rms keys ['x']"),
        (lambda r: r.update(format="pickle"), "format 'pickle'"),
        (lambda r: r["options"].update(clip_obs=5.0), "normalize.clip_obs = 5.0"),
    ],
)
def test_bad_statistics_are_refused_in_one_line(
    prior: str, tmp_path: Path, change, message
) -> None:
    record = stats(prior)
    change(record)
    bad = rewrite(prior, tmp_path / "bad.zip", json.dumps(record).encode())
    with pytest.raises(ValueError) as err:
        build(PPOLearner(normalize=True, **PPO), tmp_path, bad)
    assert message in str(err.value) and "\n" not in str(err.value)
    assert "bad.zip" in str(err.value)


def test_unreadable_or_oversized_statistics_are_refused(prior: str, tmp_path: Path) -> None:
    learner = PPOLearner(normalize=True, **PPO)
    with pytest.raises(ValueError, match="is not readable JSON"):
        build(learner, tmp_path, rewrite(prior, tmp_path / "a.zip", b"\x80not json"))
    huge = b'{"format": "acg-vecnormalize/1", "pad": "' + b"x" * 100_000 + b'"}'
    with pytest.raises(ValueError, match="declares 100043 bytes"):
        build(learner, tmp_path, rewrite(prior, tmp_path / "b.zip", huge))


def test_a_normalize_mismatch_between_prior_and_learner_is_refused(
    prior: str, tmp_path: Path
) -> None:
    with pytest.raises(ValueError, match="was trained with normalize = true"):
        build(PPOLearner(**PPO), tmp_path, prior)
    plain = PPOLearner(**PPO).learn(
        spec(tmp_path, "plain", budget=64), point_factory(), NullContext()
    )
    with pytest.raises(ValueError, match="holds no VecNormalize statistics"):
        build(PPOLearner(normalize=True, **PPO), tmp_path, str(plain.policy))


def test_dict_observations_are_normalised_key_by_key(tmp_path: Path) -> None:
    learner = SACLearner(
        n_envs=2,
        normalize={"norm_reward": False},
        eval_every=50,
        eval_episodes=1,
        learning_starts=20,
        batch_size=16,
        buffer_size=500,
    )
    out = learner.learn(spec(tmp_path, budget=80), goal_factory(), NullContext())
    record = stats(str(out.policy))
    assert set(record["obs_rms"]) == {"position", "goal"}
    assert record["options"]["norm_reward"] is False
    again = learner.learn(
        spec(tmp_path, "t", budget=40, prior=str(out.policy)), goal_factory(), NullContext()
    )
    assert again.curve[0][0] == 0


@pytest.mark.parametrize(
    ("value", "key", "accepted"),
    [
        ({"clip": 1.0}, "normalize.clip", "norm_obs, norm_reward, clip_obs"),
        ({"clip_obs": -1.0}, "normalize.clip_obs", "a number > 0"),
        ({"gamma": 1.5}, "normalize.gamma", "a number in (0, 1]"),
        ({"norm_obs": 1}, "normalize.norm_obs", "true or false"),
        ({"epsilon": 0}, "normalize.epsilon", "a number > 0"),
    ],
)
def test_bad_normalize_options_are_refused(value: dict, key: str, accepted: str) -> None:
    with pytest.raises(OptionError) as err:
        PPOLearner(normalize=value)
    assert err.value.key == key and accepted in str(err.value)


def test_config_check_refuses_a_bad_normalize_table_in_one_line(tmp_path: Path) -> None:
    project = Project(tmp_path, "tiny-gymnasium", learner={"normalize": {"clip_obs": 0}})
    line = error_line(project.acg("config", "check", "CONFIG"))
    assert "learner.normalize.clip_obs = 0" in line and "a number > 0" in line


@pytest.mark.slow
def test_plan_with_two_environments_normalize_and_a_transfer(tmp_path: Path) -> None:
    learner = {"n_envs": 2, "vec_env": "subproc", "normalize": True, "evaluate_prior": False}
    project = Project(tmp_path, "tiny-gymnasium", learner=learner)
    done = project.acg_process("plan", "CONFIG", "--out", "run")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "task=1 prior=0.5" in done.stdout  # the target's attempt transfers from 0.5's policy
    (initial,) = project.path("run", "policies", "initial").glob("*.zip")
    (target,) = project.path("run", "policies", "plan").glob("*.zip")
    first, then = stats(str(initial))["obs_rms"][""], stats(str(target))["obs_rms"][""]
    assert len(first["mean"]) == 4  # CartPole's observation
    # the transfer started from the prior's statistics and kept updating them: its 256 steps
    # of 2 environments (128 steps) and first reset came on top of the prior's count
    assert then["count"] == first["count"] + 256 + 2


def test_an_observation_space_vecnormalize_cannot_normalise_is_refused() -> None:
    import gymnasium as gym

    from .observation_envs import image_factory

    image = image_factory()().observation_space
    for space in (image, gym.spaces.Discrete(4)):
        with pytest.raises(OptionError) as err:
            PPOLearner(normalize=True).check_spaces(space, gym.spaces.Discrete(2), "0.5")
        assert err.value.key == "normalize" and "norm_obs = false" in str(err.value)
    # rewards only: any observation space
    PPOLearner(normalize={"norm_obs": False}).check_spaces(image, gym.spaces.Discrete(2), "0.5")


def test_a_curriculums_value_estimates_see_normalised_observations(tmp_path: Path) -> None:
    from acg_sb3 import DDPGLearner
    from acg_sb3.values import critic_values
    from stable_baselines3 import DDPG

    from .test_curriculum_learner import _Make

    counter: dict = {}
    learner = DDPGLearner(
        normalize=True, eval_every=100, eval_episodes=1, learning_starts=50, batch_size=32
    )
    out = learner.learn(spec(tmp_path, budget=200), _Make(counter, accepts=True), NullContext())
    record = stats(str(out.policy))["obs_rms"][""]
    batch = np.array([[0.5, -0.3], [1.0, 0.2], [-1.5, 0.0]], np.float32)
    seen = np.clip(
        (batch - np.array(record["mean"])) / np.sqrt(np.array(record["var"]) + 1e-8), -10, 10
    ).astype(np.float32)
    plain = critic_values(DDPG.load(str(out.policy), device="cpu"))
    assert counter["values"](batch) == pytest.approx(plain(seen), rel=1e-5)
    assert counter["values"](batch) != pytest.approx(plain(batch), rel=1e-3)
