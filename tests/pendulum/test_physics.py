"""The physics of the task family, on both backends: the quantities the paper's experiment
relies on (constant total mass, upright height, a reward that means the same on every task)
read back from the engines themselves, not from our own constants."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from acg_pendulum import DoubleInvertedPendulumEnv, PendulumParametriser, paper_grid
from acg_pendulum.constants import PENALTY_HEIGHT, REFERENCE_HEIGHT, TERMINATION_HEIGHT

GRID = paper_grid()
#: the corners and the centre of the grid, for the slower checks
CORNERS = tuple(
    t for t in GRID if t.label in ("0.3-0.3", "0.3-1.1", "1.1-0.3", "1.1-1.1", "0.7-0.7")
)


def _env(backend: str, task, preset: str = "roboschool", **extra) -> DoubleInvertedPendulumEnv:
    physics = PendulumParametriser(preset=preset).physics(task)
    return DoubleInvertedPendulumEnv(backend=backend, **{**physics, **extra})


def _engine_pole_masses(env: DoubleInvertedPendulumEnv) -> tuple[float, float]:
    sim = env.sim
    if env.backend_name == "mujoco":
        m = sim.model
        return float(m.body("pole1").mass[0]), float(m.body("pole2").mass[0])
    body, cid = sim.body, sim.client
    return tuple(pb.getDynamicsInfo(body, link, physicsClientId=cid)[0] for link in (1, 2))


def test_total_pole_mass_is_the_same_on_every_task(backend: str) -> None:
    totals, lowers = [], []
    for task in GRID:
        env = _env(backend, task)
        m1, m2 = _engine_pole_masses(env)
        env.close()
        totals.append(m1 + m2)
        lowers.append(m1)
    assert np.ptp(totals) < 1e-9, totals
    assert totals[0] == pytest.approx(PendulumParametriser().constants["pole_mass"], rel=1e-9)
    assert np.ptp(lowers) < 1e-9  # the split does not drift with the lengths either


@pytest.mark.parametrize("task", GRID, ids=lambda t: t.label)
def test_upright_tip_height_is_the_sum_of_the_lengths(backend: str, task) -> None:
    env = _env(backend, task)
    env.set_state([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    x_tip, y_tip = env.sim.tip()
    env.close()
    assert x_tip == pytest.approx(0.0, abs=1e-6)
    # PyBullet stores link frames in single precision
    assert y_tip == pytest.approx(task["length1"] + task["length2"], abs=1e-6)


@pytest.mark.parametrize("task", CORNERS, ids=lambda t: t.label)
def test_tip_follows_the_forward_kinematics(backend: str, task) -> None:
    env = _env(backend, task)
    rng = np.random.default_rng(3)
    l1, l2 = task["length1"], task["length2"]
    for _ in range(5):
        x, t1, t2 = rng.uniform(-0.8, 0.8), rng.uniform(-2, 2), rng.uniform(-2, 2)
        env.set_state([x, t1, t2], [0.0, 0.0, 0.0])
        expected = (
            x + l1 * np.sin(t1) + l2 * np.sin(t1 + t2),
            l1 * np.cos(t1) + l2 * np.cos(t1 + t2),
        )
        assert env.sim.tip() == pytest.approx(expected, abs=1e-6)
    env.close()


def test_at_rest_upright_reward_and_termination_are_the_same_on_every_task(backend: str) -> None:
    best = 10.0 - (REFERENCE_HEIGHT - PENALTY_HEIGHT) ** 2  # 9.36, as gymnasium's at 0.6 + 0.6
    for task in GRID:
        env = _env(backend, task)
        env.reset(seed=0)
        env.set_state([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        _, reward, terminated, truncated, info = env.step(np.zeros(1, dtype=np.float32))
        env.close()
        # an unstable equilibrium stays put for one step when nothing perturbs it
        assert not terminated and not truncated, task.label
        assert reward == pytest.approx(best, abs=1e-6), task.label
        assert info["tip_height_fraction"] == pytest.approx(1.0, abs=1e-6)
        assert info["reward_survive"] == 10.0


@pytest.mark.parametrize("fraction, ends", [(0.84, False), (0.83, True)])
def test_termination_is_at_the_same_fraction_of_the_height(
    backend: str, fraction: float, ends: bool
) -> None:
    """Gymnasium ends at ``y ≤ 1`` for a 1.2 m pendulum: here at 5/6 of ``L1 + L2``."""
    assert pytest.approx(5 / 6) == TERMINATION_HEIGHT / REFERENCE_HEIGHT
    for task in CORNERS:
        env = _env(backend, task)
        angle = float(np.arccos(fraction))  # both poles tilted together: tip at fraction · H
        env.set_state([0.0, angle, 0.0], [0.0, 0.0, 0.0])
        _, terminated, info = env.reward()
        env.close()
        assert info["tip_height_fraction"] == pytest.approx(fraction, abs=1e-6)
        assert terminated is ends, task.label
        assert (info["reward_survive"] == 0.0) is ends


def test_velocity_penalty_uses_the_preset_weights(backend: str) -> None:
    env = _env(backend, GRID[0], preset="gymnasium")
    env.set_state([0.0, 0.0, 0.0], [0.0, 2.0, -3.0])
    _, _, info = env.reward()
    env.close()
    assert info["velocity_penalty"] == pytest.approx(-(1e-3 * 4.0 + 5e-3 * 9.0))


def _rollout(env: DoubleInvertedPendulumEnv, seed: int, steps: int = 40) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    rows = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        rows.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return np.concatenate(rows)


@pytest.mark.parametrize("preset", ["roboschool", "gymnasium"])
def test_episodes_are_deterministic_for_a_seed(backend: str, preset: str) -> None:
    task = GRID[7]
    first, second = _env(backend, task, preset), _env(backend, task, preset)
    a, b = _rollout(first, 11), _rollout(second, 11)
    c = _rollout(first, 12)  # the same env, reused with another seed
    again = _rollout(first, 11)  # and back: nothing carried over from the previous episode
    first.close()
    second.close()
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, again)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_episode_truncates_after_episode_steps(backend: str) -> None:
    env = _env(backend, GRID[-1], episode_steps=3, reset_noise=0.0)
    env.reset(seed=0)
    flags = [env.step(np.zeros(1, dtype=np.float32))[2:4] for _ in range(3)]
    env.close()
    assert flags == [(False, False), (False, False), (False, True)]


def test_rail_limits_the_cart(backend: str) -> None:
    env = _env(backend, GRID[12], reset_noise=0.0, rail_limit=0.5)
    env.reset(seed=0)
    env.set_state([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    for _ in range(60):
        env.step(np.ones(1, dtype=np.float32))
    x = env.sim.get_state()[0][0]
    env.close()
    assert 0.45 < x < 0.56
