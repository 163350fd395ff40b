"""One reward threshold means the same on every task: a linear-quadratic regulator designed
on the analytic model balances every task of the grid on both backends, and earns the same
near-maximal return (9,360 is the most a 1000-step episode can earn), while doing nothing
earns far below the threshold on every task."""

from __future__ import annotations

import numpy as np
import pytest
from acg_pendulum import DoubleInvertedPendulumEnv, PendulumParametriser, paper_grid
from acg_pendulum.linear import linearise, lqr_gain

from acg_core.task import Task

THRESHOLD = 9100.0  # pybullet_envs' reward threshold for its 1000-step episodes
BEST = 1000 * (10.0 - 0.64)


def _episode(env: DoubleInvertedPendulumEnv, gain: np.ndarray | None, seed: int) -> float:
    env.reset(seed=seed)
    total, force = 0.0, env.constants["motor_force"]
    while True:
        if gain is None:
            action = 0.0
        else:
            q, v = env.sim.get_state()
            action = float(np.clip(-gain @ np.concatenate([q, v]) / force, -1.0, 1.0))
        _, reward, terminated, truncated, _ = env.step(np.array([action], dtype=np.float32))
        total += reward
        if terminated or truncated:
            return total


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["roboschool", "gymnasium"])
def test_lqr_reaches_the_threshold_on_every_task(backend: str, preset: str) -> None:
    tasks = paper_grid() if preset == "roboschool" else paper_grid()[::6]
    returns = {}
    for task in tasks:
        physics = PendulumParametriser(preset=preset).physics(task)
        env = DoubleInvertedPendulumEnv(backend=backend, **physics)
        gain = lqr_gain(linearise(physics), env.dt)
        returns[task.label] = _episode(env, gain, seed=1)
        env.close()
    assert min(returns.values()) >= THRESHOLD, returns
    assert max(returns.values()) <= BEST + 1e-6
    assert np.ptp(list(returns.values())) < 20.0, returns  # the same score on every task


def test_doing_nothing_is_far_below_the_threshold(backend: str) -> None:
    for task in paper_grid()[::4]:
        env = DoubleInvertedPendulumEnv(backend=backend, **PendulumParametriser().physics(task))
        assert _episode(env, None, seed=1) < 0.2 * THRESHOLD, task.label
        env.close()


def test_lqr_balances_the_hard_variant_up_to_its_target(backend: str) -> None:
    """examples/hard.toml stretches the lengths to 1.5 m on gymnasium's constants: the
    regulator still earns the threshold on its target, its corners and its diagonal, so a
    failed attempt there is the learner's, not an impossible task's."""
    values = (0.3, 0.7, 1.1, 1.5)
    tasks = [
        Task.of({"length1": a, "length2": b})
        for a in values
        for b in values
        if a == b or {a, b} <= {0.3, 1.5}
    ]
    for task in tasks:
        physics = PendulumParametriser(preset="gymnasium").physics(task)
        env = DoubleInvertedPendulumEnv(backend=backend, **physics)
        gain = lqr_gain(linearise(physics), env.dt)
        assert _episode(env, gain, seed=1) >= THRESHOLD, task.label
        env.close()
