"""A non-finite state on the device ends the attempt with :class:`NonFiniteObservation`, as the
CPU path's ``FiniteEnv`` does, naming the simulator, the task and the training timestep (it
used to go on, with NaN observations in the replay buffer and then in the networks).

The environment is a test double: a point mass whose functional form (JAX) gives NaN from a
chosen step of each episode, its gym env the same; it compiles in seconds, unlike MJX.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
import pytest

jax = pytest.importorskip("jax")
import jax.numpy as jnp  # noqa: E402
from acg_batched import BatchedDDPGLearner  # noqa: E402

from acg_core.interfaces import EnvFactory, NullContext  # noqa: E402
from acg_core.outcomes import NonFiniteObservation  # noqa: E402
from acg_core.task import Task  # noqa: E402
from acg_core.testing.checks import PointMassSimulator  # noqa: E402
from acg_core.testing.envs import PointMassEnv  # noqa: E402

from .helpers import TINY, spec  # noqa: E402

# every test compiles the on-device program first (about 15 s on two cores)
pytestmark = pytest.mark.slow

EPISODE = 100


class _Params(NamedTuple):
    blowup_at: jax.Array  # the episode step from which observations are NaN; <0: never


class _State(NamedTuple):
    x: jax.Array
    v: jax.Array
    n: jax.Array


class _PointMassForm:
    """PointMassEnv's dynamics (mass 1) as pure JAX functions, NaN from ``blowup_at``."""

    observation_size = 2
    action_size = 1
    episode_steps = EPISODE
    signature = "test-point-mass"

    def __init__(self, blowup_at: int) -> None:
        self.params = _Params(jnp.asarray(blowup_at, jnp.int32))

    def _obs(self, params: _Params, s: _State) -> jax.Array:
        obs = jnp.stack([s.x, s.v]).astype(jnp.float32)
        broken = (params.blowup_at >= 0) & (s.n >= params.blowup_at)
        return jnp.where(broken, jnp.nan, obs)

    def reset(self, params: _Params, key: jax.Array) -> tuple[_State, jax.Array]:
        x, v = jax.random.uniform(key, (2,), jnp.float32, -1.0, 1.0)
        s = _State(x, v, jnp.zeros((), jnp.int32))
        return s, self._obs(params, s)

    def step(self, params: _Params, s: _State, action: jax.Array) -> tuple[Any, ...]:
        force = jnp.clip(jnp.reshape(action, (-1,))[0], -1.0, 1.0)
        v = jnp.clip(s.v + 0.05 * force, -5.0, 5.0)
        x = jnp.clip(s.x + 0.05 * v, -5.0, 5.0)
        new = _State(x, v, s.n + 1)
        reward = 1.0 - x * x - 0.01 * force * force
        return new, self._obs(params, new), reward, jnp.zeros((), bool)


class _BlowUpEnv(PointMassEnv):
    def __init__(self, blowup_at: int, render_mode: str | None = None) -> None:
        super().__init__(render_mode=render_mode, max_steps=EPISODE)
        self.blowup_at = blowup_at

    def step(self, action: Any) -> Any:
        obs, reward, terminated, truncated, info = super().step(action)
        if 0 <= self.blowup_at <= self._steps:
            obs = np.full_like(obs, np.nan)
        return obs, reward, terminated, truncated, info

    def functional(self) -> _PointMassForm:
        return _PointMassForm(self.blowup_at)


class _BlowUpSimulator(PointMassSimulator):
    functional = True

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> Any:
        return _BlowUpEnv(int(physics["blowup_at"]), render_mode=render_mode)


def _factory(blowup_at: int, mass: float = 1.0) -> EnvFactory:
    task = Task.of({"mass": mass})
    return EnvFactory(_BlowUpSimulator(), task, {"blowup_at": blowup_at}, "blowup")


def test_the_double_keeps_the_simulator_contract() -> None:
    from acg_core.testing.checks import check_functional_declared

    check_functional_declared(_BlowUpSimulator(), {"blowup_at": -1})


def test_a_healthy_member_trains_on_the_device(tmp_path):
    learner = BatchedDDPGLearner(**TINY, on_device=True)
    env = _factory(-1)
    out = learner.learn(spec(tmp_path, "ok", seed=1, make_env=env), env, NullContext())
    assert out.info["backend"] == "jax-on-device"
    assert out.timesteps == 600 and all(np.isfinite(r) for _, r in out.curve)


@pytest.mark.parametrize("on_device", [True, False])
def test_a_nan_in_training_ends_the_attempt_with_non_finite_observation(tmp_path, on_device):
    learner = BatchedDDPGLearner(**TINY, on_device=on_device)
    env = _factory(50)
    where = "training timestep 50 (on device)" if on_device else "step 50"
    message = rf"simulator 'blowup' .* on task 1 at {re.escape(where)}"
    with pytest.raises(NonFiniteObservation, match=message):
        learner.learn(spec(tmp_path, "nan", seed=1, make_env=env), env, NullContext())


def test_the_nan_member_is_named_inside_a_batch(tmp_path):
    learner = BatchedDDPGLearner(**TINY, on_device=True)
    healthy, broken = _factory(-1), _factory(60, mass=2.0)
    envs = [healthy, healthy, broken, healthy]
    specs = [spec(tmp_path, f"m{i}", seed=i, make_env=e) for i, e in enumerate(envs)]
    with pytest.raises(NonFiniteObservation, match="on task 2 at training timestep 60 "):
        list(learner.learn_batch(specs, envs, [NullContext() for _ in specs]))


def test_a_nan_in_an_evaluation_is_named_too(tmp_path):
    """Screening's t = 0 evaluation of a prior on the device: episodes of 100 steps, NaN from
    step 30 of each."""
    learner = BatchedDDPGLearner(**TINY, on_device=True)
    env = _factory(-1)
    prior = learner.learn(spec(tmp_path, "prior", seed=1, make_env=env), env, NullContext())
    broken = _factory(30)
    with pytest.raises(NonFiniteObservation, match="at an evaluation at training timestep 0"):
        screening = spec(tmp_path, "eval", seed=2, prior=prior.policy, make_env=broken)
        learner.evaluate(screening, broken)


def test_a_nan_in_a_later_evaluation_names_its_timestep(tmp_path, monkeypatch):
    """Evaluations every 200 steps; the second one (at 400) is made to report a non-finite
    value: the error names 400, not the previous stop."""
    from acg_batched import ondevice

    real = ondevice._programs
    calls = []

    def programs(form, static):
        chunk, evaluate = real(form, static)

        def flagged(*args):
            means, steps, keys, bad = evaluate(*args)
            calls.append(1)
            return means, steps, keys, bad | (len(calls) == 2)

        return chunk, flagged

    monkeypatch.setattr(ondevice, "_programs", programs)
    learner = BatchedDDPGLearner(**TINY, on_device=True)
    env = _factory(-1)
    with pytest.raises(NonFiniteObservation, match="at an evaluation at training timestep 400 "):
        learner.learn(spec(tmp_path, "late", seed=1, make_env=env), env, NullContext())


def test_a_nan_at_reset_is_named(tmp_path):
    """NaN from step 0 of every episode: the first reset, on the host before any chunk, is
    named as such (the resets inside the program feed the same per-lane flag as steps)."""
    learner = BatchedDDPGLearner(**TINY, on_device=True)
    env = _factory(0)
    with pytest.raises(NonFiniteObservation, match=r"on task 1 at reset \(on device\)"):
        learner.learn(spec(tmp_path, "reset", seed=1, make_env=env), env, NullContext())
