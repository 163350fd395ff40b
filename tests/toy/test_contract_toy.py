"""The shipped toy plugin passes its contract suites."""

from __future__ import annotations

from acg_toy import ToyLearner, ToyParametriser, ToySimulator

from acg_core.interfaces import EnvFactory
from acg_core.task import Task
from acg_core.testing import (
    LearnerContract,
    ParametriserContract,
    SimulatorContract,
)


class TestToyParametriser(ParametriserContract):
    def make_parametriser(self):
        return ToyParametriser()


class TestToySimulator(SimulatorContract):
    def make_simulator(self):
        return ToySimulator()

    def physics(self):
        return ToyParametriser().physics(Task.of({"x": 1.0, "y": 2.0}))


class TestToyLearner(LearnerContract):
    def make_learner(self):
        return ToyLearner(eval_every=50)

    def make_env_factory(self):
        task = Task.of({"x": 1.0, "y": 1.0})
        return EnvFactory(ToySimulator(), task, ToyParametriser().physics(task))

    def budget(self):
        return 500
