"""The parametric double inverted pendulum: the paper's task family, on MuJoCo, PyBullet and MJX.

Registers, through the ``acg`` entry-point group,

* the parametriser ``pendulum`` (:class:`PendulumParametriser`), and
* the simulators ``mujoco`` (:class:`MujocoSimulator`), ``pybullet``
  (:class:`PybulletSimulator`) and ``mjx`` (:class:`MjxSimulator`, the ``mjx`` extra),

and, when imported, the gymnasium environment ``acg/DoubleInvertedPendulum-v0``::

    import gymnasium as gym
    import acg_pendulum  # registers the id (or write "acg_pendulum:acg/DoubleInvertedPendulum-v0")

    env = gym.make("acg/DoubleInvertedPendulum-v0", length1=0.3, length2=1.1, backend="pybullet")

Gymnasium 1.x has no entry-point discovery of third-party environments, hence the import (or
the ``module:`` prefix, which makes ``gym.make`` import the module itself). The physics, the
presets and the reward are documented in ``docs/pendulum.md``.
"""

from __future__ import annotations

from acg_core.plugin import Registry, impl

# first: sets MUJOCO_GL=egl on a machine without a display, before anything imports MuJoCo
from . import _gl  # noqa: F401
from .constants import DEFAULT_PRESET, PARAMETERS, PRESETS, resolve_constants
from .env import ENV_ID, OBSERVATION_NAMES, DoubleInvertedPendulumEnv
from .parametriser import PAPER_VALUES, PendulumParametriser, paper_grid
from .simulators import MjxSimulator, MujocoSimulator, PybulletSimulator

__all__ = [
    "DEFAULT_PRESET",
    "ENV_ID",
    "OBSERVATION_NAMES",
    "PAPER_VALUES",
    "PARAMETERS",
    "PRESETS",
    "DoubleInvertedPendulumEnv",
    "MjxSimulator",
    "MujocoSimulator",
    "PendulumParametriser",
    "PybulletSimulator",
    "paper_grid",
    "register_env",
    "resolve_constants",
]


def register_env() -> None:
    """Register ``acg/DoubleInvertedPendulum-v0`` with gymnasium (idempotent).

    No ``max_episode_steps``: the environment truncates itself after its ``episode_steps``
    constant, which is a keyword argument like every other constant.
    """
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="acg_pendulum.env:DoubleInvertedPendulumEnv")


register_env()


@impl
def acg_register_parametrisers(register: Registry) -> None:
    register.add(
        "pendulum",
        PendulumParametriser,
        description="double inverted pendulum on a cart; pole lengths (and any "
        "constant) as dimensions; presets roboschool, gymnasium; context_in_observation",
    )


@impl
def acg_register_simulators(register: Registry) -> None:
    register.add(
        "mujoco",
        MujocoSimulator,
        description="acg/DoubleInvertedPendulum-v0 on MuJoCo (model built in memory)",
    )
    register.add(
        "pybullet",
        PybulletSimulator,
        description="acg/DoubleInvertedPendulum-v0 on PyBullet (DIRECT, one client per env)",
    )
    register.add(
        "mjx",
        MjxSimulator,
        description="acg/DoubleInvertedPendulum-v0 on MJX (MuJoCo in JAX; functional form "
        "for on-device learners; extra 'mjx')",
    )
