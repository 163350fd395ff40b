"""The learners main gained with issue 13 (PPO, A2C, DQN) under curriculum methods, on real
parts: gymnasium's CartPole-v1 as a task family (discrete actions), a tiny budget, an
unreachable threshold. Each trains on the task-switching environment and is evaluated on the
target apart; prioritised level replay scores tasks with the learner's own values (V(s) for
PPO/A2C, max Q for DQN)."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from acg_core.config.resolve import load_config
from acg_core.session.run import run_method

pytest.importorskip("stable_baselines3")
pytest.importorskip("syllabus")

CONFIG = """\
[run]
seed = 5
budget = 512
initial_budget = 512
scratch_budget = 512
threshold = 1e9          # unreachable: the whole budget is trained

[space]
initial = {{ length = 0.5, masspole = 0.1 }}
target = {{ length = 1.5, masspole = 0.5 }}
n = 2

[parametriser]
name = "gymnasium"
env_id = "CartPole-v1"

[simulator]
name = "gymnasium"

[learner]
name = "{learner}"
eval_every = 256
eval_episodes = 1
{extra}

[study]
methods = ["{method}"]
curriculum_budget = 512

[curricula.{method}]
name = "{plugin}"
{options}
"""

LEARNERS = {
    "ppo": "n_steps = 64\nbatch_size = 32\nn_epochs = 2",
    "a2c": "n_steps = 8",
    "dqn": "learning_starts = 64\ntrain_freq = 16",
}


@pytest.mark.slow
@pytest.mark.parametrize("learner", sorted(LEARNERS))
@pytest.mark.parametrize(
    ("method", "plugin", "options"),
    [("uni", "uniform", ""), ("plr", "syllabus-plr", "num_steps = 32")],
)
def test_learner_trains_under_a_curriculum_and_is_evaluated_on_the_target(
    tmp_path: Path, learner: str, method: str, plugin: str, options: str
):
    path = tmp_path / "c.toml"
    path.write_text(
        CONFIG.format(
            learner=learner, extra=LEARNERS[learner], method=method, plugin=plugin, options=options
        )
    )
    result = run_method(load_config(path), tmp_path / "run", method)
    assert result.status == "unsolved"
    row = result.tasks[0]
    assert row.label == "1.5-0.5" and row.timesteps == result.totals.search_timesteps == 512
    # two evaluations on the target, of one episode each, counted apart from training
    assert result.totals.eval_timesteps is not None and result.totals.eval_timesteps > 0
    with sqlite3.connect(tmp_path / "run" / "run.sqlite") as db:
        info = json.loads(db.execute("SELECT info FROM attempts").fetchone()[0])
    trained = info["curriculum"]["trained"]
    assert sum(trained.values()) == 512
    assert len(trained) > 1  # the curriculum moved the agent between tasks
