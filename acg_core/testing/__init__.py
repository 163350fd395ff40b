"""Contract suites for plugin authors, one per plugin kind.

Two ways to use them:

* plain functions — ``check_parametriser(p)``, ``check_simulator(sim, physics)``,
  ``check_learner(learner, make_env, workdir, budget=..., threshold=...)``, ``check_cost(cost)``,
  ``check_strategy(strategy)``, ``check_curriculum(curriculum)`` —
  raise ``AssertionError`` saying what to fix;
* pytest mixins — :class:`ParametriserContract`, :class:`SimulatorContract`,
  :class:`LearnerContract`, :class:`CostContract`, :class:`StrategyContract`,
  :class:`CurriculumContract` — whose
  fixtures are methods you override.

``acg plugins check NAME`` runs the plain checks on an installed plugin.
"""

from __future__ import annotations

from acg_core.testing.checks import (
    PARAMETRISER_CHECKS,
    SIMULATOR_CHECKS,
    PointMassSimulator,
    check_parametriser,
    check_simulator,
    point_mass_factory,
)
from acg_core.testing.contracts import (
    CostContract,
    CurriculumContract,
    LearnerContract,
    ParametriserContract,
    SimulatorContract,
    StrategyContract,
)
from acg_core.testing.curriculum_checks import CURRICULUM_CHECKS, check_curriculum
from acg_core.testing.learner_checks import COST_CHECKS, LEARNER_CHECKS, check_cost, check_learner
from acg_core.testing.strategy_checks import STRATEGY_CHECKS, check_strategy

__all__ = [
    "COST_CHECKS",
    "CURRICULUM_CHECKS",
    "LEARNER_CHECKS",
    "PARAMETRISER_CHECKS",
    "SIMULATOR_CHECKS",
    "STRATEGY_CHECKS",
    "CostContract",
    "CurriculumContract",
    "LearnerContract",
    "ParametriserContract",
    "PointMassSimulator",
    "SimulatorContract",
    "StrategyContract",
    "check_cost",
    "check_curriculum",
    "check_learner",
    "check_parametriser",
    "check_simulator",
    "check_strategy",
    "point_mass_factory",
]
