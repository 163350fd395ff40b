"""The batched learners as curriculum-method learners (``Learner.separate_evaluation``): an
attempt given ``spec.eval_env`` evaluates there, not on its training environment; and
``acg``'s ``uniform`` curriculum runs end to end with ``batched-sac`` (real MuJoCo)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

pytest.importorskip("jax")

from acg_batched import BatchedDDPGLearner, BatchedSACLearner

from acg_core.config import load_config
from acg_core.interfaces import NullContext
from acg_core.run import run_method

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
