"""Contract suites as pytest mixin classes (fsspec's pattern).

A plugin author writes, in their own test suite::

    from acg_core.testing import LearnerContract

    class TestMyLearner(LearnerContract):
        def make_learner(self):
            return MyLearner(eval_every=100)

        def make_env_factory(self):
            return my_env_factory()

Fixtures are plain methods that raise ``NotImplementedError("must be overridden")``; nothing
depends on a conftest the author cannot see. Optional methods (``budget``, ``threshold``,
``deterministic``) have defaults.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from acg_core.interfaces import (
    CostFunction,
    EnvFactory,
    EpisodeCurriculum,
    Learner,
    Parametriser,
    Simulator,
    Strategy,
)
from acg_core.testing import checks, curriculum_checks, learner_checks, strategy_checks

__all__ = [
    "CostContract",
    "CurriculumContract",
    "LearnerContract",
    "ParametriserContract",
    "SimulatorContract",
    "StrategyContract",
]


class ParametriserContract:
    """Override :meth:`make_parametriser`."""

    def make_parametriser(self) -> Parametriser:
        raise NotImplementedError("must be overridden")

    def test_parameters_declared(self) -> None:
        checks.check_parameters_declared(self.make_parametriser())

    def test_physics_serialisable(self) -> None:
        checks.check_physics_serialisable(self.make_parametriser())

    def test_physics_depends_on_task(self) -> None:
        checks.check_physics_depends_on_task(self.make_parametriser())

    def test_rejects_out_of_range(self) -> None:
        checks.check_rejects_out_of_range(self.make_parametriser())

    def test_parametriser_picklable(self) -> None:
        checks.check_parametriser_picklable(self.make_parametriser())


class SimulatorContract:
    """Override :meth:`make_simulator` and :meth:`physics`."""

    def make_simulator(self) -> Simulator:
        raise NotImplementedError("must be overridden")

    def physics(self) -> Mapping[str, Any]:
        raise NotImplementedError("must be overridden")

    def test_env_finite(self) -> None:
        checks.check_env_finite(self.make_simulator(), self.physics())

    def test_env_api(self) -> None:
        checks.check_env_api(self.make_simulator(), self.physics())

    def test_env_deterministic(self) -> None:
        checks.check_env_deterministic(self.make_simulator(), self.physics())

    def test_envs_independent(self) -> None:
        checks.check_envs_independent(self.make_simulator(), self.physics())

    def test_simulator_picklable(self) -> None:
        checks.check_simulator_picklable(self.make_simulator(), self.physics())

    def test_functional_declared(self) -> None:
        checks.check_functional_declared(self.make_simulator(), self.physics())


class LearnerContract:
    """Override :meth:`make_learner` and :meth:`make_env_factory`; optionally :meth:`budget`,
    :meth:`threshold` and :meth:`deterministic`."""

    def make_learner(self) -> Learner:
        raise NotImplementedError("must be overridden")

    def make_env_factory(self) -> EnvFactory:
        raise NotImplementedError("must be overridden")

    def budget(self) -> int:
        return 500

    def threshold(self) -> float:
        return 0.0

    def deterministic(self) -> bool:
        return True

    def _run(self, check: Any, tmp_path: Any) -> None:
        check(
            self.make_learner(), self.make_env_factory(), tmp_path, self.budget(), self.threshold()
        )

    def test_learner_picklable(self, tmp_path: Any) -> None:
        self._run(learner_checks.check_learner_picklable, tmp_path)

    def test_learner_scratch_within_budget(self, tmp_path: Any) -> None:
        self._run(learner_checks.check_learner_scratch, tmp_path)

    def test_learner_transfer(self, tmp_path: Any) -> None:
        self._run(learner_checks.check_learner_transfer, tmp_path)

    def test_learner_cancels(self, tmp_path: Any) -> None:
        self._run(learner_checks.check_learner_cancels, tmp_path)

    def test_learner_deterministic(self, tmp_path: Any) -> None:
        if not self.deterministic():
            import pytest

            pytest.skip("the learner declares itself non-deterministic")
        self._run(learner_checks.check_learner_deterministic, tmp_path)

    def test_learner_evaluates(self, tmp_path: Any) -> None:
        """The optional zero-shot evaluation (``Learner.evaluate``), when offered."""
        import pytest

        if not self.make_learner().evaluates:
            pytest.skip("the learner does not offer evaluate() (zero-shot screening)")
        if not self.deterministic():
            pytest.skip("the learner declares itself non-deterministic")
        self._run(learner_checks.check_learner_evaluates, tmp_path)

    def test_learner_acts(self, tmp_path: Any) -> None:
        """The optional loading of a stored policy to act (``Learner.policy``), when offered."""
        import pytest

        if not self.make_learner().acts:
            pytest.skip("the learner does not offer policy() (acg render)")
        self._run(learner_checks.check_learner_acts, tmp_path)

    def test_learner_batches(self, tmp_path: Any) -> None:
        """The optional batch interface (``Learner.learn_batch``), when offered: members
        alone and inside a batch give the same outcome, budgets exact, cancellation masks."""
        import pytest

        if not self.make_learner().batches:
            pytest.skip("the learner does not offer learn_batch()")
        if not self.deterministic():
            pytest.skip("the learner declares itself non-deterministic")
        self._run(learner_checks.check_learner_batches, tmp_path)
        self._run(learner_checks.check_learner_batch_cancels, tmp_path)

    def test_learner_checkpoints(self, tmp_path: Any) -> None:
        """The optional checkpoints (``Learner.checkpoints``), when declared: one policy file
        per multiple of ``spec.checkpoint_every``, recorded, loadable as a prior."""
        import pytest

        if not self.make_learner().checkpoints:
            pytest.skip("the learner does not declare checkpoints")
        self._run(learner_checks.check_learner_checkpoints, tmp_path)


class CostContract:
    """Override :meth:`make_cost`."""

    def make_cost(self) -> CostFunction:
        raise NotImplementedError("must be overridden")

    def test_cost_finite(self) -> None:
        learner_checks.check_cost_finite(self.make_cost())

    def test_cost_deterministic(self) -> None:
        learner_checks.check_cost_deterministic(self.make_cost())

    def test_cost_lower_bound(self) -> None:
        learner_checks.check_cost_lower_bound(self.make_cost())


class StrategyContract:
    """Override :meth:`make_strategy`."""

    def make_strategy(self) -> Strategy:
        raise NotImplementedError("must be overridden")

    def test_strategy_selects_from_the_candidates(self) -> None:
        strategy_checks.check_strategy_selects(self.make_strategy())

    def test_strategy_completes_on_a_solved_target(self) -> None:
        strategy_checks.check_strategy_completes(self.make_strategy())

    def test_strategy_chooses_a_solved_task(self) -> None:
        strategy_checks.check_strategy_chooses(self.make_strategy())

    def test_strategy_is_deterministic(self) -> None:
        strategy_checks.check_strategy_deterministic(self.make_strategy())


class CurriculumContract:
    """Override :meth:`make_curriculum` (an episode-level curriculum, not started)."""

    def make_curriculum(self) -> EpisodeCurriculum:
        raise NotImplementedError("must be overridden")

    def test_curriculum_is_picklable(self) -> None:
        curriculum_checks.check_curriculum_picklable(self.make_curriculum())

    def test_curriculum_accepts_the_space(self) -> None:
        curriculum_checks.check_curriculum_checks_the_space(self.make_curriculum())

    def test_curriculum_samples_tasks_of_the_setup(self) -> None:
        curriculum_checks.check_curriculum_samples_tasks(self.make_curriculum())

    def test_curriculum_is_deterministic(self) -> None:
        curriculum_checks.check_curriculum_deterministic(self.make_curriculum())

    def test_curriculum_summary_is_json(self) -> None:
        curriculum_checks.check_curriculum_summary_serialisable(self.make_curriculum())

    def test_a_continuous_curriculum_samples_the_box(self) -> None:
        curriculum_checks.check_curriculum_on_a_box(self.make_curriculum())
