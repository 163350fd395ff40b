"""A member's outcome depends only on its spec: the same attempt alone and inside batches of 4
and 16 (at other lanes, beside other members) gives the same curve, exactly; each member's
budget is its own; a cancelled member is masked and changes no other."""

from __future__ import annotations

import pytest

pytest.importorskip("jax")

from acg_batched import BatchedDDPGLearner

from acg_core.interfaces import NullContext

from .helpers import TINY, curve_key, pendulum, run_batch, spec

pytestmark = pytest.mark.slow


def test_alone_and_inside_batches_of_4_and_16_give_the_same_curve(tmp_path):
    learner = BatchedDDPGLearner(**TINY)
    alone = learner.learn(spec(tmp_path, "alone", seed=7), pendulum(), NullContext())
    assert len(alone.curve) == 3 and alone.timesteps == 600
    four = [spec(tmp_path, f"four-{i}", seed=s) for i, s in enumerate((1, 2, 7, 3))]
    sixteen = [spec(tmp_path, f"sixteen-{i}", seed=100 + i) for i in range(16)]
    sixteen[9] = spec(tmp_path, "sixteen-9", seed=7)  # another group, another lane
    in_four = run_batch(learner, four)[2]
    in_sixteen = run_batch(learner, sixteen)[9]
    assert curve_key(in_four) == curve_key(alone)
    assert curve_key(in_sixteen) == curve_key(alone)
    others = {curve_key(o) for o in run_batch(learner, four)}
    assert len(others) == 4  # the members did differ: seeds are their own


def test_budgets_are_exact_per_member_and_a_cancelled_member_is_masked(tmp_path):
    class CancelAt300(NullContext):
        def cancelled(self) -> bool:
            return any(t >= 300 for t, _ in self.reports)

    learner = BatchedDDPGLearner(**TINY)
    specs = [
        spec(tmp_path, "a", seed=1, budget=600),
        spec(tmp_path, "b", seed=2, budget=250),
        spec(tmp_path, "c", seed=3, budget=600),
    ]
    contexts = [NullContext(), NullContext(), CancelAt300()]
    a, b, c = run_batch(learner, specs, contexts=contexts)
    assert (a.timesteps, b.timesteps) == (600, 250)
    assert b.curve[-1][0] == 250  # evaluated at its own budget
    assert c.timesteps == 300 and c.info["cancelled"]
    alone = learner.learn(spec(tmp_path, "a-alone", seed=1, budget=600), pendulum(), NullContext())
    assert curve_key(alone) == curve_key(a)


def test_a_solved_member_stops_at_its_evaluation_and_others_go_on(tmp_path):
    learner = BatchedDDPGLearner(**TINY)
    easy = spec(tmp_path, "easy", seed=1, threshold=-1e9)  # solved at the first evaluation
    hard = spec(tmp_path, "hard", seed=2)
    order = [i for i, _ in learner.learn_batch([hard, easy], [pendulum()] * 2, [NullContext()] * 2)]
    assert order == [1, 0]  # yielded as they finish
    outs = run_batch(learner, [hard, easy])
    assert outs[1].solved and outs[1].timesteps == 200
    assert not outs[0].solved and outs[0].timesteps == 600
