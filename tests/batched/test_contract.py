"""``batched-ddpg`` passes the learner contract suite, the batch checks included (the core's
point mass, 200 timesteps per attempt)."""

from __future__ import annotations

import pytest

pytest.importorskip("jax")

from acg_batched import BatchedDDPGLearner

from acg_core.interfaces import EnvFactory, Learner
from acg_core.testing import LearnerContract, point_mass_factory

TINY = dict(eval_every=100, eval_episodes=1, learning_starts=50, batch_size=32, lanes=4)


class TestBatchedDDPGContract(LearnerContract):
    def make_learner(self) -> Learner:
        return BatchedDDPGLearner(**TINY)

    def make_env_factory(self) -> EnvFactory:
        return point_mass_factory()

    def budget(self) -> int:
        return 200
