"""The ``toy`` plugin: a synthetic task family whose learner is analytic.

It exercises the whole engine, CLI and store in milliseconds and is the shipped dry run
(``acg plan examples/toy.toml``). Nothing here learns; the timesteps an attempt needs are a
documented function of the prior task and the task:

* from scratch: ``T = scratch_base + scratch_per_unit * sum(task values)``
* from a prior: ``T = transfer_base + transfer_per_unit * dist(prior, task) ** power``,
  ``dist`` Euclidean in parameter space
* optionally times ``1 + noise * u`` with ``u`` uniform in [-1, 1] drawn from the attempt's seed

An attempt evaluates every ``eval_every`` timesteps; it is solved at the first evaluation at or
after ``T`` when that is within the budget, and its timesteps are that evaluation's. The
learning curve rises linearly from 0 to the threshold at ``T``. Tasks listed in ``unsolvable``
are never solved. Policies are small JSON files naming the task they were trained on; a
transfer reads its prior task from the prior's file.
"""

from __future__ import annotations

from acg_core.plugin import Registry, impl

from .learner import ToyLearner
from .parametriser import ToyParametriser, ToySimulator

__all__ = ["ToyLearner", "ToyParametriser", "ToySimulator"]


@impl
def acg_register_parametrisers(register: Registry) -> None:
    register.add(
        "toy", ToyParametriser, description="synthetic family: any dimensions in [low, high]"
    )


@impl
def acg_register_simulators(register: Registry) -> None:
    register.add("toy", ToySimulator, description="a 1-D point mass whose mass grows with the task")


@impl
def acg_register_learners(register: Registry) -> None:
    register.add("toy", ToyLearner, description="analytic learner: timesteps from (prior, task)")
