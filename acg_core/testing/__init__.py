"""Contract suites for plugin authors, one per plugin kind.

Two ways to use them:

* plain functions — ``check_parametriser(p)``, ``check_simulator(sim, physics)``,
  ``check_learner(learner, make_env, workdir, budget=..., threshold=...)``, ``check_cost(cost)`` —
  raise ``AssertionError`` saying what to fix;
* pytest mixins — :class:`ParametriserContract`, :class:`SimulatorContract`,
  :class:`LearnerContract`, :class:`CostContract` — whose fixtures are methods you override.

``acg plugins check NAME`` runs the plain checks on an installed plugin.
"""

from __future__ import annotations

from .checks import (
    PARAMETRISER_CHECKS,
    SIMULATOR_CHECKS,
    PointMassSimulator,
    check_parametriser,
    check_simulator,
    point_mass_factory,
)
from .contracts import CostContract, LearnerContract, ParametriserContract, SimulatorContract
from .learner_checks import COST_CHECKS, LEARNER_CHECKS, check_cost, check_learner

__all__ = [
    "COST_CHECKS",
    "LEARNER_CHECKS",
    "PARAMETRISER_CHECKS",
    "SIMULATOR_CHECKS",
    "CostContract",
    "LearnerContract",
    "ParametriserContract",
    "PointMassSimulator",
    "SimulatorContract",
    "check_cost",
    "check_learner",
    "check_parametriser",
    "check_simulator",
    "point_mass_factory",
]
