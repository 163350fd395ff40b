"""A tiny real DDPG transfer on Ray: the prior and its replay buffer travel as bytes, the new
policy and its replay buffer come back, and the outcome is the serial one."""

from __future__ import annotations

from pathlib import Path

import pytest

from acg_core.config.components import build_components
from acg_core.config.loader import parse_config
from acg_core.execution import AttemptJob, SerialExecutor
from acg_core.files import sha256_of
from acg_core.interfaces import AttemptSpec
from acg_core.task import Task

pytestmark = [pytest.mark.slow, pytest.mark.timeout(600)]

TINY = {
    "name": "ddpg",
    "eval_every": 100,
    "eval_episodes": 1,
    "learning_starts": 50,
    "batch_size": 32,
    "carry_replay_buffer": True,
    "policy_kwargs": {"net_arch": [16, 16]},
}


def _jobs(run: Path, folder: str, prior: str | None):
    """One attempt in the run directory ``run``, its policy in ``run/folder``; ``prior`` is a
    stored (relative) policy path."""
    cfg = parse_config(
        {
            "run": {"budget": 200, "threshold": 1e9},
            "space": {"initial": {"length1": 0.3}, "target": {"length1": 0.5}, "n": 2},
            "parametriser": {"name": "pendulum", "preset": "gymnasium"},
            "simulator": {"name": "mujoco"},
            "learner": TINY,
        },
        path="tiny.toml",
    )
    c = build_components(cfg)
    task = Task.of({"length1": 0.5}) if prior else Task.of({"length1": 0.3})
    spec = AttemptSpec(
        task=task,
        budget=200,
        seed=7,
        threshold=1e9,
        policy_path=str(run / folder / f"attempt-{task.label}"),
        prior_policy=str(run / prior) if prior else None,
        prior_task=Task.of({"length1": 0.3}) if prior else None,
    )
    (run / folder).mkdir(parents=True, exist_ok=True)
    env = c.env_factory(task)
    return [AttemptJob("plan", 1, spec, c.learner, env, f"k-{task.label}", str(run), "ddpg")]


def test_a_real_transfer_on_ray_matches_the_serial_one(tmp_path, ray_executor):
    pytest.importorskip("stable_baselines3")
    run = tmp_path / "run"
    (prior,) = SerialExecutor().run(_jobs(run, "prior", None), lambda e: None)
    assert prior.error is None, prior.error
    assert len(list((run / "prior").iterdir())) == 2  # the policy and its replay buffer
    outcomes = {}
    for name, executor in (("serial", SerialExecutor()), ("ray", ray_executor)):
        (attempt,) = executor.run(_jobs(run, name, prior.policy), lambda e: None)
        assert attempt.error is None, attempt.error
        assert attempt.policy is not None and Path(attempt.policy).parent == Path(name)
        assert attempt.prior_policy == prior.policy
        outcomes[name] = (
            attempt.timesteps,
            attempt.curve,
            sorted(p.name for p in (run / name).iterdir()),
        )
        # the recorded checksums are those of the files the driver holds (the zip's bytes
        # carry a timestamp, so they differ between two runs; each matches its own file)
        assert attempt.files and all(sha256_of(run / f.path) == f.sha256 for f in attempt.files)
    assert outcomes["ray"] == outcomes["serial"]
