"""The ``functional`` flag: a simulator declares that its environments offer a functional form
(:mod:`acg_core.functional`); a factory reports it without building an environment (a subclass
that builds something else, the curriculum's, has none), and the simulator contract checks the
promise both ways. What the on-device learner does with it: tests/batched/test_forms_of.py."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pytest

from acg_core.envs.curriculum import CurriculumEnvFactory
from acg_core.interfaces import EnvFactory, Simulator
from acg_core.task import Task
from acg_core.testing.checks import PointMassSimulator, check_functional_declared

_TASK = Task.of({"mass": 1.0})


class _Counting(PointMassSimulator):
    """The point mass, counting the environments it builds."""

    def __init__(self) -> None:
        self.built = 0

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> Any:
        self.built += 1
        return super().make_env(physics, render_mode=render_mode)


class _Claims(PointMassSimulator):
    """Declares a functional form its environments do not offer."""

    functional = True


class _FakeForm:
    params: Any = None
    observation_size = 2
    action_size = 1
    episode_steps = 10
    signature = "fake"

    def reset(self, params: Any, key: Any) -> tuple[Any, Any]:
        raise NotImplementedError

    def step(self, params: Any, state: Any, action: Any) -> tuple[Any, Any, Any, Any]:
        raise NotImplementedError


class _Hides(PointMassSimulator):
    """Offers a functional form without declaring it."""

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> Any:
        env = super().make_env(physics, render_mode=render_mode)
        env.functional = _FakeForm  # type: ignore[attr-defined]  # called: returns the form
        return env


class _WrongSizes(_Hides):
    functional = True

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> Any:
        env = super().make_env(physics, render_mode=render_mode)
        form = _FakeForm()
        form.observation_size = 7
        env.functional = lambda: form  # type: ignore[attr-defined]
        return env


def test_a_factory_reports_its_simulators_flag() -> None:
    assert EnvFactory(_Claims(), _TASK, {"mass": 1.0}).functional
    assert not EnvFactory(PointMassSimulator(), _TASK, {"mass": 1.0}).functional


def test_a_curriculum_factory_never_has_a_functional_form() -> None:
    assert not CurriculumEnvFactory(_Claims(), _TASK, {"mass": 1.0}).functional


def test_a_factory_subclass_that_builds_something_else_has_none() -> None:
    class Wrapped(EnvFactory):
        def __call__(self, render_mode: str | None = None) -> Any:
            return super().__call__(render_mode)

    assert not Wrapped(_Claims(), _TASK, {"mass": 1.0}).functional


def test_the_pendulum_simulators_declare_what_they_offer() -> None:
    from acg_pendulum.simulators import MujocoSimulator

    assert not MujocoSimulator.functional
    pytest.importorskip("mujoco.mjx")
    from acg_pendulum.simulators import MjxSimulator

    assert MjxSimulator.functional


@pytest.mark.parametrize(
    ("sim", "message"),
    [
        (_Claims(), "declares functional = True, but"),
        (_Hides(), "does not declare functional = True"),
        (_WrongSizes(), r"sizes \(observation 7, action 1\) differ"),
    ],
)
def test_the_contract_check_holds_a_simulator_to_its_flag(sim: Simulator, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_functional_declared(sim, {"mass": 1.0})


def test_the_contract_check_passes_an_honest_simulator() -> None:
    check_functional_declared(PointMassSimulator(), {"mass": 1.0})
