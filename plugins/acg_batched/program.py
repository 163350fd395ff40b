"""The compiled program: one DDPG, TD3 or SAC step of ``lanes`` members at once
(``jax.vmap``), jitted.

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
from .sac import init_sac_member, sac_advance, sac_first_action, sac_step, sampling_key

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
        self.sac = hyper.algorithm == "sac"
        if self.sac:
            step: Any = functools.partial(sac_step, hyper=hyper)
            first: Any = sac_first_action
            init: Any = functools.partial(init_sac_member, hyper=hyper)
            axes: tuple[Any, ...] = (0, None, None, 0)
        else:
            step = functools.partial(member_step, hyper=hyper)
            first = _deterministic
            init = functools.partial(init_member, hyper=hyper)
            axes = (0, None, None)
        self._step = jax.jit(jax.vmap(step), donate_argnums=0)
        self._act = jax.jit(jax.vmap(first))
        self._advance = jax.jit(jax.vmap(sac_advance), donate_argnums=0) if self.sac else None
        self._init = jax.jit(jax.vmap(init, in_axes=axes), static_argnums=(1, 2))

    def init(self, seed: int, obs_dim: int, act_dim: int) -> Any:
        """A new member's state (host arrays) from ``seed``: computed in a full group of lanes
        so that its numbers are the program's whatever the batch."""
        keys = jnp.stack([jax.random.PRNGKey(seed)] * self.lanes)
        if not self.sac:
            return unstack(self._init(keys, obs_dim, act_dim), 0)
        sampling = jnp.stack([sampling_key(seed)] * self.lanes)
        return unstack(self._init(keys, obs_dim, act_dim, sampling), 0)

    def reseed(self, state: Any, seed: int) -> Any:
        """A prior's state for an attempt with ``seed``: SAC's sampling key is the attempt's,
        not the prior's (every random source seeded from the attempt)."""
        if not self.sac:
            return state
        return state._replace(key=np.asarray(sampling_key(seed)))

    def step(
        self, state: Any, batch: Minibatch, next_input: np.ndarray, train: np.ndarray
    ) -> tuple[Any, np.ndarray]:
        """One gradient step of every lane whose ``train`` is set; the next actions."""
        new, actions = self._step(state, batch, next_input, train)
        return new, np.asarray(actions)

    def advance(self, state: Any, next_input: np.ndarray) -> tuple[Any, np.ndarray]:
        """An environment step with no gradient step (between two of ``train_freq``): the
        next actions, as :meth:`step` gives them with no lane trained (SAC: a sample, its key
        advanced as there; DDPG, TD3: the actor's, the state unchanged)."""
        if self._advance is None:
            return state, np.asarray(self._act(state, next_input))
        new, actions = self._advance(state, next_input)
        return new, np.asarray(actions)

    def act(self, state: Any, obs: np.ndarray) -> np.ndarray:
        """The lanes' first actions: the actor's (DDPG, TD3), a sample (SAC)."""
        return np.asarray(self._act(state, obs))


def _deterministic(m: Member, obs: jax.Array) -> jax.Array:
    return actor_forward(m.actor, obs)


def stack(members: list[Member]) -> Member:
    """Members' host states as one group of device arrays (leading axis: the lane)."""
    return jax.tree.map(lambda *xs: jnp.asarray(np.stack(xs)), *members)


def unstack(state: Any, lane: int) -> Any:
    """Lane ``lane`` of a group (or of part of one, e.g. its actor) as host arrays."""
    return jax.tree.map(lambda x: np.array(x[lane]), state)
