"""Zero-shot screening with the real parts: SB3 DDPG on the double inverted pendulum on MuJoCo.

The screened return must be the attempt's own t = 0 evaluation (same model from the same spec,
same seed, same episodes), so that a task screening shows at the threshold is exactly a task
its attempt solves at timestep 0. Tiny budgets: the priors are barely trained, which does not
matter for equality.
"""

from __future__ import annotations

import dataclasses
import json
import sqlite3
from pathlib import Path

import pytest
from acg_sb3 import DDPGLearner

from acg_core.config.loader import parse_config
from acg_core.interfaces import AttemptSpec, EnvFactory, NullContext
from acg_core.results import Curriculum
from acg_core.session.run import run_method
from acg_core.task import Task
from acg_core.testing.learner_checks import check_learner_evaluates

TINY = dict(eval_every=100, eval_episodes=2, learning_starts=50, batch_size=32)


def _factory(length1: float, length2: float) -> EnvFactory:
    from acg_pendulum import MujocoSimulator, PendulumParametriser

    task = Task.of({"length1": length1, "length2": length2})
    return EnvFactory(
        MujocoSimulator(), task, PendulumParametriser(preset="gymnasium").physics(task)
    )


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_ddpg_passes_the_evaluate_contract_on_the_pendulum(tmp_path: Path) -> None:
    check_learner_evaluates(DDPGLearner(**TINY), _factory(0.3, 0.3), tmp_path, 300, 1e9)


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_screened_return_is_the_transfer_attempts_first_evaluation(tmp_path: Path) -> None:
    learner = DDPGLearner(**TINY)
    source, target = _factory(0.3, 0.3), _factory(0.7, 0.5)
    prior = learner.learn(
        AttemptSpec(source.task, 300, 0, 1e9, str(tmp_path / "prior")), source, NullContext()
    )
    spec = AttemptSpec(
        target.task, 300, 11, 1e9, str(tmp_path / "attempt"), prior.policy, source.task
    )
    screened = learner.evaluate(spec, target)
    assert screened.eval_timesteps > 0 and screened.episodes == 2
    attempt = learner.learn(spec, target, NullContext())
    assert attempt.curve[0] == (0, screened.mean_return)  # exactly, not approximately
    # at a threshold the screened return reaches, the attempt is solved at 0 by that evaluation
    at = AttemptSpec(
        target.task,
        300,
        11,
        screened.mean_return,
        str(tmp_path / "solved"),
        prior.policy,
        source.task,
    )
    solved = learner.learn(at, target, NullContext())
    assert solved.solved and solved.timesteps == 0 and solved.curve == ((0, screened.mean_return),)
    other_seed = learner.evaluate(dataclasses.replace(spec, seed=12), target)
    assert other_seed.mean_return != screened.mean_return  # the seed is the evaluation's


@pytest.mark.timeout(600)
def test_plan_on_the_pendulum_records_the_attempts_own_t0_returns(tmp_path: Path) -> None:
    """Through the engine: every screened return in curriculum.json equals the stored
    attempt's t = 0 evaluation on that task (threshold 0: π₀ and the target solve at once)."""
    data = {
        "run": {"seed": 3, "budget": 200, "initial_budget": 200, "threshold": 0.0},
        "space": {
            "initial": {"length1": 0.3, "length2": 0.3},
            "target": {"length1": 0.5, "length2": 0.5},
            "n": 2,
        },
        "parametriser": {"name": "pendulum", "preset": "gymnasium"},
        "simulator": {"name": "mujoco"},
        "learner": {"name": "ddpg", **TINY, "evaluate_prior": True},
        "search": {"screen": True, "exact_skip": False},
    }
    result = run_method(parse_config(data, path="tiny.toml"), tmp_path, "plan")
    assert isinstance(result, Curriculum) and result.status == "solved"
    screening = {r.label: r.mean_return for r in result.iterations[0].screening}
    assert set(screening) == {"0.3-0.5", "0.5-0.3", "0.5-0.5"}
    with sqlite3.connect(tmp_path / "run.sqlite") as db:
        rows = db.execute("SELECT label, curve FROM attempts WHERE method = 'plan'").fetchall()
    assert rows  # the target at least
    for label, curve in rows:
        t0, ret = json.loads(curve)[0]
        assert t0 == 0 and ret == screening[label]
    assert result.execution is not None and result.execution.screening_eval_timesteps
