"""Value estimates for a training environment that asks for them
(:class:`acg_core.interfaces.ValueReceiver`): a curriculum such as prioritised level replay
scores tasks with them (docs/curricula.md).

An off-policy actor-critic has no state-value network; its estimate of ``V(s)`` is the first
critic at the actor's deterministic action, ``Q₁(s, μ(s))`` (torch backend only).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["critic_values"]


def critic_values(model: Any) -> Callable[[Any], Sequence[float]]:
    """``observations → Q₁(s, μ(s))`` for a batch of observations, read from ``model``'s
    current networks (no gradient)."""
    import torch

    def values(observations: Any) -> Sequence[float]:
        with torch.no_grad():
            obs, _ = model.policy.obs_to_tensor(observations)
            actions = model.policy._predict(obs, deterministic=True)
            q = model.policy.critic(obs, actions)[0]
        return [float(v) for v in q.reshape(-1).cpu().numpy()]

    return values
