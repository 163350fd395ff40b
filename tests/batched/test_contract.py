"""``batched-ddpg`` passes the learner contract suite, the batch checks included (the core's
point mass, 200 timesteps per attempt)."""

from __future__ import annotations

import pytest

pytest.importorskip("jax")

from acg_batched import BatchedDDPGLearner

from acg_core.interfaces import Learner

from .helpers import POINT, PointMassContract


@pytest.mark.slow
class TestBatchedDDPGContract(PointMassContract):
    def make_learner(self) -> Learner:
        return BatchedDDPGLearner(**POINT)
