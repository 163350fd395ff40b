"""SAC for one member, as pure JAX functions: the squashed Gaussian actor, the twin critics, the
entropy coefficient and one training step.

Like :mod:`acg_batched.ddpg`, everything works on **one** member's arrays and
:mod:`acg_batched.program` maps it over the lanes. The numerics follow Stable-Baselines3's SAC
(``sac/sac.py``, ``sac/policies.py``): the actor's ReLU trunk (``latent_pi``) feeds a mean
(``mu``) and a state-dependent ``log_std`` head, ``log_std`` clamped to ``[-20, 2]``; actions
``tanh(mean + std * eps)`` with SB3's log-probability (Gaussian, minus
``sum(log(1 - a**2 + 1e-6))``); two critics on ``concat(obs, action)`` with one Adam (as SB3's
``critic.optimizer``), their loss ``0.5 * (mse_1 + mse_2)`` against
``r + gamma * (1 - done) * (min(Q'_1, Q'_2) - alpha * log_prob')``; the entropy coefficient
``alpha = exp(log_alpha)``, learned towards ``target_entropy`` (``"auto"``: ``-act_dim``) by
its own Adam and updated first, or fixed; the actor's loss
``mean(alpha * log_prob - min(Q_1, Q_2))`` after the critics' step; Polyak-averaged critic
targets every gradient step (SB3 has no actor target). The deterministic action (evaluation)
is ``tanh(mean)``.

SB3 draws the actor's noise from torch's generator; here each member carries a JAX key,
derived from the attempt's seed and split at every step, so a member's draws are its own.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from .ddpg import Hyper, Minibatch, critic_forward
from .nets import Adam, adam_init, adam_step, init_network, linear, polyak

__all__ = [
    "SACMember",
    "init_sac_member",
    "sac_act",
    "sac_advance",
    "sac_first_action",
    "sac_step",
    "sampling_key",
]

Params = list[tuple[jax.Array, jax.Array]]

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0  # SB3's sac/policies.py
_SQUASH_EPS = 1e-6  # SB3's SquashedDiagGaussianDistribution
#: folded into the attempt's seed for the member's sampling key (apart from the init key)
_SAMPLING = 0x5AC


#: one layer's (weights, bias): the log-std head
Head = tuple[jax.Array, jax.Array]


class SACMember(NamedTuple):
    """All of one SAC member's training state."""

    actor: Params  # the trunk's layers and, last, the mean head ``mu``
    log_std: Head  # the log-std head, on the trunk's output
    critic: Params
    critic2: Params
    critic_target: Params
    critic2_target: Params
    actor_opt: Adam[tuple[Params, Head]]  # over (actor, log_std): SB3's actor.optimizer
    critic_opt: Adam[tuple[Params, Params]]  # over (critic, critic2): SB3's critic.optimizer
    log_ent_coef: jax.Array  # a scalar; fixed when the coefficient is
    ent_coef_opt: Adam[jax.Array]
    key: jax.Array  # the member's sampling key (raw uint32[2])


def sampling_key(seed: int) -> jax.Array:
    """The sampling key of an attempt with ``seed`` (from scratch or on transfer alike)."""
    return jax.random.fold_in(jax.random.PRNGKey(seed), _SAMPLING)


def init_sac_member(
    key: jax.Array, obs_dim: int, act_dim: int, sampling: jax.Array, hyper: Hyper
) -> SACMember:
    """A member from scratch: networks from ``key`` (torch's default ``Linear``
    initialisation), critic targets equal to the critics, ``log_alpha = log(ent_coef_init)``."""
    k_actor, k_std, k_critic, k_critic2 = jax.random.split(key, 4)
    trunk = (obs_dim, *hyper.actor_arch)
    mu = linear(jax.random.fold_in(k_actor, 1), trunk[-1], act_dim)
    actor = [*init_network(k_actor, trunk), mu]
    log_std = linear(k_std, trunk[-1], act_dim)
    sizes = (obs_dim + act_dim, *hyper.critic_arch, 1)
    critic, critic2 = init_network(k_critic, sizes), init_network(k_critic2, sizes)
    log_alpha = jnp.log(jnp.asarray(hyper.ent_coef_init, jnp.float32))
    return SACMember(
        actor=actor,
        log_std=log_std,
        critic=critic,
        critic2=critic2,
        critic_target=critic,
        critic2_target=critic2,
        actor_opt=adam_init((actor, log_std)),
        critic_opt=adam_init((critic, critic2)),
        log_ent_coef=log_alpha,
        ent_coef_opt=adam_init(log_alpha),
        key=sampling,
    )


