"""``acg/DoubleInvertedPendulum-v0`` through ``gymnasium.make``: registration, keyword
arguments, engine resources, rendering."""

from __future__ import annotations

import os
import subprocess
import sys

import acg_pendulum
import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest
from acg_pendulum import ENV_ID

from acg_core.errors import OptionError


def test_gym_make_works_without_importing_the_plugin_first() -> None:
    """The ``module:`` prefix makes gymnasium import ``acg_pendulum``, which registers the id."""
    code = (
        "import gymnasium as gym\n"
        f"env = gym.make('acg_pendulum:{ENV_ID}', length1=0.3, length2=1.1, backend='pybullet')\n"
        "obs, _ = env.reset(seed=0)\n"
        "print(obs.shape, env.unwrapped.constants['length2'])\n"
        "env.close()\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "(8,) 1.1"


@pytest.mark.parametrize("backend_name", ["mujoco", "pybullet"])
def test_gym_make_takes_the_lengths_backend_and_constants(backend_name: str) -> None:
    env = gym.make(
        ENV_ID,
        length1=0.9,
        length2=0.3,
        backend=backend_name,
        preset="gymnasium",
        motor_force=300.0,
    )
    inner = env.unwrapped
    assert isinstance(inner, acg_pendulum.DoubleInvertedPendulumEnv)
    assert inner.backend_name == backend_name
    assert (inner.constants["length1"], inner.constants["timestep"]) == (0.9, 0.01)
    assert inner.constants["motor_force"] == 300.0
    assert inner.dt == pytest.approx(0.05)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"backend": "ode"}, "backend"),
        ({"backend": "mujoco", "length1": 0.0}, "length1"),
        ({"backend": "mujoco", "pole_lenght": 1.0}, "pole_lenght"),
        (
            {"backend": "pybullet", "backend_options": {"solver_iterations": -2}},
            "solver_iterations",
        ),
        ({"backend": "mujoco", "backend_options": {"integrator": "verlet"}}, "integrator"),
        ({"backend": "mujoco", "backend_options": {"solver_iterations": 5}}, "solver_iterations"),
    ],
)
def test_bad_keyword_arguments_are_option_errors(kwargs: dict, key: str) -> None:
    with pytest.raises(OptionError) as raised:
        gym.make(ENV_ID, **kwargs)
    assert raised.value.key == key


def test_unsupported_render_mode_is_an_option_error() -> None:
    # (gym.make itself turns "human" into "rgb_array" plus its HumanRendering wrapper)
    with pytest.raises(OptionError) as raised:
        acg_pendulum.DoubleInvertedPendulumEnv(backend="pybullet", render_mode="depth_array")
    assert raised.value.key == "render_mode"


def test_each_pybullet_env_owns_a_client_that_close_disconnects() -> None:
    first = acg_pendulum.DoubleInvertedPendulumEnv(backend="pybullet")
    second = acg_pendulum.DoubleInvertedPendulumEnv(backend="pybullet")
    a, b = first.sim.client, second.sim.client
    assert a != b and pb.isConnected(physicsClientId=a) and pb.isConnected(physicsClientId=b)
    first.reset(seed=0)
    second.reset(seed=0)
    second.set_state([0.0, 0.5, 0.0], [0.0, 0.0, 0.0])
    assert first.sim.get_state()[0][1] != 0.5  # independent worlds
    first.close()
    assert not pb.isConnected(physicsClientId=a) and pb.isConnected(physicsClientId=b)
    first.close()  # idempotent
    second.close()
    assert not pb.isConnected(physicsClientId=b)
    with pytest.raises(RuntimeError, match="closed"):
        second.step(np.zeros(1))


def test_a_dropped_pybullet_env_releases_its_client() -> None:
    import gc

    env = acg_pendulum.DoubleInvertedPendulumEnv(backend="pybullet")
    client = env.sim.client
    del env
    gc.collect()
    assert not pb.isConnected(physicsClientId=client)


def test_mujoco_model_is_built_without_files(tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    env = acg_pendulum.DoubleInvertedPendulumEnv(backend="mujoco", length1=0.3, length2=0.7)
    env.reset(seed=0)
    env.close()
    assert os.listdir(tmp_path) == []
    assert env.backend_name == "mujoco"


def _render_or_skip(backend: str, **kwargs) -> tuple[np.ndarray, np.ndarray]:
    env = acg_pendulum.DoubleInvertedPendulumEnv(
        backend=backend, render_mode="rgb_array", render_width=96, render_height=64, **kwargs
    )
    env.reset(seed=0)
    try:
        first = env.render()
    except Exception as exc:  # MuJoCo needs an OpenGL context (EGL/OSMesa) offscreen
        env.close()
        if backend == "mujoco":
            pytest.skip(
                f"no offscreen OpenGL for MuJoCo (MUJOCO_GL="
                f"{os.environ.get('MUJOCO_GL')!r}; it must be set before mujoco is "
                f"first imported): {exc}"
            )
        raise
    env.set_state([0.5, 1.0, -1.0], [0.0, 0.0, 0.0])
    second = env.render()
    env.close()
    return first, second


def test_rgb_array_rendering(backend: str) -> None:
    first, second = _render_or_skip(backend, length1=0.5, length2=0.9)
    assert first.shape == second.shape == (64, 96, 3)
    assert first.dtype == np.uint8
    assert first.std() > 1.0  # not a blank frame
    assert np.abs(first.astype(int) - second.astype(int)).sum() > 0  # the pendulum moved


def test_render_is_none_without_a_render_mode(backend: str) -> None:
    env = acg_pendulum.DoubleInvertedPendulumEnv(backend=backend)
    env.reset(seed=0)
    assert env.render() is None
    env.close()
