"""The batched learners as curriculum-method learners (``Learner.separate_evaluation``): an
attempt given ``spec.eval_env`` evaluates there, not on its training environment; a training
environment that asks for values (``ValueReceiver``) gets each member's ``Q₁(s, μ(s))``; and
``acg``'s ``uniform`` and Syllabus's PLR run end to end with ``batched-sac`` (real MuJoCo)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

pytest.importorskip("jax")

from acg_batched import BatchedDDPGLearner, BatchedSACLearner

from acg_core.config.resolve import load_config
from acg_core.interfaces import NullContext
from acg_core.session.run import run_method

from .helpers import TINY, pendulum, spec

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("cls", [BatchedDDPGLearner, BatchedSACLearner])
def test_an_attempt_evaluates_on_its_spec_eval_env(tmp_path: Path, cls) -> None:
    learner = cls(**TINY)
    assert learner.separate_evaluation
    prior = learner.learn(spec(tmp_path, "prior", seed=1, budget=200), pendulum(), NullContext())
    easy, hard = pendulum(0.3, 0.3), pendulum(1.1, 1.1)
    base = spec(tmp_path, "t", seed=2, budget=200, prior=prior.policy, make_env=easy)
    on_target = dataclasses.replace(base, eval_env=hard)
    out = learner.learn(on_target, easy, NullContext())
    # its t = 0 evaluation is the prior's on the target, as the learner evaluates it there
    target_spec = spec(tmp_path, "e", seed=2, prior=prior.policy, make_env=hard)
    assert out.curve[0][1] == learner.evaluate(target_spec, hard).mean_return
    assert out.curve[0][1] != learner.evaluate(base, easy).mean_return


CONFIG = """\
[run]
seed = 3
budget = 300
initial_budget = 300
scratch_budget = 300
threshold = 1e9

[space]
initial = { length1 = 0.3, length2 = 0.3 }
target = { length1 = 0.9, length2 = 0.9 }
n = 2

[parametriser]
name = "pendulum"
preset = "gymnasium"

[simulator]
name = "mujoco"

[learner]
name = "batched-sac"
eval_every = 100
eval_episodes = 1
learning_starts = 50
batch_size = 32
buffer_size = 500
net_arch = [16, 16]

[study]
methods = ["uniform"]
curriculum_budget = 300
"""


def test_uniform_curriculum_trains_batched_sac(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text(CONFIG)
    result = run_method(load_config(path), tmp_path / "run", "uniform")
    assert result.status == "unsolved"
    (row,) = result.tasks
    assert row.timesteps == result.totals.search_timesteps == 300
    # evaluated on the target (its own environment), counted apart from training
    assert result.totals.eval_timesteps is not None and result.totals.eval_timesteps > 0


class _Receiving:
    """A training environment that asks for value estimates (a ValueReceiver), recording
    the function it is handed; otherwise the pendulum."""

    accepts_values = True

    def __init__(self, env) -> None:
        self.env, self.values = env, None
        self.resets_with_values: list[bool] = []
        self.observation_space, self.action_space = env.observation_space, env.action_space

    def accept_values(self, values) -> None:
        self.values = values

    def reset(self, **kwargs):
        self.resets_with_values.append(self.values is not None)
        return self.env.reset(**kwargs)

    def step(self, action):
        return self.env.step(action)

    def close(self) -> None:
        self.env.close()


@pytest.mark.parametrize("cls", [BatchedDDPGLearner, BatchedSACLearner])
def test_a_value_receiver_gets_the_members_critic(tmp_path: Path, cls) -> None:
    import numpy as np
    from acg_batched.policy import read_policy

    envs: list[_Receiving] = []
    factory = pendulum()

    def make_env():
        envs.append(_Receiving(factory()))
        return envs[-1]

    learner = cls(**TINY)
    specs = [spec(tmp_path, f"m{i}", seed=i, budget=300) for i in range(2)]
    outs = dict(learner.learn_batch(specs, [make_env, make_env], [NullContext()] * 2))
    training = [e for e in envs if e.values is not None]
    assert len(training) == 2  # each member's training environment, not the evaluation's
    assert all(all(e.resets_with_values) for e in training)  # handed before the first episode
    obs = np.random.default_rng(0).normal(size=(5, 8)).astype(np.float32)
    for env, index in zip(training, (0, 1), strict=True):
        arrays, header = read_policy(outs[index].policy)
        x = obs
        n = len(header.net_arch)
        for i in range(n + 1):
            x = x @ arrays[f".actor[{i}][0]"] + arrays[f".actor[{i}][1]"]
            x = np.maximum(x, 0) if i < n else np.tanh(x)
        q = np.concatenate([obs, x], axis=1)
        for i in range(n + 1):
            q = q @ arrays[f".critic[{i}][0]"] + arrays[f".critic[{i}][1]"]
            q = np.maximum(q, 0) if i < n else q
        np.testing.assert_allclose(env.values(obs), q[:, 0], rtol=1e-5, atol=1e-5)
    assert training[0].values(obs) != training[1].values(obs)  # each its own member's


def test_prioritised_level_replay_scores_with_batched_sacs_critic(tmp_path: Path) -> None:
    """Syllabus's PLR asks its training environment's learner for values (a ValueReceiver):
    with batched-sac it runs, moving between tasks."""
    import json
    import sqlite3

    pytest.importorskip("syllabus", reason="syllabus-rl is the extra acg[syllabus]")
    path = tmp_path / "plr.toml"
    text = CONFIG.replace("budget = 300", "budget = 600").replace('["uniform"]', '["plr"]')
    path.write_text(text + '\n[curricula.plr]\nname = "syllabus-plr"\nnum_steps = 32\n')
    result = run_method(load_config(path), tmp_path / "run", "plr")
    assert result.tasks[0].timesteps == result.totals.search_timesteps == 600
    with sqlite3.connect(tmp_path / "run" / "run.sqlite") as db:
        info = json.loads(db.execute("SELECT info FROM attempts").fetchone()[0])
    trained = info["curriculum"]["trained"]
    assert sum(trained.values()) == 600 and len(trained) > 1
