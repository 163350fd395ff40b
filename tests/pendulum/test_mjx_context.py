"""With ``context_in_observation``, MJX's functional form -- what ``batched-ddpg`` steps on the
device -- appends the same context as CPU MuJoCo's env (``test_context_observation.py``): the
same observations, the context included, for the same start state and actions, the tasks of a
family stepped together by one ``vmap`` of their stacked params (``test_mjx_agrees.py``'s
pattern and tolerance)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytest.importorskip("mujoco.mjx")

import jax
import jax.numpy as jnp
from acg_pendulum import MjxSimulator, MujocoSimulator, PendulumParametriser

from acg_core.functional import functional_form
from acg_core.task import Task
from acg_core.testing import SimulatorContract

TASKS = [Task.of({"length1": 0.5, "length2": 0.9}), Task.of({"length1": 1.1, "length2": 0.3})]
STEPS = 15
OBS_TOL = 1e-4  # float32 against float64, as test_mjx_agrees.py


def _physics(task: Task) -> dict[str, Any]:
    return PendulumParametriser(preset="gymnasium", context_in_observation=True).physics(task)


def _cpu(task: Task, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    env = MujocoSimulator().make_env(_physics(task))
    first, _ = env.reset(seed=1)
    qpos, qvel = env.unwrapped.sim.get_state()
    obs = [first]
    for a in actions:
        o, *_ = env.step(np.array([a], np.float32))
        obs.append(o)
    env.close()
    return qpos, qvel, np.array(obs)


@pytest.mark.slow
def test_the_functional_form_appends_the_same_context_as_cpu_mujoco() -> None:
    actions = np.random.default_rng(0).uniform(-1, 1, size=STEPS).astype(np.float32)
    envs = [MjxSimulator().make_env(_physics(t)) for t in TASKS]
    forms = [functional_form(env) for env in envs]
    assert all(f is not None for f in forms)
    assert [f.observation_size for f in forms] == [10, 10]
    assert [env.observation_space.shape for env in envs] == [(10,), (10,)]
    assert forms[0].signature == forms[1].signature  # they stack: one compiled program
    plain = functional_form(
        MjxSimulator().make_env(PendulumParametriser(preset="gymnasium").physics(TASKS[0]))
    )
    assert plain is not None and plain.observation_size == 8
    assert plain.signature != forms[0].signature

    cpu = [_cpu(t, actions) for t in TASKS]
    form = forms[0]
    params = jax.tree.map(lambda *x: jnp.stack(x), *[f.params for f in forms])
    states = jax.vmap(form.set_state)(
        params,
        jnp.asarray(np.array([c[0] for c in cpu]), jnp.float32),
        jnp.asarray(np.array([c[1] for c in cpu]), jnp.float32),
    )
    step = jax.jit(jax.vmap(form.step))
    device = []
    for a in actions:
        states, obs, _, _ = step(params, states, jnp.full((len(TASKS), 1), a))
        device.append(np.asarray(obs, np.float64))
    on_device = np.stack(device, axis=1)  # (task, step, observation)
    for i, task in enumerate(TASKS):
        expected = cpu[i][2][1:]
        assert np.abs(on_device[i] - expected).max() <= OBS_TOL
        np.testing.assert_allclose(on_device[i][:, 8:], [list(task.values)] * STEPS, atol=1e-6)

    _, start = form.reset(forms[1].params, jax.random.PRNGKey(0))
    np.testing.assert_allclose(np.asarray(start)[8:], list(TASKS[1].values), atol=1e-6)
    for env in envs:
        env.close()


@pytest.mark.slow
def test_the_mjx_gym_env_observation_ends_with_the_tasks_parameters() -> None:
    env = MjxSimulator().make_env(_physics(TASKS[0]))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (10,) and obs[8:].tolist() == [0.5, 0.9]
    obs, *_ = env.step(np.array([0.3], np.float32))
    assert obs[8:].tolist() == [0.5, 0.9] and env.observation_space.contains(obs)
    env.close()


def _factory(simulator: Any, task: Task, name: str) -> Any:
    from acg_core.interfaces import EnvFactory

    return EnvFactory(simulator, task, _physics(task), name)


@pytest.mark.slow
def test_batched_ddpg_trains_on_device_with_the_context_and_its_policy_transfers(tmp_path):
    """The on-device path takes the form's observation size; its policy, trained on MJX with
    the context, is evaluated on CPU MuJoCo's env (the same 10 floats) and transfers."""
    from acg_batched import BatchedDDPGLearner
    from acg_batched.policy import read_policy

    from acg_core.interfaces import AttemptSpec, NullContext

    learner = BatchedDDPGLearner(
        learning_starts=100, batch_size=64, eval_every=200, eval_episodes=1, lanes=4,
        buffer_size=2000,
    )  # fmt: skip

    def attempt(task: Task, name: str, seed: int, prior: str | None = None) -> AttemptSpec:
        return AttemptSpec(
            task=task, budget=400, seed=seed, threshold=1e9, policy_path=str(tmp_path / name),
            prior_policy=prior, prior_task=TASKS[0] if prior else None,
        )  # fmt: skip

    first_env = _factory(MjxSimulator(), TASKS[0], "mjx")
    first = learner.learn(attempt(TASKS[0], "first", 1), first_env, NullContext())
    assert first.info["backend"] == "jax-on-device"
    assert read_policy(first.policy)[1].obs_dim == 10
    target = attempt(TASKS[1], "next", 2, prior=first.policy)
    screened = learner.evaluate(target, _factory(MujocoSimulator(), TASKS[1], "mujoco"))
    assert np.isfinite(screened.mean_return)
    outcome = learner.learn(target, _factory(MjxSimulator(), TASKS[1], "mjx"), NullContext())
    assert outcome.info["transfer"] and outcome.timesteps == 400
    assert read_policy(outcome.policy)[1].obs_dim == 10


@pytest.mark.slow
class TestContextMjxSimulator(SimulatorContract):
    """The contract suite with the context on (its functional form's sizes are the env's)."""

    def make_simulator(self) -> MjxSimulator:
        return MjxSimulator()

    def physics(self) -> dict[str, Any]:
        return _physics(TASKS[0])
