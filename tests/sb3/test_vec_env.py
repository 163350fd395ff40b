"""``n_envs`` and ``vec_env``: timesteps counted as SB3 counts them (a step of ``n`` environments
is ``n`` timesteps), the budget never passed (an attempt takes ``budget // n * n``), evaluations
at the first step that reaches each multiple of ``eval_every``, every environment seeded from
the attempt's seed (the same result twice, and from one process or many), replay buffers carried
between attempts of the same ``n_envs``; bad values refused in one line (docs/learners.md,
"Vectorised and normalised training")."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import pytest
from acg_sb3 import DDPGLearner, PPOLearner

from acg_core.errors import OptionError
from acg_core.interfaces import NullContext
from acg_core.testing.kit import Project, error_line

from .sb3_helpers import point_factory, spec

PPO = dict(n_steps=32, batch_size=32, eval_every=75, eval_episodes=1)


def sb3_timesteps(policy: str) -> int:
    """The ``num_timesteps`` SB3 recorded in the policy zip: what it took."""
    with zipfile.ZipFile(policy) as archive:
        return int(json.loads(archive.read("data"))["num_timesteps"])


@pytest.mark.parametrize("vec_env", ["dummy", "subproc"])
def test_timesteps_budget_and_cadence_with_two_environments(tmp_path: Path, vec_env: str) -> None:
    learner = PPOLearner(n_envs=2, vec_env=vec_env, **PPO)
    out = learner.learn(spec(tmp_path, budget=301), point_factory(), NullContext())
    assert out.timesteps == sb3_timesteps(str(out.policy)) == 300  # 301 // 2 * 2, never 302
    # the first step at or past each multiple of 75, and the last step within the budget
    assert [t for t, _ in out.curve] == [76, 150, 226, 300]
    assert not out.solved


@pytest.mark.slow
def test_same_seed_same_attempt_in_one_process_or_many(tmp_path: Path) -> None:
    runs = [
        PPOLearner(n_envs=2, vec_env=vec, **PPO).learn(
            spec(tmp_path, f"{vec}-{i}", budget=200, seed=4), point_factory(), NullContext()
        )
        for vec in ("dummy", "subproc")
        for i in range(2)
    ]
    dummy, again, subproc, subproc_again = runs
    assert dummy.curve == again.curve and subproc.curve == subproc_again.curve
    assert [t for t, _ in dummy.curve] == [t for t, _ in subproc.curve] == [76, 150, 200]
    assert dummy.timesteps == subproc.timesteps == 200
    # the point mass returns float64 observations; SubprocVecEnv keeps them, DummyVecEnv
    # stores them as the space's float32: the returns agree to float32 precision
    for (_, a), (_, b) in zip(dummy.curve, subproc.curve, strict=True):
        assert a == pytest.approx(b, rel=1e-4, abs=1e-3)


def test_every_environment_is_seeded_from_the_attempt_seed(tmp_path: Path) -> None:
    from acg_sb3.vecenv import make_training_env

    learner = PPOLearner(n_envs=3, **PPO)
    built = learner.build_model(
        spec(tmp_path, seed=11), make_training_env(point_factory(), learner.options).env
    )
    assert built.env.num_envs == 3 and built.n_envs == 3
    assert list(built.env._seeds) == [11, 12, 13]  # VecEnv.seed: seed + i, used at the first reset


def test_off_policy_learner_carries_its_buffer_with_several_environments(tmp_path: Path) -> None:
    options = dict(
        n_envs=3,
        eval_every=60,
        eval_episodes=1,
        learning_starts=30,
        batch_size=16,
        buffer_size=600,
        carry_replay_buffer=True,
    )
    learner = DDPGLearner(**options)
    prior = learner.learn(spec(tmp_path, "prior", budget=100), point_factory(), NullContext())
    assert prior.timesteps == sb3_timesteps(str(prior.policy)) == 99
    out = learner.learn(
        spec(tmp_path, "next", budget=100, prior=str(prior.policy)), point_factory(), NullContext()
    )
    assert out.timesteps == 99 and out.curve[0][0] == 0  # the prior's evaluation, then training
    # a learner with another n_envs has another buffer shape (buffer_size // n_envs rows)
    other = DDPGLearner(**{**options, "n_envs": 2})
    with pytest.raises(ValueError, match="same buffer_size, n_envs and spaces"):
        other.learn(
            spec(tmp_path, "other", budget=100, prior=str(prior.policy)),
            point_factory(),
            NullContext(),
        )


def test_a_budget_below_one_step_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="smaller than n_envs = 4"):
        PPOLearner(n_envs=4, **PPO).learn(spec(tmp_path, budget=3), point_factory(), NullContext())


@pytest.mark.parametrize(
    ("key", "value", "accepted"),
    [
        ("n_envs", 0, "an integer from 1 to 64"),
        ("n_envs", 65, "an integer from 1 to 64"),
        ("n_envs", 2.0, "an integer from 1 to 64"),
        ("n_envs", True, "an integer from 1 to 64"),
        ("vec_env", "fork", '"dummy" or "subproc"'),
        ("normalize", "yes", "true, false, or a table"),
    ],
)
def test_bad_values_are_refused(key: str, value: object, accepted: str) -> None:
    with pytest.raises(OptionError) as err:
        PPOLearner(**{key: value})
    assert err.value.key == key and accepted in str(err.value)


def test_config_check_refuses_bad_values_in_one_line(tmp_path: Path) -> None:
    project = Project(tmp_path, "tiny-gymnasium", learner={"n_envs": 100})
    line = error_line(project.acg("config", "check", "CONFIG"))
    assert "learner.n_envs = 100" in line and "an integer from 1 to 64" in line
    project = Project(tmp_path / "b", "tiny-gymnasium", learner={"vec_env": "threads"})
    line = error_line(project.acg("config", "check", "CONFIG"))
    assert "learner.vec_env = 'threads'" in line and '"subproc"' in line


def test_a_curriculums_training_environment_takes_one_environment(tmp_path: Path) -> None:
    import dataclasses

    # a curriculum method's attempt: trained on its switching environment, evaluated apart
    attempt = dataclasses.replace(spec(tmp_path), eval_env=point_factory())
    with pytest.raises(ValueError, match="set n_envs = 1 for curriculum methods"):
        PPOLearner(n_envs=2, **PPO).learn(attempt, point_factory(), NullContext())
