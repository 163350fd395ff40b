"""``check_learner_scratch`` and a learner that steps several environments at once: SB3 with
``n_envs = 2`` trains ``budget // n_envs * n_envs`` timesteps (a step of the environments
cannot be split), so an unsolved attempt that declares ``n_envs`` must take more than
``budget - n_envs`` and at most ``budget``; a learner that declares nothing is held to exactly
``budget``. Real SB3 PPO on the core's point mass, an odd budget."""

from __future__ import annotations

from typing import Any

import pytest
from acg_sb3 import PPOLearner

from acg_core.interfaces import AttemptContext, AttemptOutcome, AttemptSpec, EnvFactory, Learner
from acg_core.testing import point_mass_factory
from acg_core.testing.learner_checks import check_learner_scratch, envs_per_step

PPO = {"n_steps": 16, "batch_size": 16, "n_epochs": 1, "eval_every": 100, "eval_episodes": 1}
ODD = 101  # two environments take 100 of it


class Declared(Learner):
    """A real learner with ``n_envs`` declared as this attribute (or not at all: ``None``)
    instead of in its options."""

    def __init__(self, inner: Learner, n_envs: Any = None) -> None:
        self.inner = inner
        if n_envs is not None:
            self.n_envs = n_envs

    def learn(self, spec: AttemptSpec, make_env: EnvFactory, ctx: AttemptContext) -> AttemptOutcome:
        return self.inner.learn(spec, make_env, ctx)


@pytest.mark.slow  # torch and SB3 imported, then a real attempt: about 10 s
def test_an_sb3_learner_of_two_environments_passes_with_an_odd_budget(tmp_path):
    learner = PPOLearner(n_envs=2, **PPO)
    assert envs_per_step(learner) == 2  # its options say so
    check_learner_scratch(learner, point_mass_factory(), tmp_path, ODD, 0.0)


def test_the_attribute_declares_it_too(tmp_path):
    learner = Declared(PPOLearner(n_envs=2, **PPO), n_envs=2)
    assert envs_per_step(learner) == 2
    check_learner_scratch(learner, point_mass_factory(), tmp_path, ODD, 0.0)


def test_a_learner_that_declares_nothing_must_train_the_whole_budget(tmp_path):
    learner = Declared(PPOLearner(n_envs=2, **PPO))
    assert envs_per_step(learner) == 1
    with pytest.raises(AssertionError, match=rf"whole budget \({ODD}\), trained 100"):
        check_learner_scratch(learner, point_mass_factory(), tmp_path, ODD, 0.0)


def test_fewer_than_the_last_step_of_the_declared_environments_fails(tmp_path):
    """Four environments take 100 of 103; two declared allow 102 or 103."""
    learner = Declared(PPOLearner(n_envs=4, **PPO), n_envs=2)
    with pytest.raises(
        AssertionError, match=r"2 environments a step .* \(103\): 102 or more, at most 103"
    ):
        check_learner_scratch(learner, point_mass_factory(), tmp_path, 103, 0.0)


@pytest.mark.parametrize("bad", [0, 2.0, "2", True])
def test_a_declaration_that_is_not_a_count_fails(bad):
    with pytest.raises(AssertionError, match=rf"n_envs = {bad!r}: must be an int >= 1"):
        envs_per_step(Declared(PPOLearner(**PPO), n_envs=bad))
