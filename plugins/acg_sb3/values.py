"""Value estimates for a training environment that asks for them
(:class:`acg_core.interfaces.ValueReceiver`): a curriculum such as prioritised level replay
scores tasks with them (docs/curricula.md).

What ``V(s)`` is depends on the policy's networks (torch backend only):

* an off-policy actor-critic (DDPG, TD3, SAC) has no state-value network; its estimate is the
  first critic at the actor's deterministic action, ``Q₁(s, μ(s))``;
* an on-policy actor-critic (PPO, A2C) has one: ``V(s)`` itself;
* a Q-network (DQN): ``max_a Q(s, a)``.

The batch is an array (first axis the batch) or, for a ``Dict`` observation space, a dict of
such arrays or a sequence of observation dicts (stacked key by key); SB3's ``obs_to_tensor``
then feeds the policy's ``MultiInputPolicy`` (and transposes image observations). With
``normalize`` the batch is first normalised by the model's current VecNormalize statistics
(read, not updated), as the policy sees its observations in training.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["critic_values"]


def critic_values(model: Any) -> Callable[[Any], Sequence[float]]:
    """``observations → V(s)`` for a batch of observations, read from ``model``'s current
    networks (no gradient)."""
    import torch

    policy = model.policy

    def estimate(obs: Any) -> Any:
        if hasattr(policy, "predict_values"):
            return policy.predict_values(obs)
        if hasattr(policy, "q_net"):
            return policy.q_net(obs).max(dim=1).values
        actions = policy._predict(obs, deterministic=True)
        return policy.critic(obs, actions)[0]

    norm = model.get_vec_normalize_env()  # normalize: the policy sees normalised observations

    def values(observations: Any) -> Sequence[float]:
        batch = _batch(observations)
        if norm is not None:
            batch = norm.normalize_obs(batch)
        with torch.no_grad():
            obs, _ = policy.obs_to_tensor(batch)
            v = estimate(obs)
        return [float(x) for x in v.reshape(-1).cpu().numpy()]

    return values


def _batch(observations: Any) -> Any:
    """A sequence of observation dicts as one dict of stacked arrays; anything else as it is."""
    import numpy as np

    if (
        isinstance(observations, (list, tuple))
        and observations
        and all(isinstance(o, dict) for o in observations)
    ):
        return {k: np.stack([np.asarray(o[k]) for o in observations]) for k in observations[0]}
    return observations
