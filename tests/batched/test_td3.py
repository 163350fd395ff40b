"""``batched-td3``: TD3 in the batched program passes the learner contract (batches included),
a member is the same alone and inside a batch, and it is not DDPG (twin critics, delayed
actor, target smoothing change the numbers)."""

from __future__ import annotations

import pytest

pytest.importorskip("jax")

from acg_batched import BatchedDDPGLearner, BatchedTD3Learner
from acg_batched.policy import read_policy

from acg_core.errors import OptionError
from acg_core.interfaces import Learner, NullContext

from .helpers import POINT, TINY, PointMassContract, curve_key, pendulum, spec


@pytest.mark.slow
class TestBatchedTD3Contract(PointMassContract):
    def make_learner(self) -> Learner:
        return BatchedTD3Learner(**POINT)


@pytest.mark.slow
def test_td3_alone_and_in_a_batch_the_same_and_not_ddpg(tmp_path):
    td3 = BatchedTD3Learner(**TINY)
    alone = td3.learn(spec(tmp_path, "alone", seed=7), pendulum(), NullContext())
    specs = [spec(tmp_path, f"b{i}", seed=s) for i, s in enumerate((1, 7, 2, 3, 4))]
    out = dict(td3.learn_batch(specs, [pendulum()] * 5, [NullContext()] * 5))
    assert curve_key(out[1]) == curve_key(alone)
    assert alone.info["algorithm"] == "td3"
    arrays, _ = read_policy(alone.policy)
    assert any(name.startswith(".critic2[") for name in arrays)  # the twin is saved
    ddpg = BatchedDDPGLearner(**TINY).learn(spec(tmp_path, "d", seed=7), pendulum(), NullContext())
    assert ddpg.curve != alone.curve
    # a td3 policy is a td3 prior: the twin and its optimiser carry over
    again = td3.learn(spec(tmp_path, "t", seed=8, prior=alone.policy), pendulum(), NullContext())
    assert again.info["transfer"] and again.timesteps == 600


def test_td3_options_are_checked():
    with pytest.raises(OptionError, match="policy_delay"):
        BatchedTD3Learner(policy_delay=0)
    with pytest.raises(OptionError, match="policy_delay"):
        BatchedDDPGLearner(policy_delay=2)  # a TD3 option, unknown to DDPG
