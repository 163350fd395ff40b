"""The compiled program: one DDPG step of ``lanes`` members at once (``jax.vmap``), jitted.

A batch of K members runs as ``ceil(K / lanes)`` groups of exactly ``lanes`` lanes, the unused
lanes filled with a copy of a real member that never trains. The compiled program is therefore
the same whatever K is, and a member's numbers depend on its own inputs only: XLA's CPU code
rounds differently for different array shapes (fusion and vectorisation decisions), but with
the shapes fixed a lane's result does not depend on which lane it is or what the other lanes
hold (``tests/batched/test_reproducible.py``). That is what makes an attempt's curve the same
alone and inside any batch, for a given ``lanes``.
"""

from __future__ import annotations

import functools
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .ddpg import Hyper, Member, Minibatch, actor_forward, init_member, member_step

__all__ = ["Program", "stack", "unstack"]


class Program:
    """The jitted step and action functions of ``lanes`` members with ``hyper``."""

    @staticmethod
    @functools.cache
    def of(hyper: Hyper, lanes: int) -> Program:
        """The program of ``hyper`` and ``lanes``, compiled once per process."""
        return Program(hyper, lanes)

    def __init__(self, hyper: Hyper, lanes: int) -> None:
        self.hyper, self.lanes = hyper, lanes
        step = functools.partial(member_step, hyper=hyper)
        self._step = jax.jit(jax.vmap(step), donate_argnums=0)
        self._act = jax.jit(jax.vmap(actor_forward))
        self._init = jax.jit(
            jax.vmap(functools.partial(init_member, hyper=hyper), in_axes=(0, None, None)),
            static_argnums=(1, 2),
        )

    def init(self, seed: int, obs_dim: int, act_dim: int) -> Member:
        """A new member's state (host arrays) from ``seed``: computed in a full group of lanes
        so that its numbers are the program's whatever the batch."""
        keys = jnp.stack([jax.random.PRNGKey(seed)] * self.lanes)
        return unstack(self._init(keys, obs_dim, act_dim), 0)

    def step(
        self, state: Member, batch: Minibatch, next_input: np.ndarray, train: np.ndarray
    ) -> tuple[Member, np.ndarray]:
        """One gradient step of every lane whose ``train`` is set; the next actions."""
        new, actions = self._step(state, batch, next_input, train)
        return new, np.asarray(actions)

    def act(self, state: Member, obs: np.ndarray) -> np.ndarray:
        return np.asarray(self._act(state.actor, obs))


def stack(members: list[Member]) -> Member:
    """Members' host states as one group of device arrays (leading axis: the lane)."""
    return jax.tree.map(lambda *xs: jnp.asarray(np.stack(xs)), *members)


def unstack(state: Any, lane: int) -> Any:
    """Lane ``lane`` of a group (or of part of one, e.g. its actor) as host arrays."""
    return jax.tree.map(lambda x: np.array(x[lane]), state)
