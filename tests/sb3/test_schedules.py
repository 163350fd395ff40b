"""RL Zoo's schedule strings: ``learning_rate``, ``clip_range`` and ``clip_range_vf`` take
``"lin_<x>"``, linear from ``x`` at the attempt's start to 0 at its budget (SB3's
``LinearSchedule(x, 0, 1)``: ``progress_remaining * x``). The option stays a string (it pickles
and is JSON); the schedule is built in the worker."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest
from acg_sb3 import DQNLearner, PPOLearner

from acg_core.errors import OptionError
from acg_core.interfaces import NullContext

from .sb3_helpers import point_factory, spec


def test_learning_rate_and_clip_range_decay_linearly(tmp_path: Path) -> None:
    learner = PPOLearner(learning_rate="lin_0.001", clip_range="lin_0.2", clip_range_vf="lin_0.5")
    assert pickle.loads(pickle.dumps(learner)) == learner
    json.dumps(learner.options)
    model = learner.build_model(spec(tmp_path), point_factory()())
    assert model.lr_schedule(1.0) == pytest.approx(0.001)
    assert model.lr_schedule(0.5) == pytest.approx(0.0005)
    assert model.lr_schedule(0.0) == 0.0
    assert model.clip_range(0.5) == pytest.approx(0.1)
    assert model.clip_range_vf(0.25) == pytest.approx(0.125)


def test_the_schedule_runs_over_the_attempt_and_scales_on_transfer(tmp_path: Path) -> None:
    options = dict(
        learning_rate="lin_0.002", eval_every=100, eval_episodes=1, n_steps=32, batch_size=32
    )
    out = PPOLearner(**options).learn(spec(tmp_path, budget=96), point_factory(), NullContext())
    learner = PPOLearner(**options, transfer_lr_factor=0.5)
    model = learner.build_model(spec(tmp_path, "t", prior=str(out.policy)), point_factory()())
    assert model.lr_schedule(1.0) == pytest.approx(0.001)
    assert model.lr_schedule(0.5) == pytest.approx(0.0005)
    DQNLearner(learning_rate="lin_0.0001")  # every algorithm's learning_rate takes one


@pytest.mark.parametrize("value", ["lin_0", "lin_-0.1", "lin_abc", "lin_nan", "lin_inf", "exp_0.1"])
def test_bad_schedules_are_refused(value: str) -> None:
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        with pytest.raises(OptionError) as err:
            PPOLearner(**{key: value})
        assert err.value.key == key and '"lin_<x>"' in str(err.value)


def test_the_jax_backend_refuses_schedules() -> None:
    with pytest.raises(OptionError) as err:
        PPOLearner(backend="jax", learning_rate="lin_0.001")
    assert err.value.key == "learning_rate" and "backend = 'torch'" in str(err.value)
