"""The building blocks both per-member programs use (:mod:`acg_batched.ddpg` for DDPG and TD3,
:mod:`acg_batched.sac`): a network's parameters and their initialisation (torch's default
``Linear``), Adam with torch's defaults, and Polyak-averaged targets. Pure JAX functions on one
member's arrays; apart from either algorithm so that neither reaches into the other.
"""

from __future__ import annotations

from typing import Generic, NamedTuple, TypeVar

import jax
import jax.numpy as jnp

__all__ = [
    "Adam",
    "Params",
    "adam_init",
    "adam_step",
    "init_network",
    "linear",
    "polyak",
]

#: one network's parameters: a (weights, bias) pair per layer
Params = list[tuple[jax.Array, jax.Array]]
#: the parameters one Adam state is over: a network's ``Params`` or any pytree of them
P = TypeVar("P")


class Adam(NamedTuple, Generic[P]):
    """Adam's state over the parameters ``P`` (torch's ``Adam`` defaults): one network's, or
    several networks' under one optimiser (SB3's SAC actor and heads, its twin critics)."""

    m: P
    v: P
    steps: jax.Array  # not ``count``: that is tuple.count


_BETA1, _BETA2, _EPS = 0.9, 0.999, 1e-8


def linear(key: jax.Array, fan_in: int, fan_out: int) -> tuple[jax.Array, jax.Array]:
    """One layer's (weights, bias) from ``key``, as torch.nn.Linear initialises them: weight
    and bias uniform in ±1/sqrt(fan_in); weights ``(fan_in, fan_out)``."""
    bound = 1.0 / float(fan_in) ** 0.5
    kw, kb = jax.random.split(key)
    w = jax.random.uniform(kw, (fan_in, fan_out), jnp.float32, -bound, bound)
    b = jax.random.uniform(kb, (fan_out,), jnp.float32, -bound, bound)
    return w, b


def init_network(key: jax.Array, sizes: tuple[int, ...]) -> Params:
    """A network of the layer ``sizes`` (input first), each layer by :func:`linear`."""
    keys = jax.random.split(key, len(sizes) - 1)
    return [linear(k, a, b) for k, a, b in zip(keys, sizes[:-1], sizes[1:], strict=True)]


def adam_init(params: P) -> Adam[P]:
    """A fresh Adam state over ``params``: zero moments, no steps."""
    zeros = jax.tree.map(jnp.zeros_like, params)
    return Adam(zeros, jax.tree.map(jnp.zeros_like, params), jnp.zeros((), jnp.int32))


def adam_step(params: P, grads: P, opt: Adam[P], lr: float) -> tuple[P, Adam[P]]:
    """One Adam step of ``params`` along ``grads`` (torch's defaults, bias-corrected)."""
    count = opt.steps + 1
    m = jax.tree.map(lambda m, g: _BETA1 * m + (1 - _BETA1) * g, opt.m, grads)
    v = jax.tree.map(lambda v, g: _BETA2 * v + (1 - _BETA2) * g * g, opt.v, grads)
    c1 = 1 - _BETA1 ** count.astype(jnp.float32)
    c2 = 1 - _BETA2 ** count.astype(jnp.float32)
    new = jax.tree.map(lambda p, m, v: p - lr * (m / c1) / (jnp.sqrt(v / c2) + _EPS), params, m, v)
    return new, Adam(m, v, count)


def polyak(target: Params, source: Params, tau: float) -> Params:
    """The target network moved a share ``tau`` towards ``source`` (Polyak averaging)."""
    return jax.tree.map(lambda t, s: (1 - tau) * t + tau * s, target, source)
