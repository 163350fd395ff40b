"""The ``gymnasium`` parametriser and simulator on real gymnasium envs: every shipped family
passes the contract suites, and every parameter really changes the dynamics (a fixed action
sequence from the same reset gives another trajectory at another value), derived attributes
stay consistent, bad declarations are refused naming the key."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from acg_gym import FAMILIES, GymParametriser, GymSimulator

from acg_core.errors import OptionError
from acg_core.task import Task
from acg_core.testing import check_parametriser, check_simulator

FAMILY_IDS = sorted(FAMILIES)
PARAMETERS = [(f, name) for f in FAMILY_IDS for name in FAMILIES[f].parameters]


def _defaults(p: GymParametriser) -> Task:
    return Task.of({d: p.parameters()[d].default for d in p.default_dimensions()})


def _trajectory(physics: dict, steps: int = 60) -> np.ndarray:
    """Observations under a fixed action sequence (the same for every parameter value)."""
    env = GymSimulator().make_env(physics)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=3)
    out = [np.asarray(obs, dtype=float)]
    space = env.action_space
    for _ in range(steps):
        if hasattr(space, "n"):
            action = int(rng.integers(space.n))
        else:
            action = rng.uniform(space.low, space.high).astype(space.dtype)
        obs, _, terminated, truncated, _ = env.step(action)
        out.append(np.asarray(obs, dtype=float))
        if terminated or truncated:
            break
    env.close()
    return np.array(out)


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.mark.parametrize("env_id", FAMILY_IDS)
def test_family_passes_the_contract_suites(env_id):
    p = GymParametriser(env_id=env_id)
    check_parametriser(p)
    check_simulator(GymSimulator(), p.physics(_defaults(p)))


@pytest.mark.parametrize(("env_id", "name"), PARAMETERS)
def test_every_parameter_changes_the_dynamics(env_id, name):
    p = GymParametriser(env_id=env_id, dimensions=[name])
    spec = p.parameters()[name]
    low = _trajectory(p.physics(Task.of({name: spec.low})))
    high = _trajectory(p.physics(Task.of({name: spec.high})))
    n = min(len(low), len(high))
    assert n >= 3
    assert np.allclose(low[0], high[0])  # same reset ...
    assert not np.allclose(low[:n], high[:n])  # ... other dynamics


@pytest.mark.parametrize(("env_id", "name"), PARAMETERS)
def test_the_value_reaches_the_env(env_id, name):
    p = GymParametriser(env_id=env_id, dimensions=[name])
    value = p.parameters()[name].high
    env = GymSimulator().make_env(p.physics(Task.of({name: value})))
    u = env.unwrapped
    declared = p.declared[name]
    if declared.set == "body_mass":
        import mujoco

        i = mujoco.mj_name2id(u.model, mujoco.mjtObj.mjOBJ_BODY, declared.body)
        assert u.model.body_mass[i] == pytest.approx(value)
    else:
        assert getattr(u, name) == pytest.approx(value)
    env.close()


def test_cartpole_derived_attributes_are_recomputed():
    p = GymParametriser(env_id="CartPole-v1", dimensions=["length", "masspole", "masscart"])
    env = GymSimulator().make_env(
        p.physics(Task.of({"length": 1.5, "masspole": 0.4, "masscart": 1.7}))
    )
    u = env.unwrapped
    assert u.total_mass == pytest.approx(0.4 + 1.7)
    assert u.polemass_length == pytest.approx(0.4 * 1.5)


def test_cartpole_matches_an_env_built_with_those_constants():
    """Setting the attributes after make gives the same trajectory as a CartPole whose
    constants were those values from the start (class attributes patched before __init__
    derives the rest)."""
    from gymnasium.envs.classic_control.cartpole import CartPoleEnv

    p = GymParametriser(env_id="CartPole-v1")
    ours = _trajectory(p.physics(Task.of({"length": 1.2, "masspole": 0.3})), steps=40)

    class Reference(CartPoleEnv):
        def __init__(self) -> None:
            super().__init__()
            self.length, self.masspole = 1.2, 0.3
            self.total_mass = self.masspole + self.masscart
            self.polemass_length = self.masspole * self.length

    env = Reference()
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=3)
    ref = [np.asarray(obs, dtype=float)]
    for _ in range(len(ours) - 1):
        obs, *_ = env.step(int(rng.integers(2)))
        ref.append(np.asarray(obs, dtype=float))
    assert np.allclose(ours, np.array(ref))


def test_acrobot_centre_of_mass_follows_the_length():
    p = GymParametriser(env_id="Acrobot-v1")
    env = GymSimulator().make_env(p.physics(Task.of({"LINK_LENGTH_1": 0.6, "LINK_LENGTH_2": 1.4})))
    u = env.unwrapped
    assert pytest.approx([0.3, 0.7]) == [u.LINK_COM_POS_1, u.LINK_COM_POS_2]


def test_body_mass_scales_the_inertia_with_it():
    import mujoco

    p = GymParametriser(env_id="InvertedPendulum-v5")
    base = GymSimulator().make_env(p.physics(Task.of({"pole_mass": 5.02})))
    heavy = GymSimulator().make_env(p.physics(Task.of({"pole_mass": 10.04})))
    m0, m1 = base.unwrapped.model, heavy.unwrapped.model
    i = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_BODY, "pole")
    assert np.allclose(m1.body_inertia[i], 2 * m0.body_inertia[i])


def test_pendulum_gravity_is_a_make_keyword():
    p = GymParametriser(env_id="Pendulum-v1", dimensions=["g", "m"])
    physics = p.physics(Task.of({"g": 12.0, "m": 1.2}))
    assert physics["kwargs"] == {"g": 12.0} and physics["attributes"] == {"m": 1.2}
    assert GymSimulator().make_env(physics).unwrapped.g == 12.0


def test_context_in_observation_extends_the_space():
    p = GymParametriser(env_id="Pendulum-v1", context_in_observation=True)
    env = GymSimulator().make_env(p.physics(Task.of({"m": 1.2, "l": 0.8})))
    assert env.observation_space.shape == (5,)
    assert list(env.observation_space.low[3:]) == [0.5, 0.5]
    obs, _ = env.reset(seed=0)
    assert obs[3:].tolist() == pytest.approx([1.2, 0.8])
    obs, *_ = env.step(np.zeros(1, dtype=np.float32))
    assert obs[3:].tolist() == pytest.approx([1.2, 0.8]) and env.observation_space.contains(obs)
    plain = GymParametriser(env_id="Pendulum-v1")
    assert GymSimulator().make_env(plain.physics(Task.of({"m": 1.2}))).observation_space.shape == (
        3,
    )


def test_a_declared_parameter_of_an_unshipped_env():
    p = GymParametriser(
        env_id="MountainCar-v0",
        parameters={
            "force": {
                "set": "attribute",
                "default": 0.001,
                "low": 0.0005,
                "high": 0.002,
                "unit": "",
                "doc": "push",
            }
        },
    )
    check_parametriser(p)
    env = GymSimulator().make_env(p.physics(Task.of({"force": 0.002})))
    assert env.unwrapped.force == 0.002


@pytest.mark.parametrize(
    ("options", "key", "value"),
    [
        ({"env_id": "NoSuchEnv-v9"}, "env_id", "NoSuchEnv-v9"),
        (
            {"env_id": "Pendulum-v1", "parameters": {"mass": {"low": 0.5, "high": 2.0}}},
            "parameters.mass",
            "mass",
        ),
        (
            {
                "env_id": "Pendulum-v1",
                "parameters": {"mass": {"set": "kwarg", "low": 0.5, "high": 2.0}},
            },
            "parameters.mass",
            0.5,
        ),
        (
            {"env_id": "Pendulum-v1", "parameters": {"m": {"set": "glue", "low": 0, "high": 1}}},
            "parameters.m.set",
            "glue",
        ),
        (
            {"env_id": "Pendulum-v1", "parameters": {"m": {"low": 2.0, "high": 1.0}}},
            "parameters.m",
            None,
        ),
        (
            {
                "env_id": "InvertedPendulum-v5",
                "parameters": {"x": {"set": "body_mass", "body": "nope", "low": 1, "high": 2}},
            },
            "parameters.x.body",
            "nope",
        ),
        (
            {"env_id": "Pendulum-v1", "context_in_observation": "yes"},
            "context_in_observation",
            "yes",
        ),
        ({"env_id": "Pendulum-v1", "colour": 1}, "colour", 1),
    ],
)
def test_bad_declarations_are_refused_naming_the_key(options, key, value):
    with pytest.raises(OptionError) as info:
        GymParametriser(**options)
    assert info.value.key == key
    if value is not None:
        assert info.value.value == value


def test_values_outside_the_range_are_refused():
    p = GymParametriser(env_id="Pendulum-v1")
    with pytest.raises(OptionError) as info:
        p.physics(Task.of({"m": 5.0}))
    assert info.value.key == "m" and "0.5 to 1.6" in str(info.value)
