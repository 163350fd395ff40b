"""``gymnasium.utils.env_checker.check_env`` passes for all 25 grid tasks on both backends,
and the environments are what the docs say: same spaces, same observation layout."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from acg_pendulum import (
    OBSERVATION_NAMES,
    MujocoSimulator,
    PendulumParametriser,
    PybulletSimulator,
    paper_grid,
)
from gymnasium.utils.env_checker import check_env

SIMULATORS = {"mujoco": MujocoSimulator(), "pybullet": PybulletSimulator()}


@pytest.mark.parametrize("task", paper_grid(), ids=lambda t: t.label)
def test_check_env_passes_on_every_grid_task(backend: str, task) -> None:
    env = SIMULATORS[backend].make_env(PendulumParametriser().physics(task))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            # the only soft warning: unbounded observation bounds, as gymnasium's own v5
            warnings.filterwarnings("ignore", message=".*Box observation space m.*infinity")
            check_env(env.unwrapped, skip_render_check=True)
    finally:
        env.close()


def test_both_backends_have_the_same_spaces_and_observation_layout() -> None:
    physics = PendulumParametriser().physics(paper_grid()[3])
    envs = {name: sim.make_env(physics) for name, sim in SIMULATORS.items()}
    try:
        mj, pb = envs["mujoco"], envs["pybullet"]
        assert mj.observation_space == pb.observation_space
        assert mj.action_space == pb.action_space
        obs_space, action_space = mj.observation_space, mj.action_space
        assert obs_space.shape == (len(OBSERVATION_NAMES),) == (8,)
        assert action_space.shape == (1,)
        assert action_space.low[0] == -1 and action_space.high[0] == 1
        q, v = [0.2, 0.1, -0.3], [0.5, -20.0, 0.7]
        expected = np.array(
            [0.2, np.sin(0.1), np.sin(-0.3), np.cos(0.1), np.cos(-0.3), 0.5, -10.0, 0.7]
        )  # θ̇1 clipped to -10 like gymnasium's
        for name, env in envs.items():
            env.reset(seed=0)
            np.testing.assert_allclose(
                env.unwrapped.set_state(q, v), expected, atol=1e-6, err_msg=name
            )
    finally:
        for env in envs.values():
            env.close()


def test_reward_terms_are_in_info_and_add_up(backend: str) -> None:
    env = SIMULATORS[backend].make_env(
        PendulumParametriser(preset="gymnasium").physics(paper_grid()[0])
    )
    env.reset(seed=4)
    _, reward, _, _, info = env.step(np.array([0.3], dtype=np.float32))
    env.close()
    terms = info["reward_survive"] + info["distance_penalty"] + info["velocity_penalty"]
    assert reward == pytest.approx(terms)
    assert info["velocity_penalty"] < 0 and info["distance_penalty"] < 0
