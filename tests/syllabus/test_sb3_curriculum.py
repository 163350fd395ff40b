"""The contract on real parts: SB3 DDPG on the MuJoCo double pendulum, trained under Syllabus's
prioritised level replay (scored with the critic) for a tiny budget, interrupted mid-training
and resumed: the attempt is trained again from its start, then reused (docs/curricula.md)."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from acg_core.config.resolve import load_config
from acg_core.events import AttemptFinished, AttemptProgressed, AttemptStarted
from acg_core.session.run import run_method

pytest.importorskip("mujoco")
pytest.importorskip("stable_baselines3")

CONFIG = """\
[run]
seed = 3
budget = 600
initial_budget = 600
scratch_budget = 600
threshold = 1e9          # unreachable: the whole budget is trained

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
name = "ddpg"
eval_every = 200
eval_episodes = 1
learning_starts = 100
policy_kwargs = { net_arch = [16, 16] }

[study]
methods = ["plr"]
curriculum_budget = 600

[curricula.plr]
name = "syllabus-plr"
num_steps = 32
"""


@pytest.mark.slow
def test_ddpg_under_plr_is_interrupted_and_resumed(tmp_path: Path):
    path = tmp_path / "c.toml"
    path.write_text(CONFIG)
    cfg = load_config(path)
    events: list[object] = []

    def interrupt_at_400(event):
        events.append(event)
        if isinstance(event, AttemptProgressed) and event.timesteps >= 400:
            raise KeyboardInterrupt

    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_method(cfg, run, "plr", listeners=[interrupt_at_400])
    assert any(isinstance(e, AttemptStarted) for e in events)
    with sqlite3.connect(run / "run.sqlite") as db:
        assert db.execute("SELECT COUNT(*) FROM attempts").fetchone()[0] == 0

    events.clear()
    result = run_method(cfg, run, "plr", resume=True, listeners=[events.append])
    started = [e for e in events if isinstance(e, AttemptStarted)]
    assert len(started) == 1 and started[0].task.label == "0.9-0.9"
    assert result.status == "unsolved"
    row = result.tasks[0]
    assert row.timesteps == result.totals.search_timesteps == 600
    # evaluation on the target is counted apart: 3 evaluations of one episode
    assert result.totals.eval_timesteps is not None and result.totals.eval_timesteps > 0
    with sqlite3.connect(run / "run.sqlite") as db:
        info = json.loads(db.execute("SELECT info FROM attempts").fetchone()[0])
    trained = info["curriculum"]["trained"]
    assert sum(trained.values()) == 600 and set(trained) <= {
        "0.3-0.3",
        "0.3-0.9",
        "0.9-0.3",
        "0.9-0.9",
    }
    assert len(trained) > 1  # PLR moved between tasks

    events.clear()
    again = run_method(cfg, run, "plr", resume=True, listeners=[events.append])
    assert not [e for e in events if isinstance(e, AttemptStarted)]
    assert [e.reused for e in events if isinstance(e, AttemptFinished)] == [True]
    assert again.tasks[0].timesteps == 600
