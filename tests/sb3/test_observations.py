"""Dict and image observations (issue 22, item 4): the SB3 learners choose the policy from the
observation space (``MultiInputPolicy`` for a ``Dict``, ``CnnPolicy`` for an image ``Box``,
else ``MlpPolicy``), ``policy = "..."`` overrides it and is refused where it cannot take the
space; scratch and transfer attempts, value estimates and carried replay buffers work on a
``Dict``; transfer compares ``Dict`` and image spaces as SB3 stores them; :class:`FiniteEnv`
names the ``Dict`` entry that is not finite."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from acg_sb3 import DDPGLearner, PPOLearner, SACLearner
from acg_sb3.policies import policy_for
from acg_sb3.values import critic_values

from acg_core.errors import NonFiniteObservation, OptionError
from acg_core.interfaces import EnvFactory, NullContext

from .observation_envs import SIDE, GoalEnv, ImageEnv, goal_factory, image_factory
from .sb3_helpers import spec

DICT_SPACE = GoalEnv().observation_space
IMAGE_SPACE = ImageEnv().observation_space
FLAT = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
ACTION = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
OFF = dict(eval_every=40, eval_episodes=1, learning_starts=20, batch_size=16, buffer_size=500)
SMALL_NET = {"net_arch": [16]}


def built_policy(learner: Any, factory: EnvFactory, tmp_path: Path) -> str:
    env = factory()
    try:
        model = learner.build_model(spec(tmp_path), env)
    finally:
        env.close()
    aliases = {cls: name for name, cls in type(model).policy_aliases.items()}
    return aliases[model.policy_class]


# -- the policy each space gets ---------------------------------------------------------------
@pytest.mark.slow  # imports Stable-Baselines3 (torch) for the image test
def test_the_policy_follows_the_observation_space() -> None:
    assert policy_for(DICT_SPACE) == "MultiInputPolicy"
    assert policy_for(IMAGE_SPACE) == "CnnPolicy"
    assert policy_for(FLAT) == "MlpPolicy"
    # a 3-d float Box is no image (SB3's is_image_space): MlpPolicy
    assert policy_for(gym.spaces.Box(0.0, 1.0, (SIDE, SIDE, 3), np.float32)) == "MlpPolicy"
    assert policy_for(DICT_SPACE, backend="jax") == "MlpPolicy"


@pytest.mark.slow
def test_each_learner_builds_the_chosen_policy(tmp_path: Path) -> None:
    assert built_policy(SACLearner(**OFF), goal_factory(), tmp_path) == "MultiInputPolicy"
    assert built_policy(PPOLearner(n_steps=32), goal_factory(), tmp_path) == "MultiInputPolicy"
    assert built_policy(PPOLearner(n_steps=32), image_factory(), tmp_path) == "CnnPolicy"
    assert built_policy(DDPGLearner(**OFF), image_factory(), tmp_path) == "CnnPolicy"


@pytest.mark.slow
def test_policy_overrides_the_choice(tmp_path: Path) -> None:
    learner = PPOLearner(n_steps=32, policy="MlpPolicy")
    learner.check_spaces(IMAGE_SPACE, ACTION, "level=0.5")  # an image flattens: accepted
    assert built_policy(learner, image_factory(), tmp_path) == "MlpPolicy"
    assert built_policy(SACLearner(policy="CnnPolicy", **OFF), image_factory(), tmp_path) == (
        "CnnPolicy"
    )


@pytest.mark.parametrize(
    ("policy", "space", "named"),
    [
        ("MlpPolicy", DICT_SPACE, "Dict("),
        ("CnnPolicy", DICT_SPACE, "Dict("),
        ("CnnPolicy", FLAT, "Box("),
        ("MultiInputPolicy", IMAGE_SPACE, "Box(0, 255, (36, 36, 3), uint8)"),
        ("CnnPolicy", gym.spaces.Box(0, 255, (20, 20, 3), np.uint8), "(20, 20, 3)"),
    ],
)
def test_a_policy_that_cannot_take_the_space_is_refused(policy: str, space: Any, named: str):
    learner = SACLearner(policy=policy)
    with pytest.raises(OptionError) as info:
        learner.check_spaces(space, ACTION, "goal_scale=0.5")
    assert info.value.key == "policy" and info.value.value == policy
    assert named in str(info.value) and "task goal_scale=0.5" in str(info.value)
    assert "\n" not in str(info.value)


def test_a_space_no_sb3_policy_takes_is_refused_naming_it() -> None:
    text_entry = gym.spaces.Dict({"position": FLAT, "mission": gym.spaces.Text(8)})
    with pytest.raises(OptionError) as info:
        PPOLearner().check_spaces(text_entry, ACTION, "goal_scale=0.5")
    assert info.value.key == "policy" and info.value.value == "MultiInputPolicy"
    assert "cannot take Text as a Dict entry" in str(info.value) and "Dict(" in str(info.value)
    assert "no SB3 policy takes this space" in str(info.value.accepted)
    with pytest.raises(OptionError, match=r"cannot take Tuple as an observation"):
        PPOLearner().check_spaces(gym.spaces.Tuple((FLAT, FLAT)), ACTION, "goal_scale=0.5")


def test_an_unknown_policy_and_a_jax_policy_are_refused() -> None:
    with pytest.raises(OptionError) as info:
        SACLearner(policy="LnMlpPolicy")
    assert info.value.key == "policy" and "MultiInputPolicy" in str(info.value.accepted)
    with pytest.raises(OptionError) as jax:
        SACLearner(policy="MultiInputPolicy", backend="jax")
    assert jax.value.key == "policy" and "MlpPolicy only" in str(jax.value)


def test_jax_refuses_a_dict_observation_naming_it() -> None:
    learner = SACLearner.__new__(SACLearner)
    learner.options = {**SACLearner().options, "backend": "jax"}  # no SBX needed to check
    with pytest.raises(OptionError) as info:
        learner.check_spaces(DICT_SPACE, ACTION, "goal_scale=0.5")
    assert info.value.key == "backend" and "Dict(" in str(info.value)


# -- attempts on a Dict observation -------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(
    "make",
    [
        lambda: SACLearner(carry_replay_buffer=True, policy_kwargs=SMALL_NET, **OFF),
        lambda: DDPGLearner(carry_replay_buffer=True, policy_kwargs=SMALL_NET, **OFF),
        lambda: PPOLearner(n_steps=32, batch_size=16, eval_every=40, eval_episodes=1),
    ],
    ids=["sac", "ddpg", "ppo"],
)
def test_dict_scratch_then_transfer_to_a_new_task(tmp_path: Path, make: Any) -> None:
    learner = make()
    prior = learner.learn(spec(tmp_path, "prior", budget=80), goal_factory(0.5), NullContext())
    assert prior.timesteps == 80 and prior.curve
    if learner.options.get("carry_replay_buffer"):
        assert prior.files and prior.files[0].endswith(".replay.npz")
    out = learner.learn(
        spec(tmp_path, "next", budget=40, prior=str(prior.policy)),
        goal_factory(1.0),
        NullContext(),
    )
    assert out.info["transfer"] is True and out.timesteps == 40


@pytest.mark.slow
def test_the_carried_dict_buffer_is_the_priors(tmp_path: Path) -> None:
    learner = SACLearner(carry_replay_buffer=True, policy_kwargs=SMALL_NET, **OFF)
    prior = learner.learn(spec(tmp_path, "prior", budget=60), goal_factory(0.5), NullContext())
    env = goal_factory(1.0)()
    try:
        model = learner.build_model(spec(tmp_path, "next", prior=str(prior.policy)), env)
    finally:
        env.close()
    buffer = model.replay_buffer
    saved = np.load(str(prior.policy) + ".replay.npz", allow_pickle=False)
    assert type(buffer).__name__ == "DictReplayBuffer" and buffer.pos == int(saved["pos"]) > 50
    np.testing.assert_array_equal(buffer.observations["goal"], saved["observations.0"])
    assert np.all(buffer.observations["goal"][: buffer.pos, 0] == np.float32([0.5, -0.5]))


@pytest.mark.slow
def test_transfer_compares_dict_spaces_field_by_field(tmp_path: Path) -> None:
    learner = SACLearner(policy_kwargs=SMALL_NET, **OFF)
    prior = learner.learn(spec(tmp_path, "prior", budget=30), goal_factory(), NullContext())
    env = goal_factory()()
    wider = gym.spaces.Dict(
        {"position": DICT_SPACE["position"], "goal": gym.spaces.Box(-5.0, 5.0, (2,), np.float32)}
    )
    env.observation_space = wider  # the FiniteEnv wrapper's space: what build_model reads
    try:
        with pytest.raises(ValueError, match=r"observation space Dict\(.*-5\.0"):
            learner.build_model(spec(tmp_path, "next", prior=str(prior.policy)), env)
    finally:
        env.close()


@pytest.mark.slow
def test_image_scratch_then_transfer_channels_first_as_sb3_stores_it(tmp_path: Path) -> None:
    learner = PPOLearner(n_steps=16, batch_size=16, n_epochs=1, eval_every=16, eval_episodes=1)
    prior = learner.learn(spec(tmp_path, "prior", budget=16), image_factory(0.5), NullContext())
    out = learner.learn(
        spec(tmp_path, "next", budget=16, prior=str(prior.policy)),
        image_factory(0.8),
        NullContext(),
    )
    assert out.info["transfer"] is True and out.timesteps == 16


@pytest.mark.slow
@pytest.mark.parametrize(
    "learner",
    [SACLearner(policy_kwargs=SMALL_NET, **OFF), PPOLearner(n_steps=32)],
    ids=["sac", "ppo"],
)
def test_value_estimates_of_dict_observations(tmp_path: Path, learner: Any) -> None:
    env = goal_factory()()
    try:
        model = learner.build_model(spec(tmp_path), env)
        observations = [env.reset(seed=s)[0] for s in range(3)]
    finally:
        env.close()
    values = critic_values(model)
    from_list = values(observations)
    stacked = {k: np.stack([o[k] for o in observations]) for k in observations[0]}
    assert len(from_list) == 3 and all(np.isfinite(from_list))
    assert list(values(stacked)) == pytest.approx(list(from_list))


# -- the finite-value check on a Dict ----------------------------------------------------------
def test_finite_env_names_the_dict_entry_that_is_not_finite() -> None:
    env = goal_factory(nan=2)()
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))
    with pytest.raises(NonFiniteObservation) as info:
        env.step(np.zeros(2, np.float32))
    text = str(info.value)
    assert "observation entry ['goal']" in text and "step 2" in text and "nan" in text
    assert "position" not in text  # the entry, not the whole observation
