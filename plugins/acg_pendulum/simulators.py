"""The ``mujoco``, ``pybullet`` and ``mjx`` simulators: all build
``acg/DoubleInvertedPendulum-v0`` through ``gymnasium.make``, differing only in the backend (and
its engine options).

They hold only their options, so they pickle into worker processes; every environment they
make is independent and owns its engine (a MuJoCo model, or a PyBullet DIRECT client).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym

from acg_core.errors import OptionError
from acg_core.interfaces import Simulator
from acg_core.validate import integer

from .env import ENV_ID

__all__ = [
    "INTEGRATOR_NAMES",
    "MJX_INTEGRATOR_NAMES",
    "MjxSimulator",
    "MujocoSimulator",
    "PybulletSimulator",
    "make_env",
]

#: MuJoCo integrators (:data:`acg_pendulum.mujoco_backend.INTEGRATORS`, named without
#: importing mujoco).
INTEGRATOR_NAMES = ("RK4", "Euler", "implicit", "implicitfast")
#: the ones MJX implements (:data:`acg_pendulum.mjx_backend.MJX_INTEGRATORS`)
MJX_INTEGRATOR_NAMES = ("RK4", "Euler", "implicitfast")


def make_env(
    backend: str,
    physics: Mapping[str, Any],
    *,
    render_mode: str | None = None,
    backend_options: Mapping[str, Any] | None = None,
) -> gym.Env:
    """``gymnasium.make("acg/DoubleInvertedPendulum-v0", backend=..., **physics)``."""
    from . import register_env

    register_env()
    return gym.make(
        ENV_ID,
        backend=backend,
        render_mode=render_mode,
        backend_options=dict(backend_options or {}),
        **dict(physics),
    )


def _default_physics() -> dict[str, Any]:
    """The default preset's constants at the paper's initial task 0.3-0.3, for
    ``acg plugins check`` without a config."""
    from acg_core.task import Task

    from .parametriser import PendulumParametriser

    return PendulumParametriser().physics(Task.of({"length1": 0.3, "length2": 0.3}))


class MujocoSimulator(Simulator):
    """The pendulum on MuJoCo, its model built in memory for each task.

    :param integrator: ``"RK4"`` (default, as gymnasium's model), ``"Euler"``, ``"implicit"``
        or ``"implicitfast"``.

    Renders offscreen with ``mujoco.Renderer`` (EGL without a display, see ``_gl.py``).
    """

    renders = True

    def __init__(self, integrator: str = "RK4") -> None:
        if integrator not in INTEGRATOR_NAMES:
            raise OptionError(
                "unknown MuJoCo integrator",
                key="integrator",
                value=integrator,
                accepted=", ".join(INTEGRATOR_NAMES),
            )
        self.integrator = integrator

    def default_physics(self) -> dict[str, Any]:
        return _default_physics()

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> gym.Env:
        return make_env(
            "mujoco",
            physics,
            render_mode=render_mode,
            backend_options={"integrator": self.integrator},
        )

    def __repr__(self) -> str:
        return f"MujocoSimulator(integrator={self.integrator!r})"


class PybulletSimulator(Simulator):
    """The pendulum on PyBullet (DIRECT mode, one physics client per environment).

    :param solver_iterations: constraint-solver iterations per timestep (default 50; only the
        rail limit uses the solver).

    Renders with PyBullet's TinyRenderer (software, no OpenGL needed).
    """

    renders = True

    def __init__(self, solver_iterations: int = 50) -> None:
        self.solver_iterations = integer(
            "solver_iterations",
            solver_iterations,
            low=1,
            high=1000,
            accepted="an integer in [1, 1000]",
            message="must be a whole number",
        )

    def default_physics(self) -> dict[str, Any]:
        return _default_physics()

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> gym.Env:
        return make_env(
            "pybullet",
            physics,
            render_mode=render_mode,
            backend_options={"solver_iterations": self.solver_iterations},
        )

    def __repr__(self) -> str:
        return f"PybulletSimulator(solver_iterations={self.solver_iterations})"


class MjxSimulator(Simulator):
    """The pendulum on MJX (``mujoco.mjx``, MuJoCo in JAX): the MuJoCo simulator's model,
    stepped on the JAX device. Needs the ``mjx`` extra (``pip install 'acg[mjx]'``).

    :param integrator: ``"RK4"`` (default, as the ``mujoco`` simulator), ``"Euler"`` or
        ``"implicitfast"``.

    Its gym env works with every learner (one jitted step per ``env.step``: slower than CPU
    MuJoCo) and offers its functional form, ``env.unwrapped.functional()``
    (:class:`acg_core.functional.FunctionalEnv`), which ``batched-ddpg`` steps inside its
    compiled program. Renders with CPU MuJoCo's renderer at the MJX state.
    """

    renders = True
    functional = True

    def __init__(self, integrator: str = "RK4") -> None:
        if integrator not in MJX_INTEGRATOR_NAMES:
            raise OptionError(
                "integrator not available in MJX",
                key="integrator",
                value=integrator,
                accepted=", ".join(MJX_INTEGRATOR_NAMES),
            )
        self.integrator = integrator

    def default_physics(self) -> dict[str, Any]:
        return _default_physics()

    def make_env(self, physics: Mapping[str, Any], *, render_mode: str | None = None) -> gym.Env:
        return make_env(
            "mjx",
            physics,
            render_mode=render_mode,
            backend_options={"integrator": self.integrator},
        )

    def __repr__(self) -> str:
        return f"MjxSimulator(integrator={self.integrator!r})"
