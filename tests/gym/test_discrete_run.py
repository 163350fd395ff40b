"""A real discrete-action run through the CLI: Algorithm 1 with SB3's PPO on CartPole-v1
(two pole lengths and masses, 2 x 2 tasks), TensorBoard on. The settings are
examples/cartpole.toml's with a threshold of 150 instead of 475 and budgets to match, so that
learning (not a lowered bar of -1e9) solves the tasks: measured 0.5-0.1 from scratch at 2,000
timesteps, then the target by direct transfer at its t = 0 evaluation, in about 12 s on the
2-core machine."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from acg_core.cli import app

pytestmark = pytest.mark.slow
runner = CliRunner()

CONFIG = """
[run]
seed = 0
budget = 4000
initial_budget = 8000
threshold = 150.0
[space]
initial = { length = 0.5, masspole = 0.1 }
target = { length = 1.0, masspole = 0.3 }
n = 2
[parametriser]
name = "gymnasium"
env_id = "CartPole-v1"
[simulator]
name = "gymnasium"
[learner]
name = "ppo"
n_steps = 256
batch_size = 64
n_epochs = 20
gamma = 0.98
gae_lambda = 0.8
learning_rate = 0.001
eval_every = 1000
eval_episodes = 3
tensorboard = true
"""


@pytest.mark.timeout(120)
def test_ppo_plans_a_cartpole_curriculum_with_tensorboard_logs(tmp_path):
    pytest.importorskip("tensorboard")
    cfg = tmp_path / "cartpole.toml"
    cfg.write_text(CONFIG)
    run = tmp_path / "run"
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(run), "--plain"])
    assert res.exit_code == 0, res.output
    data = json.loads((run / "curriculum.json").read_text())
    assert data["status"] == "solved"
    steps = data["curriculum"]
    assert steps[0]["label"] == "0.5-0.1" and steps[-1]["label"] == "1-0.3"
    assert 0 < steps[0]["timesteps"] <= 8000  # learned from scratch, not at t = 0
    assert all((run / step["policy"]).is_file() for step in steps)
    # one TensorBoard run per attempt that trained (π₀ and every attempt not solved at its
    # t = 0 evaluation), under the run directory, named by method, iteration, task and seed
    trained = [(0, "initial", steps[0]["label"])] + [
        (it_index, "plan", a["label"])
        for it_index, it in enumerate(data["iterations"], start=1)
        for a in it["attempts"]
        if a["timesteps"] > 0
    ]
    logs = sorted((run / "tensorboard").iterdir())
    assert len(logs) == len(trained), [p.name for p in logs]
    for (iteration, method, label), log in zip(sorted(trained), logs, strict=True):
        assert log.name.startswith(f"{method}-{iteration:02d}-{label}-s") and log.name.endswith(
            "_1"
        )
        assert any(log.glob("events.out.tfevents.*")), log
