"""CURROT's 2-D contextual point mass (``acg_teachers.point_mass``): the dynamics against a
transcription of the reference's step equations, the gate, the context reaching the env through
the gymnasium parametriser, and rendering."""

from __future__ import annotations

import tomllib
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from acg_gym import GymParametriser, GymSimulator
from acg_teachers.point_mass import ENV_ID, ContextualPointMass
from gymnasium.utils import seeding
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.task import Task

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "point_mass.toml"


def reference_step(state, action, context, rng):
    """``ContextualPointMass.step`` of psclklnk/currot
    (``deep_sprl/environments/contextual_point_mass.py``) as read: ten Euler sub-steps of
    0.01 s, the acceleration ``1.5 a - friction v + N(0, 0.05)``, the state clipped to
    ``[-4, 4]`` in position, a crash where a sub-step crosses ``y = 0`` outside the gate."""
    low = np.array([-4.0, -np.inf, -4.0, -np.inf])
    high = -low
    action = np.clip(action, -10.0, 10.0)
    crash = False
    for _ in range(10):
        der = np.zeros(4)
        der[0::2] = state[1::2]
        der[1::2] = 1.5 * action - context[2] * state[1::2] + rng.normal(0, 0.05, (2,))
        new = np.clip(state + 0.01 * der, low, high)
        if state[2] >= 0 > new[2] or state[2] <= 0 < new[2]:
            alpha = (0.0 - state[2]) / (new[2] - state[2])
            x_crit = alpha * new[0] + (1 - alpha) * state[0]
            if np.abs(x_crit - context[0]) > 0.5 * context[1]:
                new = np.array([x_crit, 0.0, 0.0, 0.0])
                crash = True
        state = new
        if crash:
            break
    pos = state[0::2]
    reward = np.exp(-0.6 * np.linalg.norm(np.array([0.0, -3.0]) - pos))
    return state, reward, crash


def actions(n: int, seed: int) -> np.ndarray:
    """Actions that head down towards the gate, with some spread (and some out of bounds)."""
    rng = np.random.default_rng(seed)
    return np.array([1.0, -6.0]) + rng.normal(0.0, 6.0, (n, 2))


@pytest.mark.parametrize("context", [(3.0, 0.5), (0.0, 4.25), (-2.0, 1.0)])
def test_the_trajectory_is_the_references(context):
    env = ContextualPointMass(gate_position=context[0], gate_width=context[1])
    obs, _ = env.reset(seed=7)
    rng, _ = seeding.np_random(7)  # the generator gymnasium seeds the env's np_random with
    state = np.array([0.0, 0.0, 3.0, 0.0])
    assert np.array_equal(obs, state)
    for a in actions(100, 1):
        state, reward, crash = reference_step(state, a, (*context, 0.0), rng)
        obs, r, terminated, truncated, _ = env.step(a)
        np.testing.assert_allclose(obs, state, rtol=0, atol=1e-12)
        assert r == pytest.approx(reward, abs=1e-12)
        assert terminated == crash and not truncated
        if crash:
            break


def test_a_point_crossing_outside_the_gate_crashes():
    env = ContextualPointMass(gate_position=3.0, gate_width=0.5, noise_std=0.0)
    env.reset(seed=0)
    terminated, steps = False, 0
    while not terminated:  # straight down at x = 0, the gate at 2.75..3.25
        obs, reward, terminated, _, info = env.step(np.array([0.0, -10.0]))
        steps += 1
    assert info["crash"] and steps < 100
    np.testing.assert_allclose(obs, [0.0, 0.0, 0.0, 0.0], atol=1e-12)
    assert reward == pytest.approx(np.exp(-0.6 * 3.0))


def descend_at(x: float, gate_width: float) -> tuple[bool, float]:
    """Steer to ``(x, 0.5)``, then straight down: whether it crashed, and where."""
    env = ContextualPointMass(gate_position=0.0, gate_width=gate_width, noise_std=0.0)
    obs, _ = env.reset(seed=0)
    for i in range(100):
        aim = np.array([x, 0.5 if i < 60 else -2.0])
        a = np.clip(10.0 * (aim - obs[0::2]) - 5.0 * obs[1::2], -10, 10)
        obs, _, terminated, _, _ = env.step(a)
        if terminated:
            return True, float(obs[0])
    return False, float(obs[0])


@pytest.mark.parametrize(("x", "crashes"), [(0.2, False), (-0.2, False), (0.3, True), (-0.4, True)])
def test_the_gate_is_its_width_wide(x, crashes):
    crashed, at = descend_at(x, gate_width=0.5)  # the gate at -0.25..0.25
    assert crashed == crashes
    if crashes:
        assert abs(at - x) < 0.02


def test_a_point_through_the_gate_goes_on_and_reaches_the_goal():
    env = ContextualPointMass(gate_position=0.0, gate_width=0.5, noise_std=0.0)
    obs, _ = env.reset(seed=0)
    success = False
    for _ in range(100):
        a = np.clip(10.0 * (np.array([0.0, -3.0]) - obs[0::2]) - 5.0 * obs[1::2], -10, 10)
        obs, _, terminated, _, info = env.step(a)
        assert not terminated
        success |= info["success"]
    assert success and obs[2] < -2.5


def test_registered_with_the_references_episode_length():
    import acg_teachers.point_mass  # noqa: F401  (registers the id)

    env = gymnasium.make(ENV_ID, gate_position=1.0, gate_width=8.0)
    env.reset(seed=0)
    assert env.unwrapped.gate_position == 1.0
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.zeros(2))
        done = terminated or truncated
        steps += 1
    assert steps == 100 and truncated


def test_the_example_puts_the_context_into_the_env():
    res = CliRunner().invoke(app, ["config", "check", str(EXAMPLE)])
    assert res.exit_code == 0, res.output
    assert "environment 3-0.5: observation Box" in res.output
    assert "(6,)" in res.output  # the state and the context (context_in_observation)

    options = tomllib.loads(EXAMPLE.read_text())["parametriser"]
    options.pop("name")
    physics = GymParametriser(**options).physics(Task.of({"gate_position": 3.0, "gate_width": 0.5}))
    env = GymSimulator().make_env(physics)
    obs, _ = env.reset(seed=0)
    assert env.unwrapped.gate_position == 3.0 and env.unwrapped.gate_width == 0.5
    np.testing.assert_allclose(obs[-2:], [3.0, 0.5])


def test_render_draws_the_gate_and_the_point():
    env = ContextualPointMass(gate_position=2.0, gate_width=2.0, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame is not None and frame.shape == (128, 128, 3) and frame.dtype == np.uint8
    wall = frame[63]  # y = 0
    assert (wall[:70] == 0).all() and (wall[83:100] == 255).all()  # the gate at x in 1..3
    blue = (frame[..., 2] == 200) & (frame[..., 0] == 0)
    ys, xs = np.nonzero(blue)
    assert abs(xs.mean() - 64) < 2 and abs(ys.mean() - 16) < 2  # the point at (0, 3)
    env.step(np.array([10.0, 0.0]))
    assert not np.array_equal(env.render(), frame)
    assert ContextualPointMass().render() is None
