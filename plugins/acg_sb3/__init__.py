"""Stable-Baselines3 learners for ``acg``: ``ddpg`` (the default), ``td3``, ``sac`` (Box
actions), ``ppo``, ``a2c`` (any action space) and ``dqn`` (Discrete actions).

Each trains on a task from scratch or from a prior policy file, within the attempt's budget,
evaluating every ``eval_every`` timesteps, and stops as soon as the threshold is reached. All
but ``a2c`` run on SBX (SB3's JAX implementation) with ``backend = "jax"`` when the optional
extra ``acg[jax]`` is installed. The table of algorithms: :mod:`acg_sb3.algorithms`. Options,
transfer and solve semantics: ``docs/learners.md``.

Registered through the entry point ``sb3 = "acg_sb3"`` of the ``acg`` group. Importing this
package imports neither torch nor JAX.
"""

from __future__ import annotations

from acg_core.plugin import Registry, impl

from .algorithms import ALGORITHMS
from .learner import (
    REPLAY_SUFFIX,
    A2CLearner,
    DDPGLearner,
    DQNLearner,
    PPOLearner,
    SACLearner,
    SB3Learner,
    TD3Learner,
)
from .options import ACG_OPTIONS, ALGORITHM_DEFAULTS

__all__ = [
    "ACG_OPTIONS",
    "ALGORITHMS",
    "ALGORITHM_DEFAULTS",
    "LEARNERS",
    "REPLAY_SUFFIX",
    "A2CLearner",
    "DDPGLearner",
    "DQNLearner",
    "PPOLearner",
    "SACLearner",
    "SB3Learner",
    "TD3Learner",
    "acg_register_learners",
]

#: The learner class of every name of :data:`ALGORITHMS`.
LEARNERS: dict[str, type[SB3Learner]] = {
    cls.algorithm: cls
    for cls in (DDPGLearner, TD3Learner, SACLearner, PPOLearner, A2CLearner, DQNLearner)
}


@impl
def acg_register_learners(register: Registry) -> None:
    """Register ``ddpg``, ``td3``, ``sac``, ``ppo``, ``a2c`` and ``dqn``."""
    for name, cls in LEARNERS.items():
        record = ALGORITHMS[name]
        backends = "torch" if record.sbx_states is None else "torch, or SBX with backend='jax'"
        default = "; the default" if name == "ddpg" else ""
        register.add(
            name,
            cls,
            description=f"{record.class_name} over Stable-Baselines3 ({backends}); "
            f"{'/'.join(record.action_spaces)} actions{default}",
        )
