"""The ``gymnasium`` preset is gymnasium's ``InvertedDoublePendulum-v5`` model, constant for
constant: on MuJoCo the two models integrate to the same trajectory.

The reference is gymnasium's own ``inverted_double_pendulum.xml``, loaded with MuJoCo
directly (so the test does not need ``gymnasium[mujoco]``), with one documented change: its
``1e-5`` m/s² of sideways gravity, which we leave out, is set to zero.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium
import mujoco
import numpy as np
import pytest
from acg_pendulum import resolve_constants
from acg_pendulum.env import BACKENDS

XML = (
    Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets" / "inverted_double_pendulum.xml"
)


@pytest.fixture()
def reference() -> tuple[mujoco.MjModel, mujoco.MjData]:
    if not XML.exists():
        pytest.skip(f"gymnasium's model file is not installed at {XML}")
    model = mujoco.MjModel.from_xml_path(str(XML))
    model.opt.gravity[0] = 0.0
    return model, mujoco.MjData(model)


def test_masses_inertias_and_joints_are_gymnasiums(reference) -> None:
    model, _ = reference
    ours = BACKENDS["mujoco"](resolve_constants("gymnasium")).model
    for name_ref, name in (("pole", "pole1"), ("pole2", "pole2")):
        np.testing.assert_allclose(ours.body(name).mass, model.body(name_ref).mass, rtol=1e-9)
        np.testing.assert_allclose(ours.body(name).inertia, model.body(name_ref).inertia, rtol=1e-7)
        np.testing.assert_allclose(ours.body(name).ipos, model.body(name_ref).ipos, atol=1e-12)
    np.testing.assert_allclose(ours.body("cart").mass, model.body("cart").mass, rtol=1e-9)
    np.testing.assert_allclose(ours.dof_damping, model.dof_damping)
    np.testing.assert_allclose(ours.actuator_gear[0, 0], model.actuator_gear[0, 0])
    np.testing.assert_allclose(ours.jnt_range[0], model.jnt_range[0])
    assert (ours.opt.timestep, ours.opt.integrator) == (model.opt.timestep, model.opt.integrator)


def test_trajectory_is_gymnasiums(reference) -> None:
    model, data = reference
    constants = resolve_constants("gymnasium")
    ours = BACKENDS["mujoco"](constants)
    start = np.array([0.0, 0.02, -0.01])
    data.qpos[:] = start
    ours.set_state(start, np.zeros(3))
    for k in range(20):  # 1 s of env steps, gymnasium's frame skip of 5
        action = 0.1 * np.sin(k / 3)
        data.ctrl[0] = action
        mujoco.mj_step(model, data, nstep=5)
        ours.step(constants["motor_force"] * action, constants["frame_skip"])
    qpos, qvel = ours.get_state()
    assert np.abs(data.qpos[1:]).max() > 1.0  # the poles fell a long way: a real comparison
    np.testing.assert_allclose(qpos, data.qpos, atol=1e-9)
    np.testing.assert_allclose(qvel, data.qvel, atol=1e-8)
