"""The SB3 learners pass the learner contract suite of :mod:`acg_core.testing` on a tiny
budget (the core's point mass, 200 timesteps per attempt)."""

from __future__ import annotations

import pytest
from acg_sb3 import DDPGLearner, SACLearner, TD3Learner
from acg_sb3.backends import jax_available

from acg_core.interfaces import EnvFactory, Learner
from acg_core.testing import LearnerContract, point_mass_factory

TINY = dict(eval_every=100, eval_episodes=1, learning_starts=50, batch_size=32)


class _PointMass(LearnerContract):
    def make_env_factory(self) -> EnvFactory:
        return point_mass_factory()

    def budget(self) -> int:
        return 200


class TestDDPGContract(_PointMass):
    def make_learner(self) -> Learner:
        return DDPGLearner(**TINY)


class TestTD3Contract(_PointMass):
    def make_learner(self) -> Learner:
        return TD3Learner(**TINY)


class TestSACContract(_PointMass):
    def make_learner(self) -> Learner:
        return SACLearner(**TINY)


@pytest.mark.skipif(not jax_available(), reason="sbx-rl / jax not installed (extra acg[jax])")
class TestDDPGJaxContract(_PointMass):
    def make_learner(self) -> Learner:
        return DDPGLearner(**TINY, backend="jax")
