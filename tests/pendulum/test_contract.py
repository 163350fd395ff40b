"""The pendulum plugins pass the contract suites of :mod:`acg_core.testing`."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pytest
from acg_pendulum import MjxSimulator, MujocoSimulator, PendulumParametriser, PybulletSimulator

from acg_core.task import Task
from acg_core.testing import ParametriserContract, SimulatorContract


def _physics() -> Mapping[str, Any]:
    return PendulumParametriser().physics(Task.of({"length1": 0.3, "length2": 1.1}))


class TestPendulumParametriser(ParametriserContract):
    def make_parametriser(self) -> PendulumParametriser:
        return PendulumParametriser()


class TestGymnasiumPresetParametriser(ParametriserContract):
    def make_parametriser(self) -> PendulumParametriser:
        return PendulumParametriser(preset="gymnasium", pole_mass=6.0)


class TestMujocoSimulator(SimulatorContract):
    def make_simulator(self) -> MujocoSimulator:
        return MujocoSimulator()

    def physics(self) -> Mapping[str, Any]:
        return _physics()


class TestPybulletSimulator(SimulatorContract):
    def make_simulator(self) -> PybulletSimulator:
        return PybulletSimulator()

    def physics(self) -> Mapping[str, Any]:
        return _physics()


@pytest.mark.slow
class TestMjxSimulator(SimulatorContract):
    def make_simulator(self) -> MjxSimulator:
        pytest.importorskip("mujoco.mjx")
        return MjxSimulator()

    def physics(self) -> Mapping[str, Any]:
        return _physics()


def test_mjx_refuses_an_integrator_mjx_lacks():
    from acg_core.errors import OptionError

    with pytest.raises(OptionError, match="implicit"):
        MjxSimulator(integrator="implicit")


def test_plugins_check_runs_without_a_config():
    """`acg plugins check mujoco|pybullet` builds environments from the simulator's own
    default_physics() (the default preset at 0.3-0.3)."""
    from typer.testing import CliRunner

    from acg_core.cli import app

    for name in ("mujoco", "pybullet"):
        res = CliRunner().invoke(app, ["plugins", "check", name])
        assert res.exit_code == 0, res.output
        assert "physics: the simulator's default_physics()" in res.output
        assert "ok   check_env_api" in res.output and "FAIL" not in res.output