def _distribution(
    actor: Params, log_std_head: tuple[jax.Array, jax.Array], obs: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """The Gaussian's mean and clamped log std before the squashing."""
    latent = obs
    for w, b in actor[:-1]:
        latent = jax.nn.relu(latent @ w + b)
    w, b = actor[-1]
    mean = latent @ w + b
    ws, bs = log_std_head
    return mean, jnp.clip(latent @ ws + bs, LOG_STD_MIN, LOG_STD_MAX)


def _sample(
    actor: Params, log_std_head: tuple[jax.Array, jax.Array], obs: jax.Array, key: jax.Array
) -> tuple[jax.Array, jax.Array]:
    """A squashed action (reparametrised) and its log-probability, as SB3 computes it."""
    mean, log_std = _distribution(actor, log_std_head, obs)
    std = jnp.exp(log_std)
    gaussian = mean + std * jax.random.normal(key, mean.shape, mean.dtype)
    log_prob = -((gaussian - mean) ** 2) / (2 * std**2) - log_std - 0.5 * jnp.log(2 * jnp.pi)
    action = jnp.tanh(gaussian)
    log_prob = jnp.sum(log_prob, axis=-1) - jnp.sum(jnp.log(1 - action**2 + _SQUASH_EPS), axis=-1)
    return action, log_prob


def sac_act(m: SACMember, obs: jax.Array, key: jax.Array) -> jax.Array:
    """A stochastic (training) action in ``[-1, 1]`` for ``obs``."""
    return _sample(m.actor, m.log_std, obs, key)[0]


def _target_entropy(hyper: Hyper, act_dim: int) -> float:
    return -float(act_dim) if hyper.target_entropy is None else hyper.target_entropy


def _update(
    m: SACMember, batch: Minibatch, k_pi: jax.Array, k_next: jax.Array, hyper: Hyper
) -> SACMember:
    """One gradient step of SB3's SAC on ``batch`` (``train``'s loop body)."""
    obs, lr = batch.obs, hyper.learning_rate
    actions_pi, log_prob = _sample(m.actor, m.log_std, obs, k_pi)
    log_alpha: Any = m.log_ent_coef
    ent_opt = m.ent_coef_opt
    alpha = jnp.exp(log_alpha)
    if hyper.ent_coef_auto:
        act_dim = actions_pi.shape[-1]
        # d/dlog_alpha of -mean(log_alpha * (log_prob + target_entropy)), log_prob detached
        grad = -jnp.mean(jax.lax.stop_gradient(log_prob) + _target_entropy(hyper, act_dim))
        log_alpha, ent_opt = adam_step(log_alpha, grad, ent_opt, lr)

    next_action, next_log_prob = _sample(m.actor, m.log_std, batch.next_obs, k_next)
    next_q = jnp.minimum(
        critic_forward(m.critic_target, batch.next_obs, next_action),
        critic_forward(m.critic2_target, batch.next_obs, next_action),
    )
    next_q = next_q - alpha * next_log_prob
    target = jax.lax.stop_gradient(batch.reward + (1.0 - batch.done) * hyper.gamma * next_q)

    def critic_loss(critics: tuple[Params, Params]) -> jax.Array:
        q1 = critic_forward(critics[0], obs, batch.action)
        q2 = critic_forward(critics[1], obs, batch.action)
        return 0.5 * (jnp.mean((q1 - target) ** 2) + jnp.mean((q2 - target) ** 2))

    critics = (m.critic, m.critic2)
    critic_grads = jax.grad(critic_loss)(critics)
    (critic, critic2), critic_opt = adam_step(critics, critic_grads, m.critic_opt, lr)

    def actor_loss(params: tuple[Params, Head]) -> jax.Array:
        actions, logp = _sample(params[0], params[1], obs, k_pi)
        q = jnp.minimum(critic_forward(critic, obs, actions), critic_forward(critic2, obs, actions))
        return jnp.mean(alpha * logp - q)

    policy = (m.actor, m.log_std)
    (actor, log_std), actor_opt = adam_step(policy, jax.grad(actor_loss)(policy), m.actor_opt, lr)
    return m._replace(
        actor=actor,
        log_std=log_std,
        critic=critic,
        critic2=critic2,
        critic_target=polyak(m.critic_target, critic, hyper.tau),
        critic2_target=polyak(m.critic2_target, critic2, hyper.tau),
        actor_opt=actor_opt,
        critic_opt=critic_opt,
        log_ent_coef=log_alpha,
        ent_coef_opt=ent_opt,
    )


def sac_step(
    m: SACMember, batch: Minibatch, next_input: jax.Array, train: jax.Array, hyper: Hyper
) -> tuple[SACMember, jax.Array]:
    """One gradient step on ``batch`` when ``train`` (else ``m`` unchanged but its key), and a
    sampled action on ``next_input``. The key advances every step, trained or not."""
    key, k_pi, k_next, k_act = jax.random.split(m.key, 4)
    trained = _update(m, batch, k_pi, k_next, hyper)
    new: Any = jax.tree.map(lambda x, y: jnp.where(train, x, y), trained, m)
    new = new._replace(key=key)
    return new, sac_act(new, next_input, k_act)


def sac_advance(m: SACMember, next_input: jax.Array) -> tuple[SACMember, jax.Array]:
    """:func:`sac_step` with no gradient step (an environment step between two gradient
    phases, ``train_freq`` > 1): the key advances as there, the action is sampled as there."""
    key, _, _, k_act = jax.random.split(m.key, 4)
    new = m._replace(key=key)
    return new, sac_act(new, next_input, k_act)


def sac_first_action(m: SACMember, obs: jax.Array) -> jax.Array:
    """The action before the first step (a transfer's first action), from a key apart from the
    steps' stream."""
    return sac_act(m, obs, jax.random.fold_in(m.key, 0))
