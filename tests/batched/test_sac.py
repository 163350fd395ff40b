"""``batched-sac``: SAC in the batched program passes the learner contract (batches and
``policy()`` included); a member's curve is the same alone and inside batches of 4 and 16; its
options are checked; it evaluates with the squashed mean; its entropy coefficient is learned
(``auto``) or fixed."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("jax")

from acg_batched import BatchedSACLearner, BatchedTD3Learner
from acg_batched.policy import read_policy

from acg_core.errors import OptionError
from acg_core.interfaces import Learner, NullContext

from .helpers import POINT, TINY, PointMassContract, curve_key, pendulum, run_batch, spec


@pytest.mark.slow
class TestBatchedSACContract(PointMassContract):
    def make_learner(self) -> Learner:
        return BatchedSACLearner(**POINT)


@pytest.mark.slow
def test_sac_alone_and_inside_batches_of_4_and_16_give_the_same_curve(tmp_path):
    sac = BatchedSACLearner(**TINY)
    alone = sac.learn(spec(tmp_path, "alone", seed=7), pendulum(), NullContext())
    assert len(alone.curve) == 3 and alone.timesteps == 600
    assert alone.info["algorithm"] == "sac"
    four = [spec(tmp_path, f"four-{i}", seed=s) for i, s in enumerate((1, 2, 7, 3))]
    sixteen = [spec(tmp_path, f"sixteen-{i}", seed=100 + i) for i in range(16)]
    sixteen[9] = spec(tmp_path, "sixteen-9", seed=7)  # another group, another lane
    in_four = run_batch(sac, four)
    assert curve_key(in_four[2]) == curve_key(alone)
    assert curve_key(run_batch(sac, sixteen)[9]) == curve_key(alone)
    assert len({curve_key(o) for o in in_four}) == 4  # the members differ: the seeds are their own


@pytest.mark.slow
def test_sac_learns_its_entropy_coefficient_or_keeps_it_fixed(tmp_path):
    auto = BatchedSACLearner(**TINY).learn(
        spec(tmp_path, "auto", seed=3), pendulum(), NullContext()
    )
    arrays, header = read_policy(auto.policy)
    assert header.algorithm == "sac"
    # 500 gradient steps of Adam at lr 1e-3 from log(1) = 0: it moved, and not beyond 500 * lr
    assert 0 < abs(float(arrays[".log_ent_coef"])) <= 0.5 + 1e-6
    assert int(arrays[".ent_coef_opt.steps"]) == 600 - TINY["learning_starts"] - 1
    assert ".key" not in arrays  # the sampling key is the attempt's, not the policy's
    fixed = BatchedSACLearner(**TINY, ent_coef=0.05).learn(
        spec(tmp_path, "fixed", seed=3), pendulum(), NullContext()
    )
    arrays, _ = read_policy(fixed.policy)
    assert float(arrays[".log_ent_coef"]) == pytest.approx(np.log(0.05))
    assert fixed.curve != auto.curve


@pytest.mark.slow
def test_sac_evaluates_the_squashed_mean_and_transfers_only_sac_priors(tmp_path):
    sac = BatchedSACLearner(**TINY)
    trained = sac.learn(spec(tmp_path, "t", seed=5, budget=300), pendulum(), NullContext())
    arrays, header = read_policy(trained.policy)
    obs = np.random.default_rng(0).normal(size=(4, header.obs_dim)).astype(np.float32)
    x = obs
    for i in range(len(header.net_arch)):
        x = np.maximum(x @ arrays[f".actor[{i}][0]"] + arrays[f".actor[{i}][1]"], 0.0)
    n = len(header.net_arch)
    mean = x @ arrays[f".actor[{n}][0]"] + arrays[f".actor[{n}][1]"]
    low, high = np.asarray(header.action_low), np.asarray(header.action_high)
    expected = low + (np.tanh(mean) + 1.0) * 0.5 * (high - low)
    acting = sac.policy(spec(tmp_path, "p", seed=9, prior=trained.policy), pendulum())
    np.testing.assert_allclose([acting.act(o) for o in obs], expected, rtol=1e-5, atol=1e-6)
    again = sac.learn(
        spec(tmp_path, "again", seed=6, prior=trained.policy), pendulum(), NullContext()
    )
    assert again.info["transfer"] and again.curve[0][0] == 0
    td3 = BatchedTD3Learner(**TINY)
    with pytest.raises(ValueError, match="a batched-sac policy; accepted: a batched-td3 policy"):
        td3.learn(spec(tmp_path, "x", seed=1, prior=trained.policy), pendulum(), NullContext())


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"ent_coef": "auto_0"}, "ent_coef"),
        ({"ent_coef": "auto_x"}, "ent_coef"),
        ({"ent_coef": -0.1}, "ent_coef"),
        ({"ent_coef": True}, "ent_coef"),
        ({"target_entropy": "high"}, "target_entropy"),
        ({"policy_delay": 2}, "policy_delay"),  # TD3's, unknown to SAC
    ],
)
def test_sac_options_are_checked(options, key):
    with pytest.raises(OptionError, match=key):
        BatchedSACLearner(**options)


def test_sac_accepts_sb3s_entropy_settings():
    assert (
        BatchedSACLearner(ent_coef="auto_0.1", target_entropy=-2).options["ent_coef"] == "auto_0.1"
    )
    assert BatchedSACLearner(ent_coef=0.2).options["noise_std"] == 0.0  # the sac learner's
