"""One real learning run: the default learner (DDPG, torch, shipped defaults) solves the
pendulum family's initial task from scratch within a stated budget.

Task: ``acg/DoubleInvertedPendulum-v0`` with L1 = L2 = 0.3 m on MuJoCo, the ``gymnasium``
constants preset (gymnasium's ``InvertedDoublePendulum-v5`` physics), threshold 9100 of a best
possible ~9360 per 1000-step episode, budget 15,000 timesteps. Measured on the project's
2-core machine: solved at 8,000 timesteps in about 32 s (seed 0). A regression in transfer-free
learning, evaluation or the defaults shows up here as "not solved".
"""

from __future__ import annotations

from pathlib import Path

import pytest
from acg_sb3 import DDPGLearner

from acg_core.interfaces import AttemptSpec, EnvFactory, NullContext
from acg_core.task import Task

BUDGET = 15_000
THRESHOLD = 9100.0


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_ddpg_defaults_solve_the_initial_pendulum_task_from_scratch(tmp_path: Path) -> None:
    from acg_pendulum import MujocoSimulator, PendulumParametriser

    task = Task.of({"length1": 0.3, "length2": 0.3})
    factory = EnvFactory(
        MujocoSimulator(), task, PendulumParametriser(preset="gymnasium").physics(task)
    )
    spec = AttemptSpec(
        task=task, budget=BUDGET, seed=0, threshold=THRESHOLD, policy_path=str(tmp_path / "scratch")
    )
    ctx = NullContext()
    out = DDPGLearner().learn(spec, factory, ctx)
    assert out.solved, f"not solved within {BUDGET} timesteps; curve {out.curve}"
    assert out.timesteps <= BUDGET and out.timesteps % 1000 == 0
    assert out.curve[-1][0] == out.timesteps and out.curve[-1][1] >= THRESHOLD
    assert all(r < THRESHOLD for _, r in out.curve[:-1])  # stopped at the first solve
    # the solving evaluation alone is 5 episodes of ~1000 steps; reported, not counted
    assert out.eval_timesteps >= 5 * 900
    assert Path(out.policy).is_file()
