"""``batched-ddpg``, ``-td3``, ``-sac``: an iteration's attempts trained as one vectorised JAX
program.

The SB3 DDPG learner's defaults, evaluation and solve rule (``acg_sb3``), with K members --
actors, critics, targets, Adam states, replay buffers, environments -- stepped together and one
jitted update of all K per environment step. Executors hand it whole iterations through
:meth:`~acg_core.interfaces.Learner.learn_batch`. Options and reproducibility:
``docs/learners.md``, "Batched DDPG". Needs the optional extra ``acg[batched]`` (JAX).

Registered through the entry point ``batched = "acg_batched"`` of the ``acg`` group. Importing
this package does not import JAX.
"""

from __future__ import annotations

from acg_core.plugin import Registry, impl

from .learner import BatchedDDPGLearner, BatchedSACLearner, BatchedTD3Learner
from .options import DEFAULTS

__all__ = [
    "DEFAULTS",
    "BatchedDDPGLearner",
    "BatchedSACLearner",
    "BatchedTD3Learner",
    "acg_register_learners",
]


@impl
def acg_register_learners(register: Registry) -> None:
    """Register ``batched-ddpg``, ``batched-td3`` and ``batched-sac``."""
    register.add(
        "batched-ddpg",
        BatchedDDPGLearner,
        description="DDPG in JAX, an iteration's attempts trained together (vmap); acg[batched]",
    )
    register.add(
        "batched-td3",
        BatchedTD3Learner,
        description="TD3 in the batched-ddpg program (twin critics, delay, smoothing)",
    )
    register.add(
        "batched-sac",
        BatchedSACLearner,
        description="SAC in the batched-ddpg program (squashed Gaussian, twin critics, entropy)",
    )
