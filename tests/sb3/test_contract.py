"""Every SB3 learner passes the learner contract suite of :mod:`acg_core.testing` on a tiny
budget (the core's point mass, 200 timesteps per attempt; Discrete(3) forces for DQN)."""

from __future__ import annotations

import pytest
from acg_sb3 import LEARNERS
from acg_sb3.backends import jax_available, jax_loads_safely

from acg_core.interfaces import EnvFactory, Learner
from acg_core.testing import LearnerContract

from .sb3_options import ALL, factory_for, fast

#: the contract checks that open a saved SBX policy (transfer, evaluate, policy)
LOADS_A_PRIOR = ("test_learner_transfer", "test_learner_evaluates", "test_learner_acts")
_JAX = pytest.mark.skipif(not jax_available(), reason="sbx-rl / jax not installed (extra acg[jax])")


class _SB3Contract(LearnerContract):
    name: str
    backend = "torch"

    def make_learner(self) -> Learner:
        return LEARNERS[self.name](**fast(self.name, eval_episodes=1), backend=self.backend)

    def make_env_factory(self) -> EnvFactory:
        return factory_for(self.name)

    def budget(self) -> int:
        return 200


@pytest.mark.slow
class TestSB3Contract(_SB3Contract):
    @pytest.fixture(autouse=True, params=ALL)
    def _algorithm(self, request: pytest.FixtureRequest) -> None:
        self.name = request.param


@pytest.mark.slow
@_JAX
class TestSB3JaxContract(_SB3Contract):
    backend = "jax"

    @pytest.fixture(autouse=True)
    def _loads_priors_safely(self, request: pytest.FixtureRequest) -> None:
        if request.function.__name__ in LOADS_A_PRIOR and not jax_loads_safely():
            pytest.skip("backend = 'jax' opens a prior only with stable-baselines3 >= 2.10")

    @pytest.fixture(autouse=True, params=["ddpg", "ppo", "dqn"])
    def _algorithm(self, request: pytest.FixtureRequest) -> None:
        self.name = request.param
