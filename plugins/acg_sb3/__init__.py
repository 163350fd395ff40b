"""Stable-Baselines3 learners for ``acg``: ``ddpg`` (the default), ``td3`` and ``sac``.

Each trains on a task from scratch or from a prior policy file, within the attempt's budget,
evaluating every ``eval_every`` timesteps, and stops as soon as the threshold is reached. The
same three run on SBX (SB3's JAX implementation) with ``backend = "jax"`` when the optional
extra ``acg[jax]`` is installed. Options, transfer and solve semantics: ``docs/learners.md``.

Registered through the entry point ``sb3 = "acg_sb3"`` of the ``acg`` group. Importing this
package imports neither torch nor JAX.
"""

from __future__ import annotations

from acg_core.plugin import Registry, impl

from .learner import REPLAY_SUFFIX, DDPGLearner, SACLearner, SB3Learner, TD3Learner
from .options import ACG_OPTIONS, ALGORITHM_DEFAULTS

__all__ = [
    "ACG_OPTIONS",
    "ALGORITHM_DEFAULTS",
    "REPLAY_SUFFIX",
    "DDPGLearner",
    "SACLearner",
    "SB3Learner",
    "TD3Learner",
    "acg_register_learners",
]


@impl
def acg_register_learners(register: Registry) -> None:
    """Register ``ddpg``, ``td3`` and ``sac``."""
    register.add(
        "ddpg",
        DDPGLearner,
        description="DDPG over Stable-Baselines3 (torch) or SBX (backend='jax'); the default",
    )
    register.add(
        "td3", TD3Learner, description="TD3 over Stable-Baselines3 (torch) or SBX (backend='jax')"
    )
    register.add(
        "sac", SACLearner, description="SAC over Stable-Baselines3 (torch) or SBX (backend='jax')"
    )
