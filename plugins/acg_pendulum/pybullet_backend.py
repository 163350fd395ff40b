"""The PyBullet backend: the same pendulum built with ``createMultiBody``, in DIRECT mode.

We do not load an MJCF file: pybullet's MJCF loader drops joint damping and computes its own
capsule inertias (0.218 kg·m² for gymnasium's 0.6 m pole where MuJoCo has 0.155), which is why
Roboschool's pendulum and gymnasium's are not the same system. Instead the multibody is built
from :func:`acg_pendulum.constants.rods`, with the masses, inertias, joint axes, rail limit and
timestep of the MuJoCo backend, and:

* joint damping is applied by us, as a torque ``-damping · q̇`` on each joint at every
  physics timestep (PyBullet has no joint damping for a multibody built this way);
* PyBullet's default link damping (linear and angular 0.04) is set to zero, and the default
  velocity motors (which act as joint friction) are disabled;
* each backend owns one physics client, disconnected in :meth:`PybulletBackend.close`.
"""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np
import pybullet as pb

from acg_core.validate import integer

from .constants import rods

__all__ = ["PybulletBackend"]

_JOINTS = (0, 1, 2)  # slider, hinge1, hinge2
_Y_TO_X = pb.getQuaternionFromEuler([0.0, np.pi / 2, 0.0])


