"""A member's replay buffer: a ring of transitions in host memory (numpy), sampled with the
member's own generator, as SB3's ``ReplayBuffer`` samples (uniform over what is stored)."""

from __future__ import annotations

import numpy as np

from .ddpg import Minibatch

__all__ = ["Replay", "capacity_for"]


def capacity_for(buffer_size: int, budget: int, carried: int = 0) -> int:
    """The transitions to allocate: ``buffer_size``, or what the attempt can fill when that is
    less -- one per training timestep of its ``budget``, plus ``carried`` ones a transfer
    brings. Nothing the ring would keep is lost (it never wraps before ``buffer_size``), so the
    numbers are those of a ``buffer_size`` ring."""
    return max(1, min(buffer_size, budget + carried))


class Replay:
    """``capacity`` transitions of ``obs_dim`` observations and ``act_dim`` actions."""

    def __init__(self, capacity: int, obs_dim: int, act_dim: int) -> None:
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_dim), np.float32)
        self.action = np.zeros((capacity, act_dim), np.float32)
        self.reward = np.zeros(capacity, np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), np.float32)
        self.done = np.zeros(capacity, np.float32)
        self.size = 0
        self.pos = 0

    def add(
        self, obs: np.ndarray, action: np.ndarray, reward: float, next_obs: np.ndarray, done: bool
    ) -> None:
        p = self.pos
        self.obs[p], self.action[p], self.reward[p] = obs, action, reward
        self.next_obs[p], self.done[p] = next_obs, float(done)
        self.pos = (p + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample_into(self, rng: np.random.Generator, batch: Minibatch, lane: int) -> None:
        """Draw ``len(batch.reward[lane])`` transitions uniformly into lane ``lane`` of
        ``batch``."""
        idx = rng.integers(0, max(self.size, 1), size=batch.reward.shape[1])
        batch.obs[lane] = self.obs[idx]
        batch.action[lane] = self.action[idx]
        batch.reward[lane] = self.reward[idx]
        batch.next_obs[lane] = self.next_obs[idx]
        batch.done[lane] = self.done[idx]
