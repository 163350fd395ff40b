"""The ``pendulum`` parametriser: presets, options, ranges, dimensions, and its registration."""

from __future__ import annotations

import json
import pickle

import pytest
from acg_pendulum import (
    PARAMETERS,
    MujocoSimulator,
    PendulumParametriser,
    PybulletSimulator,
    paper_grid,
)
from acg_pendulum.constants import preset_constants, rods

from acg_core.errors import OptionError
from acg_core.plugin.manager import PluginManager
from acg_core.task import Task


def test_default_preset_is_roboschool_and_dimensions_are_the_pole_lengths() -> None:
    p = PendulumParametriser()
    assert p.preset == "roboschool"
    assert p.default_dimensions() == ("length1", "length2")
    assert p.constants == preset_constants("roboschool")
    assert set(p.parameters()) == set(PARAMETERS)


@pytest.mark.parametrize(
    "preset, expected",
    [
        (
            "roboschool",
            {
                "motor_force": 200.0,
                "timestep": 0.0165,
                "frame_skip": 1,
                "gravity": 9.8,
                "damping": 0.0,
                "velocity_weight1": 0.0,
                "pole_shape": "cylinder",
            },
        ),
        (
            "gymnasium",
            {
                "motor_force": 500.0,
                "timestep": 0.01,
                "frame_skip": 5,
                "gravity": 9.81,
                "damping": 0.05,
                "velocity_weight1": 1e-3,
                "velocity_weight2": 5e-3,
                "pole_shape": "capsule",
            },
        ),
    ],
)
def test_presets_hold_the_documented_constants(preset: str, expected: dict) -> None:
    constants = PendulumParametriser(preset=preset).constants
    assert {k: constants[k] for k in expected} == expected
    # both: gymnasium's masses from density 1000 (a 0.6 m pole of radius 0.045 is 4.199 kg)
    assert constants["pole_mass"] == pytest.approx(2 * 4.19873858, rel=1e-8)
    assert constants["cart_mass"] == pytest.approx(10.47197551, rel=1e-8)
    assert constants["episode_steps"] == 1000


def test_physics_puts_the_task_in_and_is_json_serialisable() -> None:
    p = PendulumParametriser(preset="gymnasium", damping=0.1)
    physics = p.physics(Task.of({"length1": 0.3, "length2": 1.1}))
    assert (physics["length1"], physics["length2"], physics["damping"]) == (0.3, 1.1, 0.1)
    assert json.loads(json.dumps(physics)) == physics
    assert isinstance(physics["frame_skip"], int)


def test_total_pole_mass_is_constant_across_the_grid() -> None:
    p = PendulumParametriser()
    masses = {p.physics(t)["pole_mass"] for t in paper_grid()}
    assert len(paper_grid()) == 25 and len(masses) == 1


def test_any_constant_can_be_a_task_dimension() -> None:
    p = PendulumParametriser()
    task = Task.of({"length1": 0.5, "length2": 0.9, "pole_mass": 4.0, "frame_skip": 2})
    p.validate(task)
    physics = p.physics(task)
    assert (physics["pole_mass"], physics["frame_skip"]) == (4.0, 2)


@pytest.mark.parametrize(
    "options, key",
    [
        ({"length1": 5.0}, "length1"),
        ({"pole_mass": -1.0}, "pole_mass"),
        ({"timestep": 0.5}, "timestep"),
        ({"frame_skip": 2.5}, "frame_skip"),
        ({"motor_force": "strong"}, "motor_force"),
        ({"pole_length": 0.4}, "pole_length"),
        ({"preset": "roboschool2"}, "preset"),
        ({"pole_shape": "cube"}, "pole_shape"),
    ],
)
def test_bad_options_are_option_errors_naming_the_key(options: dict, key: str) -> None:
    with pytest.raises(OptionError) as raised:
        PendulumParametriser(**options)
    assert raised.value.key == key
    assert raised.value.accepted  # says what would be accepted


@pytest.mark.parametrize(
    "params, key",
    [
        ({"length1": 0.3, "length2": 3.5}, "length2"),
        ({"length1": 0.3, "mass": 1.0}, "mass"),
        ({"length1": 0.3, "episode_steps": 10.5}, "episode_steps"),
    ],
)
def test_out_of_range_task_values_are_option_errors(params: dict, key: str) -> None:
    p = PendulumParametriser()
    for call in (p.validate, p.physics):
        with pytest.raises(OptionError) as raised:
            call(Task.of(params))
        assert raised.value.key == key


def test_pole_shape_sets_the_inertia_not_the_mass() -> None:
    task = Task.of({"length1": 0.3, "length2": 0.3})
    poles = {
        shape: rods(PendulumParametriser(pole_shape=shape).physics(task))
        for shape in ("cylinder", "capsule")
    }
    assert poles["cylinder"][0].mass == poles["capsule"][0].mass
    # the caps put mass beyond both ends: more inertia
    assert poles["capsule"][0].inertia_transverse > poles["cylinder"][0].inertia_transverse
    cylinder = poles["cylinder"][0]
    assert cylinder.inertia_transverse == pytest.approx(
        cylinder.mass * (0.3**2 / 12 + 0.045**2 / 4)
    )


def test_valid_ranges_are_declared_and_contain_both_presets() -> None:
    for preset in ("roboschool", "gymnasium"):
        for name, spec in PendulumParametriser(preset=preset).parameters().items():
            assert spec.low <= spec.default <= spec.high, name
            assert spec.doc, name
    grid = PARAMETERS["length1"]
    assert grid.low <= 0.3 and grid.high >= 1.1


def test_components_pickle_and_compare() -> None:
    p = PendulumParametriser(preset="gymnasium", cart_mass=5.0)
    assert pickle.loads(pickle.dumps(p)) == p
    assert p != PendulumParametriser(preset="gymnasium")
    assert "cart_mass=5.0" in repr(p)
    for sim in (MujocoSimulator(integrator="Euler"), PybulletSimulator(solver_iterations=10)):
        clone = pickle.loads(pickle.dumps(sim))
        assert vars(clone) == vars(sim)


@pytest.mark.parametrize(
    "factory, options, key",
    [
        (MujocoSimulator, {"integrator": "leapfrog"}, "integrator"),
        (PybulletSimulator, {"solver_iterations": 0}, "solver_iterations"),
        (PybulletSimulator, {"solver_iterations": True}, "solver_iterations"),
    ],
)
def test_bad_simulator_options_are_option_errors(factory, options: dict, key: str) -> None:
    with pytest.raises(OptionError) as raised:
        factory(**options)
    assert raised.value.key == key


def test_registered_through_the_acg_entry_point_group() -> None:
    pm = PluginManager(autoload=True, block=())
    assert isinstance(
        pm.create("parametriser", "pendulum", {"preset": "gymnasium"}), PendulumParametriser
    )
    assert isinstance(pm.create("simulator", "mujoco", {}), MujocoSimulator)
    assert isinstance(
        pm.create("simulator", "pybullet", {"solver_iterations": 20}), PybulletSimulator
    )
    assert pm.get("simulator", "pybullet").plugin == "pendulum"
    with pytest.raises(OptionError):
        pm.create("parametriser", "pendulum", {"pole_lenght": 1.0})