class PybulletBackend:
    """One PyBullet physics client holding one pendulum.

    :param constants: the resolved constants (:func:`acg_pendulum.constants.resolve_constants`).
    :param solver_iterations: constraint-solver iterations (only the rail limit uses the
        solver; default 50, PyBullet's).
    """

    def __init__(self, constants: dict[str, Any], solver_iterations: int = 50) -> None:
        integer(
            "solver_iterations",
            solver_iterations,
            low=1,
            accepted="an integer >= 1",
            message="must be a positive integer",
        )
        self.constants = constants
        self._damping = float(constants["damping"])
        self._state: tuple[np.ndarray, np.ndarray] | None = None  # joint state, until it changes
        self.client = pb.connect(pb.DIRECT)
        try:
            self._build(solver_iterations)
        except Exception:
            self.close()
            raise

    def _build(self, solver_iterations: int) -> None:
        c, cid = self.constants, self.client
        lower, upper = rods(c)
        pb.setGravity(0.0, 0.0, -float(c["gravity"]), physicsClientId=cid)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=float(c["timestep"]),
            numSubSteps=0,
            numSolverIterations=solver_iterations,
            physicsClientId=cid,
        )

        def capsule(
            radius: float,
            length: float,
            rgba: list[float],
            along_x: bool = False,
            offset: float = 0.0,
        ) -> int:
            return pb.createVisualShape(
                pb.GEOM_CAPSULE,
                radius=radius,
                length=length,
                rgbaColor=rgba,
                visualFramePosition=[0.0, 0.0, offset],
                visualFrameOrientation=_Y_TO_X if along_x else [0, 0, 0, 1],
                physicsClientId=cid,
            )

        rail = capsule(0.02, 2.0 * float(c["rail_limit"]), [0.3, 0.3, 0.7, 1], along_x=True)
        cart = capsule(0.1, 0.2, [0.7, 0.7, 0.0, 1], along_x=True)
        pole1 = capsule(lower.radius, lower.length, [0, 0.7, 0.7, 1], offset=lower.com)
        pole2 = capsule(upper.radius, upper.length, [0, 0.7, 0.7, 1], offset=upper.com)
        self.body = pb.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=-1,
            baseVisualShapeIndex=rail,
            basePosition=[0, 0, 0],
            linkMasses=[float(c["cart_mass"]), lower.mass, upper.mass],
            linkCollisionShapeIndices=[-1, -1, -1],
            linkVisualShapeIndices=[cart, pole1, pole2],
            # a link's frame is its joint's frame; positions are relative to the parent's frame
            linkPositions=[[0, 0, 0], [0, 0, 0], [0, 0, lower.length]],
            linkOrientations=[[0, 0, 0, 1]] * 3,
            linkInertialFramePositions=[[0, 0, 0], [0, 0, lower.com], [0, 0, upper.com]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3,
            linkParentIndices=[0, 1, 2],
            linkJointTypes=[pb.JOINT_PRISMATIC, pb.JOINT_REVOLUTE, pb.JOINT_REVOLUTE],
            linkJointAxis=[[1, 0, 0], [0, 1, 0], [0, 1, 0]],
            physicsClientId=cid,
        )
        inertias = [(0.05, 0.05, 0.05), lower.inertia_diagonal, upper.inertia_diagonal]
        # One setting per call: PyBullet 3.2 drops localInertiaDiagonal when it is passed
        # together with linearDamping/angularDamping/maxJointVelocity.
        for link, inertia in zip((-1, *_JOINTS), [(0.0, 0.0, 0.0), *inertias], strict=True):
            if link >= 0:
                pb.changeDynamics(
                    self.body, link, localInertiaDiagonal=list(inertia), physicsClientId=cid
                )
                pb.changeDynamics(self.body, link, maxJointVelocity=1000.0, physicsClientId=cid)
            pb.changeDynamics(self.body, link, linearDamping=0.0, physicsClientId=cid)
            pb.changeDynamics(self.body, link, angularDamping=0.0, physicsClientId=cid)
        limit = float(c["rail_limit"])
        pb.changeDynamics(
            self.body, 0, jointLowerLimit=-limit, jointUpperLimit=limit, physicsClientId=cid
        )
        pb.setJointMotorControlArray(
            self.body,
            list(_JOINTS),
            pb.VELOCITY_CONTROL,
            forces=[0.0, 0.0, 0.0],
            physicsClientId=cid,
        )

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        self._state = None
        for joint in _JOINTS:
            pb.resetJointState(
                self.body,
                joint,
                float(qpos[joint]),
                float(qvel[joint]),
                physicsClientId=self.client,
            )

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        # observation and reward both read the state after a step: ask the engine once
        if self._state is None:
            states = pb.getJointStates(self.body, list(_JOINTS), physicsClientId=self.client)
            self._state = (
                np.array([s[0] for s in states], dtype=np.float64),
                np.array([s[1] for s in states], dtype=np.float64),
            )
        return self._state[0].copy(), self._state[1].copy()

    def step(self, force: float, substeps: int) -> None:
        cid, d = self.client, self._damping
        self._state = None
        for _ in range(substeps):
            if d:
                qdot = [
                    s[1] for s in pb.getJointStates(self.body, list(_JOINTS), physicsClientId=cid)
                ]
                forces = [force - d * qdot[0], -d * qdot[1], -d * qdot[2]]
            else:
                forces = [force, 0.0, 0.0]
            pb.setJointMotorControlArray(
                self.body, list(_JOINTS), pb.TORQUE_CONTROL, forces=forces, physicsClientId=cid
            )
            pb.stepSimulation(physicsClientId=cid)

    def tip(self) -> tuple[float, float]:
        state = pb.getLinkState(
            self.body, 2, computeForwardKinematics=True, physicsClientId=self.client
        )
        frame_pos, frame_orn = state[4], state[5]
        rotation = np.array(pb.getMatrixFromQuaternion(frame_orn)).reshape(3, 3)
        along_pole = np.array([0.0, 0.0, float(self.constants["length2"])])
        tip = np.asarray(frame_pos) + rotation @ along_pole
        return float(tip[0]), float(tip[2])

    def render(self, width: int, height: int) -> np.ndarray:
        pole_height = float(self.constants["length1"] + self.constants["length2"])
        distance = 1.5 + 1.6 * max(pole_height, float(self.constants["rail_limit"]))
        view = pb.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=[0.0, 0.0, pole_height / 2.0],
            distance=distance,
            yaw=0.0,
            pitch=-5.0,
            roll=0.0,
            upAxisIndex=2,
        )
        projection = pb.computeProjectionMatrixFOV(
            fov=45.0, aspect=width / height, nearVal=0.05, farVal=50.0
        )
        _, _, rgba, _, _ = pb.getCameraImage(
            width,
            height,
            view,
            projection,
            renderer=pb.ER_TINY_RENDERER,
            physicsClientId=self.client,
        )
        image = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
        return image[:, :, :3].copy()

    def __del__(self) -> None:
        # an environment dropped without close() must not keep its physics client
        with contextlib.suppress(Exception):  # interpreter shutdown: pybullet may be gone
            self.close()

    def close(self) -> None:
        client = getattr(self, "client", None)
        if client is not None and client >= 0:
            if pb.isConnected(physicsClientId=client):
                pb.disconnect(physicsClientId=client)
            self.client = None
