"""The ``mjx`` simulator computes what CPU MuJoCo computes, checked like PyBullet is
(``test_backends_agree.py``): same start state, same actions, the same observations, rewards
and termination, on tasks of the hard family (``examples/hard.toml``: gymnasium's constants,
lengths 0.3-1.5 m).

MJX steps the same model in ``float32``; CPU MuJoCo in ``float64``. Two policies:

* a **random policy** (uniform actions from a seeded generator), open loop: the same action
  sequence on both until the episode terminates (tens of steps: the pendulum falls);
* the **LQR controller** of ``test_control.py``, closed loop on each backend for a whole
  1000-step episode: the upright is unstable, so replaying one backend's actions open loop on
  the other would amplify float32 rounding by e^{λt} (λ up to ~9 /s); closed loop, the
  controlled system is stable and the two trajectories must stay together.

The comparison can fail: a frame skip of 4 instead of 5, or a pole mass 10 % off, on one side
exceeds the tolerances (the last tests). The whole batch of tasks runs as one ``vmap`` of the
functional form, compiled once for the module.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import pytest

pytest.importorskip("mujoco.mjx")

import jax
import jax.numpy as jnp
from acg_pendulum import DoubleInvertedPendulumEnv, PendulumParametriser
from acg_pendulum.linear import linearise, lqr_gain
from acg_pendulum.mjx_backend import MjxPendulum

from acg_core.functional import functional_form
from acg_core.task import Task

TASKS = [
    Task.of({"length1": a, "length2": b})
    for a, b in ((0.3, 0.3), (0.3, 1.5), (1.5, 0.3), (0.7, 1.1), (1.5, 1.5))
]
STEPS = 1000
#: float32 against float64; measured worst: obs 9e-6, reward 1.2e-6 (random), 9e-7 (LQR)
OBS_TOL = 1e-4
REWARD_TOL = 1e-4


def _physics(task: Task, **changes: Any) -> dict[str, Any]:
    return {**PendulumParametriser(preset="gymnasium").physics(task), **changes}


@functools.cache
def _rollout() -> Any:
    """``(params, qpos0, qvel0, gains, actions) -> (obs, reward, terminated)`` over STEPS, vmapped
    over tasks: each step's action is ``actions[t]`` where ``gains`` is zero, else the
    regulator's ``clip(-K·s / F, -1, 1)``."""
    pendulum = MjxPendulum(_physics(TASKS[0]))

    def one(params: Any, qpos: Any, qvel: Any, gain: Any, force: Any, actions: Any) -> Any:
        state = pendulum.set_state(params, qpos, qvel)

        def body(state: Any, open_action: Any) -> Any:
            s = jnp.concatenate([state.data.qpos, state.data.qvel])
            closed = jnp.clip(-(gain @ s) / force, -1.0, 1.0)
            action = jnp.where(jnp.any(gain != 0), closed, open_action)
            state, obs, reward, terminated = pendulum.step(params, state, action[None])
            return state, (obs, reward, terminated)

        return jax.lax.scan(body, state, actions)[1]

    return jax.jit(jax.vmap(one))


def _cpu(physics: dict[str, Any], gain: np.ndarray, actions: np.ndarray, seed: int) -> Any:
    env = DoubleInvertedPendulumEnv(backend="mujoco", **physics)
    env.reset(seed=seed)
    qpos, qvel = env.sim.get_state()
    force = env.constants["motor_force"]
    obs, rewards, terms = [], [], []
    for t in range(STEPS):
        if gain.any():
            q, v = env.sim.get_state()
            a = float(np.clip(-gain @ np.concatenate([q, v]) / force, -1.0, 1.0))
        else:
            a = float(actions[t])
        o, r, terminated, truncated, _ = env.step(np.array([a], np.float32))
        obs.append(o)
        rewards.append(r)
        terms.append(terminated)
        if terminated or truncated:
            break
    env.close()
    return qpos, qvel, np.array(obs), np.array(rewards), np.array(terms)


