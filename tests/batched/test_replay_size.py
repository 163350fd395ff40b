"""A member's replay buffer is sized to its attempt: ``buffer_size`` transitions, or the
budget's when that is less (a batched transfer carries no buffer), with the numbers of a
full-size buffer (it never wraps before either)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("jax")

from acg_batched import BatchedDDPGLearner
from acg_batched.policy import read_policy
from acg_batched.program import Program
from acg_batched.replay import capacity_for
from acg_batched.training import _open, _Silent, hyper_of

from acg_core.interfaces import NullContext

from .helpers import TINY, curve_key, pendulum, spec


def _capacity(tmp_path, buffer_size: int, budget: int) -> int:
    learner = BatchedDDPGLearner(**{**TINY, "buffer_size": buffer_size})
    program = Program.of(hyper_of(learner.options), int(learner.options["lanes"]))
    member = _open(
        0, spec(tmp_path, "m", 1, budget=budget), pendulum(), _Silent(), learner.options, program
    )
    try:
        assert member.replay.obs.shape[0] == member.replay.capacity
        return member.replay.capacity
    finally:
        member.train_env.close()
        member.eval_env.close()


def test_the_buffer_holds_what_the_attempt_can_fill(tmp_path):
    assert _capacity(tmp_path, 100_000, 600) == 600
    assert _capacity(tmp_path, 400, 600) == 400
    assert capacity_for(100_000, 600, carried=1000) == 1600


@pytest.mark.slow
def test_a_budget_sized_buffer_gives_the_full_buffers_outcome(tmp_path):
    outcomes = []
    for size in (100_000, 600):  # sized to 600 / exactly 600
        learner = BatchedDDPGLearner(**{**TINY, "buffer_size": size})
        outcomes.append(learner.learn(spec(tmp_path, f"b{size}", 5), pendulum(), NullContext()))
    assert outcomes[0].timesteps == 600
    assert curve_key(outcomes[0]) == curve_key(outcomes[1])
    first, second = (read_policy(o.policy)[0] for o in outcomes)
    for name, value in first.items():
        np.testing.assert_array_equal(second[name], value, err_msg=name)
