"""The MuJoCo backend: the model is built in memory with :class:`mujoco.MjSpec`, no files.

The model is gymnasium's ``inverted_double_pendulum.xml`` with the task's constants put in:
a slider (the cart, limited to ``±rail_limit``), a hinge at the cart for the lower pole and a
hinge at the lower pole's end for the upper pole, all about the world y axis; a motor on the
slider with gear ``motor_force`` and control range [-1, 1]. The masses and inertias are set
explicitly (``inertiafromgeom="false"``) from :func:`acg_pendulum.constants.rods`, so they are
exactly those of the PyBullet backend; the geoms are only drawn (no contacts).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from acg_core.errors import OptionError

from .constants import rods

__all__ = ["INTEGRATORS", "MujocoBackend", "build_spec"]

INTEGRATORS = {
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
_CAPSULE = mujoco.mjtGeom.mjGEOM_CAPSULE
_HINGE = mujoco.mjtJoint.mjJNT_HINGE
_SLIDE = mujoco.mjtJoint.mjJNT_SLIDE
_Y_TO_X = [0.7071068, 0.0, 0.7071068, 0.0]  # rotates a capsule's z axis onto x


def build_spec(constants: dict[str, Any], integrator: str = "RK4") -> mujoco.MjSpec:
    """The pendulum of ``constants`` as an :class:`mujoco.MjSpec` (compile it to a model)."""
    if integrator not in INTEGRATORS:
        raise OptionError(
            "unknown MuJoCo integrator",
            key="integrator",
            value=integrator,
            accepted=", ".join(INTEGRATORS),
        )
    lower, upper = rods(constants)
    c = constants
    spec = mujoco.MjSpec()
    spec.modelname = "acg_double_inverted_pendulum"
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = float(c["timestep"])
    spec.option.integrator = INTEGRATORS[integrator]
    spec.option.gravity = [0.0, 0.0, -float(c["gravity"])]

    height = lower.length + upper.length
    world = spec.worldbody
    world.add_light(pos=[0.0, -1.0, 2.0 + height], dir=[0.0, 0.3, -1.0])
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        pos=[0, 0, -0.5],
        size=[40, 40, 0.1],
        rgba=[0.8, 0.9, 0.8, 1],
        contype=0,
        conaffinity=0,
    )
    world.add_geom(
        name="rail",
        type=_CAPSULE,
        quat=_Y_TO_X,
        size=[0.02, c["rail_limit"], 0],
        rgba=[0.3, 0.3, 0.7, 1],
        contype=0,
        conaffinity=0,
    )

    cart = world.add_body(
        name="cart", mass=float(c["cart_mass"]), ipos=[0, 0, 0], inertia=[0.05, 0.05, 0.05]
    )
    cart.add_joint(
        name="slider",
        type=_SLIDE,
        axis=[1, 0, 0],
        range=[-c["rail_limit"], c["rail_limit"]],
        limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        margin=0.01,
        damping=float(c["damping"]),
    )
    cart.add_geom(
        name="cart",
        type=_CAPSULE,
        quat=_Y_TO_X,
        size=[0.1, 0.1, 0],
        rgba=[0.7, 0.7, 0, 1],
        contype=0,
        conaffinity=0,
    )

    parent = cart
    for index, rod in enumerate((lower, upper), start=1):
        body = parent.add_body(
            name=f"pole{index}",
            pos=[0, 0, 0 if index == 1 else lower.length],
            mass=rod.mass,
            ipos=[0, 0, rod.com],
            inertia=list(rod.inertia_diagonal),
        )
        body.add_joint(
            name=f"hinge{index}", type=_HINGE, axis=[0, 1, 0], damping=float(c["damping"])
        )
        body.add_geom(
            name=f"cpole{index}",
            type=_CAPSULE,
            fromto=[0, 0, 0, 0, 0, rod.length],
            size=[rod.radius, 0, 0],
            rgba=[0, 0.7, 0.7, 1],
            contype=0,
            conaffinity=0,
        )
        parent = body
    parent.add_site(name="tip", pos=[0, 0, upper.length], size=[0.01, 0.01, 0.01])

    motor = spec.add_actuator(name="slide", target="slider", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    motor.gear = [float(c["motor_force"]), 0, 0, 0, 0, 0]
    motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    motor.ctrlrange = [-1.0, 1.0]
    return spec


class MujocoBackend:
    """One MuJoCo model and its data, for one environment.

    :param constants: the resolved constants (:func:`acg_pendulum.constants.resolve_constants`).
    :param integrator: ``"RK4"`` (default, gymnasium's), ``"Euler"``, ``"implicit"`` or
        ``"implicitfast"``.
    """

    def __init__(self, constants: dict[str, Any], integrator: str = "RK4") -> None:
        self.constants = constants
        self.model = build_spec(constants, integrator).compile()
        self.data = mujoco.MjData(self.model)
        self._tip = self.model.site("tip").id
        self._gear = float(constants["motor_force"])
        self._renderer: mujoco.Renderer | None = None
        mujoco.mj_forward(self.model, self.data)

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.data.qpos.copy(), self.data.qvel.copy()

    def step(self, force: float, substeps: int) -> None:
        # The motor's control is force / gear, so the cart gets exactly ``force`` newtons.
        self.data.ctrl[0] = force / self._gear
        mujoco.mj_step(self.model, self.data, nstep=substeps)
        # mj_step leaves site positions one step behind; the reward reads the tip.
        mujoco.mj_kinematics(self.model, self.data)

    def tip(self) -> tuple[float, float]:
        x, _, z = self.data.site_xpos[self._tip]
        return float(x), float(z)

    def render(self, width: int, height: int) -> np.ndarray:
        """Offscreen rendering needs an OpenGL context: on a machine without a display, set
        ``MUJOCO_GL=egl`` (or ``osmesa``) before MuJoCo is first imported; importing
        ``acg_pendulum`` first does that for you."""
        size = (width, height)
        if self._renderer is None or (self._renderer.width, self._renderer.height) != size:
            if self._renderer is not None:
                self._renderer.close()
            self.model.vis.global_.offwidth = max(width, self.model.vis.global_.offwidth)
            self.model.vis.global_.offheight = max(height, self.model.vis.global_.offheight)
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
        pole_height = float(self.constants["length1"] + self.constants["length2"])
        camera = mujoco.MjvCamera()
        camera.lookat[:] = [0.0, 0.0, pole_height / 2.0]
        camera.distance = 1.5 + 1.6 * max(pole_height, float(self.constants["rail_limit"]))
        camera.azimuth, camera.elevation = 90.0, -5.0
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
