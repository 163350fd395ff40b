"""The on-device path reads the ``functional`` flag before it builds any environment
(:func:`acg_batched.ondevice.forms_of`); the flag itself: tests/core/test_functional_flag.py."""

from __future__ import annotations

import pytest

pytest.importorskip("jax")

from acg_batched.ondevice import forms_of

from acg_core.envs.curriculum import CurriculumEnvFactory
from acg_core.interfaces import EnvFactory

from ..core.test_functional_flag import _TASK, _Claims, _Counting


def test_no_environment_is_built_for_a_simulator_without_the_form() -> None:
    sim = _Counting()
    factories = [EnvFactory(sim, _TASK, {"mass": 1.0}) for _ in range(4)]
    assert forms_of(factories) is None
    assert sim.built == 0


def test_a_curriculum_factory_is_not_stepped_on_the_device() -> None:
    assert forms_of([CurriculumEnvFactory(_Claims(), _TASK, {"mass": 1.0})]) is None