def _run(policy: str, seed: int, **wrong: Any) -> list[tuple[Any, Any]]:
    """Per task, ``(cpu, mjx)`` trajectories; ``wrong`` changes the CPU side's constants."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, size=STEPS).astype(np.float32)
    pendulums = [MjxPendulum(_physics(t)) for t in TASKS]
    cpu, gains = [], []
    for task in TASKS:
        physics = _physics(task)
        gain = lqr_gain(linearise(physics), physics["timestep"] * physics["frame_skip"])
        gain = gain if policy == "lqr" else np.zeros_like(gain)
        gains.append(gain)
        cpu.append(_cpu(_physics(task, **wrong), gain, actions, seed))
    params = jax.tree.map(lambda *x: jnp.stack(x), *[p.params for p in pendulums])
    out = _rollout()(
        params,
        jnp.asarray(np.array([c[0] for c in cpu]), jnp.float32),
        jnp.asarray(np.array([c[1] for c in cpu]), jnp.float32),
        jnp.asarray(np.array(gains), jnp.float32),
        jnp.asarray([float(p.constants["motor_force"]) for p in pendulums], jnp.float32),
        jnp.asarray(np.stack([actions] * len(TASKS))),
    )
    obs, rew, term = (np.asarray(x, np.float64) for x in out)
    return [(c[2:], (obs[i], rew[i], term[i].astype(bool))) for i, c in enumerate(cpu)]


def _assert_agree(pairs: list[tuple[Any, Any]], min_steps: int) -> dict[str, float]:
    worst = {"obs": 0.0, "reward": 0.0}
    for (c_obs, c_rew, c_term), (m_obs, m_rew, m_term) in pairs:
        n = len(c_rew)
        assert n >= min_steps
        np.testing.assert_array_equal(m_term[:n], c_term)
        worst["obs"] = max(worst["obs"], float(np.abs(m_obs[:n] - c_obs).max()))
        worst["reward"] = max(worst["reward"], float(np.abs(m_rew[:n] - c_rew).max()))
    assert worst["obs"] <= OBS_TOL and worst["reward"] <= REWARD_TOL, worst
    return worst


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_random_policy_agrees_until_the_pendulum_falls(seed: int) -> None:
    pairs = _run("random", seed)
    assert all(c[2][-1] for c, _ in pairs)  # every episode terminated: the fall is compared
    print(_assert_agree(pairs, min_steps=5))


@pytest.mark.slow
def test_the_controller_balances_both_the_same_way_for_a_whole_episode() -> None:
    pairs = _run("lqr", seed=3)
    print(_assert_agree(pairs, min_steps=STEPS))
    assert all(np.sum(c[1]) >= 9100.0 for c, _ in pairs)  # balanced: the test is not vacuous


@pytest.mark.slow
@pytest.mark.parametrize(
    "wrong", [{"frame_skip": 4}, {"pole_mass": 1.1 * _physics(TASKS[0])["pole_mass"]}]
)
@pytest.mark.parametrize("policy", ["random", "lqr"])
def test_a_wrong_frame_skip_or_mass_is_caught(policy: str, wrong: dict[str, Any]) -> None:
    with pytest.raises(AssertionError):
        _assert_agree(_run(policy, seed=0, **wrong), min_steps=5)


@pytest.mark.slow
def test_reset_draws_the_envs_start_noise_from_a_jax_key() -> None:
    pendulum = MjxPendulum(_physics(TASKS[-1]))
    c = pendulum.constants
    keys = jax.random.split(jax.random.PRNGKey(0), 2000)
    states, obs = jax.vmap(pendulum.reset, in_axes=(None, 0))(pendulum.params, keys)
    qpos, qvel = np.asarray(states.data.qpos), np.asarray(states.data.qvel)
    assert np.abs(qpos).max() <= c["reset_noise"] + 1e-7
    assert np.abs(qpos).max() > 0.9 * c["reset_noise"]  # uniform over the whole interval
    assert abs(qvel.std() - c["reset_velocity_noise"]) < 0.1 * c["reset_velocity_noise"]
    np.testing.assert_allclose(np.asarray(obs)[:, 0], qpos[:, 0])
    again = jax.vmap(pendulum.reset, in_axes=(None, 0))(pendulum.params, keys)[1]
    np.testing.assert_array_equal(np.asarray(again), np.asarray(obs))


@pytest.mark.slow
def test_the_gym_env_offers_its_functional_form_and_steps_like_it() -> None:
    physics = _physics(TASKS[1])
    env = DoubleInvertedPendulumEnv(backend="mjx", **physics)
    form = functional_form(env)
    assert isinstance(form, MjxPendulum)
    assert functional_form(DoubleInvertedPendulumEnv(backend="mujoco", **physics)) is None
    env.reset(seed=0)
    q, v = env.sim.get_state()
    state = form.set_state(form.params, jnp.asarray(q, jnp.float32), jnp.asarray(v, jnp.float32))
    for a in (0.5, -1.0, 0.25):
        obs, reward, terminated, _, _ = env.step(np.array([a], np.float32))
        state, f_obs, f_reward, f_terminated = form.step(form.params, state, jnp.array([a]))
        np.testing.assert_allclose(obs, np.asarray(f_obs), atol=1e-5)  # jit vs eager
        assert abs(reward - float(f_reward)) < 1e-4 and terminated == bool(f_terminated)
    env.close()
