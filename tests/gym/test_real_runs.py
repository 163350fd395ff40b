"""Tiny-budget real runs: Algorithm 1 with SB3's DDPG on gymnasium's continuous families, and
``acg train`` replaying the curriculum found, through the CLI. Thresholds are set so low that
the first evaluation solves: what is checked is that real training, transfer and the records
work end to end, not what is learned."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from acg_core.cli import app

pytestmark = pytest.mark.slow
runner = CliRunner()

FAMILIES = {
    "Pendulum-v1": ({"m": 1.0, "l": 1.0}, {"m": 1.5, "l": 1.3}),
    "MountainCarContinuous-v0": ({"power": 0.0015}, {"power": 0.001}),
    "InvertedPendulum-v5": ({"pole_mass": 5.02}, {"pole_mass": 10.0}),
}


def _toml(env_id: str, tmp_path) -> str:
    initial, target = FAMILIES[env_id]

    def table(d: dict) -> str:
        return "{ " + ", ".join(f"{k} = {v}" for k, v in d.items()) + " }"

    path = tmp_path / f"{env_id}.toml"
    path.write_text(
        f"""
[run]
budget = 200
initial_budget = 200
scratch_budget = 200
threshold = -1e9
[space]
initial = {table(initial)}
target = {table(target)}
n = 2
[parametriser]
name = "gymnasium"
env_id = "{env_id}"
[simulator]
name = "gymnasium"
[learner]
name = "ddpg"
eval_every = 100
eval_episodes = 1
learning_starts = 50
"""
    )
    return str(path)


@pytest.mark.parametrize("env_id", sorted(FAMILIES))
def test_plan_runs_end_to_end(env_id, tmp_path):
    cfg = _toml(env_id, tmp_path)
    res = runner.invoke(app, ["plan", cfg, "--out", str(tmp_path / "run"), "--plain"])
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "run" / "curriculum.json").read_text())
    assert data["status"] == "solved" and len(data["curriculum"]) == 2
    assert all((tmp_path / "run" / step["policy"]).exists() for step in data["curriculum"])


def test_train_replays_a_real_curriculum(tmp_path):
    cfg = _toml("Pendulum-v1", tmp_path)
    assert (
        runner.invoke(app, ["plan", cfg, "--out", str(tmp_path / "run"), "--plain"]).exit_code == 0
    )
    out = tmp_path / "tr"
    res = runner.invoke(
        app, ["train", str(tmp_path / "run" / "curriculum.json"), "--seeds", "1", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    result = json.loads((out / "train.json").read_text())
    paths = {p["method"]: p for p in result["runs"][0]["paths"]}
    assert {m: p["status"] for m, p in paths.items()} == {
        "curriculum": "solved",
        "direct": "solved",
        "scratch": "solved",
    }
    # the curriculum's transfer starts from π₀'s policy file, which the learner really read
    assert paths["curriculum"]["steps"][1]["prior"] == "1-1"
