"""``[learner] hyperparams = "zoo"`` through the command line: ``acg config check --show``
prints each option's source, a refusal is one line (exit 2), and ``acg plan`` trains with the
zoo's settings and records them resolved (no ``hyperparams`` left: the fingerprint names the
values, not the zoo's version)."""

from __future__ import annotations

import importlib.util
import json
import sqlite3
from pathlib import Path

import pytest

from acg_core.testing.kit import acg, error_line, to_toml

if importlib.util.find_spec("rl_zoo3") is None:
    pytest.skip("RL Zoo (rl_zoo3, the extra acg[zoo]) is not installed", allow_module_level=True)


def cartpole(**learner: object) -> dict:
    return {
        "run": {"seed": 0, "budget": 256, "initial_budget": 256, "threshold": 500.0},
        "space": {"initial": {"length": 0.5}, "target": {"length": 1.0}, "n": 2},
        "parametriser": {"name": "gymnasium", "env_id": "CartPole-v1"},
        "simulator": {"name": "gymnasium"},
        "learner": {"name": "ppo", "hyperparams": "zoo", "eval_every": 128, **learner},
    }


def write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "zoo.toml"
    path.write_text(to_toml(data))
    return path


def test_config_check_show_names_each_options_source(tmp_path):
    res = acg("config", "check", write(tmp_path, cartpole(n_epochs=5)), "--show")
    assert res.exit_code == 0, res.output
    out = res.output
    assert "from rl_zoo3 " in out and "ppo.yml [CartPole-v1]" in out
    lines = {line.split("=")[0].strip(): line for line in out.splitlines() if "=" in line}
    assert '"lin_0.001"  (zoo)' in lines["learning_rate"]
    assert "8  (zoo)" in lines["n_envs"]
    assert "5  (user)" in lines["n_epochs"]  # the user's key overrides the zoo's 20
    assert "(default)" in lines["vec_env"]
    assert "suggested budget: 100,000 timesteps (not applied)" in out


def test_an_env_the_zoo_lacks_is_one_line_naming_near_ids(tmp_path):
    data = cartpole()
    data["parametriser"]["env_id"] = "Acrobot-v1"
    data["learner"]["name"] = "ddpg"  # the zoo has no DDPG entry for a discrete env
    data["space"] = {"initial": {"LINK_LENGTH_1": 1.0}, "target": {"LINK_LENGTH_1": 1.2}, "n": 2}
    line = error_line(acg("config", "check", write(tmp_path, data)))
    assert "learner.hyperparams" in line and "Acrobot-v1" in line


def test_hyperparams_needs_the_gymnasium_parametriser(tmp_path):
    data = cartpole()
    data["parametriser"] = {"name": "pendulum"}
    data["simulator"] = {"name": "mujoco"}
    data["space"] = {"initial": {"length1": 0.3}, "target": {"length1": 0.5}, "n": 2}
    line = error_line(acg("config", "check", write(tmp_path, data)))
    assert "learner.hyperparams = 'zoo'" in line and "gymnasium" in line


def test_an_unknown_source_is_one_line(tmp_path):
    line = error_line(acg("config", "check", write(tmp_path, cartpole(hyperparams="tuned"))))
    assert "learner.hyperparams = 'tuned': unknown source of hyperparameters" in line


@pytest.mark.slow
def test_plan_trains_with_the_zoos_settings_and_records_them_resolved(tmp_path):
    res = acg("plan", write(tmp_path, cartpole()), "--out", tmp_path / "run", "--plain")
    # 256 timesteps do not solve CartPole (exit 1: the run finished, the target not reached)
    assert res.exit_code == 1 and "not solved from scratch" in res.output, res.output
    with sqlite3.connect(tmp_path / "run" / "run.sqlite") as db:
        (text,) = db.execute("SELECT value FROM meta WHERE key = 'config'").fetchone()
    learner = json.loads(text)["learner"]
    assert "hyperparams" not in learner
    assert learner["n_envs"] == 8 and learner["learning_rate"] == "lin_0.001"
    assert learner["n_steps"] == 32 and learner["eval_every"] == 128
    curriculum = json.loads((tmp_path / "run" / "curriculum.json").read_text())
    # n_envs = 8 from the zoo: timesteps as SB3 counts them, the budget a multiple of 8
    assert curriculum["totals"]["search_timesteps"] == 256
