"""A simulator emitting NaN or inf observations (issue 12): the contract check names it, and
a run fails cleanly, the attempt's error naming the simulator, the task and "non-finite
observation" (every environment the engine hands to a learner is checked)."""

from __future__ import annotations

import math

import pytest
from acg_toy import ToySimulator

from acg_core.interfaces import EnvFactory
from acg_core.outcomes import NonFiniteObservation
from acg_core.task import Task
from acg_core.testing import check_simulator
from acg_core.testing.kit import run_toy, toy_config

from .faulty import FaultySimulator

PHYSICS = {"params": {"x": 1.0, "y": 1.0}, "mass": 1.2}


@pytest.mark.parametrize(("value", "at_step"), [("nan", 0), ("nan", 3), ("inf", 5)])
def test_the_contract_check_names_a_non_finite_observation(value, at_step):
    with pytest.raises(AssertionError, match=r"non-finite observation at (reset|step)"):
        check_simulator(FaultySimulator(value=value, at_step=at_step), PHYSICS)


def test_a_finite_simulator_passes_the_check():
    check_simulator(ToySimulator(), PHYSICS)


def test_the_engines_environments_raise_at_the_first_non_finite_observation():
    factory = EnvFactory(FaultySimulator(at_step=2), Task.of(PHYSICS["params"]), PHYSICS, "faulty")
    env = factory()
    obs, _ = env.reset(seed=0)
    assert all(math.isfinite(v) for v in obs)
    env.step(env.action_space.sample())
    with pytest.raises(NonFiniteObservation, match=r"simulator 'faulty' .* on task 1-1 at step 2"):
        env.step(env.action_space.sample())


@pytest.mark.parametrize("workers", [1, 2])
def test_a_run_on_a_non_finite_simulator_fails_naming_it(tmp_path, faulty_manager, workers):
    cfg = toy_config({"x": 0, "y": 0}, {"x": 2, "y": 2}, learner={"name": "faulty", "step_env": 10})
    cfg["simulator"] = {"name": "faulty", "on": ["1-1"], "value": "inf"}
    result = run_toy(cfg, tmp_path / "run", faulty_manager, workers=workers)
    assert result["status"] == "failed"
    error = result["error"]
    assert "simulator 'faulty' gave a non-finite observation on task 1-1 at step 3" in error
    assert "Traceback" not in error
    assert (tmp_path / "run" / "curriculum.json").exists()
