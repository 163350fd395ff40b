"""DDPG for one member, as pure JAX functions: networks, Adam, replay buffer, one training step.

Everything here works on **one** member's arrays; :mod:`acg_batched.members` maps it over the K
members of a batch. Keeping the per-member program the unit is what makes a member's result
independent of the batch it runs in (``docs/learners.md``, "Batched DDPG").

The numerics follow Stable-Baselines3's DDPG (TD3 with one critic, ``policy_delay = 1`` and no
target smoothing): torch's default ``Linear`` initialisation, ReLU hidden layers, a ``tanh``
actor, the critic on ``concat(obs, action)``, Adam with torch's defaults, the critic updated
before the actor, Polyak-averaged targets after both. Actions are kept in ``[-1, 1]`` (SB3's
"scaled" actions); the learner maps them to the action space's bounds.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from .nets import Adam, Params, adam_init, adam_step, init_network, polyak

__all__ = [
    "Adam",
    "Hyper",
    "Member",
    "Minibatch",
    "actor_forward",
    "critic_forward",
    "init_member",
    "init_network",
    "member_step",
]


class Hyper(NamedTuple):
    """The training constants (static: part of the compiled program)."""

    learning_rate: float
    batch_size: int
    tau: float
    gamma: float
    actor_arch: tuple[int, ...]
    critic_arch: tuple[int, ...]
    # TD3 (SB3's names): twin critics, delayed actor and target updates, target smoothing
    n_critics: int = 1
    policy_delay: int = 1
    target_policy_noise: float = 0.0
    target_noise_clip: float = 0.5
    # SAC (acg_batched.sac): the program's algorithm, and the entropy coefficient -- learned
    # (``ent_coef_auto``) from ``ent_coef_init`` towards ``target_entropy`` (None: -act_dim),
    # or fixed at ``ent_coef_init``
    algorithm: str = "ddpg"
    ent_coef_auto: bool = True
    ent_coef_init: float = 1.0
    target_entropy: float | None = None


class Member(NamedTuple):
    """All of one member's training state."""

    actor: Params
    critic: Params
    actor_target: Params
    critic_target: Params
    actor_opt: Adam[Params]
    critic_opt: Adam[Params]
    # TD3's second critic (``None`` for DDPG: no arrays, so DDPG's files are unchanged)
    critic2: Params | None = None
    critic2_target: Params | None = None
    critic2_opt: Adam[Params] | None = None


class Minibatch(NamedTuple):
    """Transitions sampled from one member's replay buffer (``done``: terminated, not
    truncated; SB3's ``handle_timeout_termination``): host numpy buffers filled by the replay,
    device arrays inside the compiled step."""

    obs: Any
    action: Any
    reward: Any
    next_obs: Any
    done: Any
    #: TD3's target smoothing noise, drawn on the host by the member's generator (else None)
    noise: Any = None


def _mlp(params: Params, x: jax.Array) -> jax.Array:
    for w, b in params[:-1]:
        x = jax.nn.relu(x @ w + b)
    w, b = params[-1]
    return x @ w + b


def actor_forward(params: Params, obs: jax.Array) -> jax.Array:
    """The deterministic action in ``[-1, 1]``."""
    return jnp.tanh(_mlp(params, obs))


def critic_forward(params: Params, obs: jax.Array, action: jax.Array) -> jax.Array:
    return _mlp(params, jnp.concatenate([obs, action], axis=-1))[..., 0]


def init_member(key: jax.Array, obs_dim: int, act_dim: int, hyper: Hyper) -> Member:
    """A member from scratch: networks from ``key``, targets equal to them."""
    k_actor, k_critic = jax.random.split(key)
    actor = init_network(k_actor, (obs_dim, *hyper.actor_arch, act_dim))
    critic = init_network(k_critic, (obs_dim + act_dim, *hyper.critic_arch, 1))
    member = Member(actor, critic, actor, critic, adam_init(actor), adam_init(critic))
    if hyper.n_critics == 1:
        return member
    critic2 = init_network(jax.random.fold_in(key, 2), (obs_dim + act_dim, *hyper.critic_arch, 1))
    return member._replace(critic2=critic2, critic2_target=critic2, critic2_opt=adam_init(critic2))


def _target(m: Member, batch: Minibatch, hyper: Hyper) -> jax.Array:
    """The critics' regression target (TD3: smoothed target action, the lower twin)."""
    next_obs = batch.next_obs
    next_action = actor_forward(m.actor_target, next_obs)
    if hyper.target_policy_noise > 0:
        clip = hyper.target_noise_clip
        next_action = jnp.clip(next_action + jnp.clip(batch.noise, -clip, clip), -1.0, 1.0)
    next_q = critic_forward(m.critic_target, next_obs, next_action)
    if m.critic2_target is not None:
        next_q = jnp.minimum(next_q, critic_forward(m.critic2_target, next_obs, next_action))
    return jax.lax.stop_gradient(batch.reward + (1.0 - batch.done) * hyper.gamma * next_q)


def _critic_step(
    params: Params, opt: Adam, batch: Minibatch, target: jax.Array, lr: float
) -> tuple[Params, Adam]:
    def loss(p: Params) -> jax.Array:
        return jnp.mean((critic_forward(p, batch.obs, batch.action) - target) ** 2)

    return adam_step(params, jax.grad(loss)(params), opt, lr)


def _update(m: Member, batch: Minibatch, hyper: Hyper) -> Member:
    """One gradient step of SB3's DDPG (or TD3) on ``batch``."""
    obs = batch.obs
    target = _target(m, batch, hyper)
    critic, critic_opt = _critic_step(m.critic, m.critic_opt, batch, target, hyper.learning_rate)
    if m.critic2 is not None and m.critic2_opt is not None:
        critic2, critic2_opt = _critic_step(
            m.critic2, m.critic2_opt, batch, target, hyper.learning_rate
        )
        m = m._replace(critic2=critic2, critic2_opt=critic2_opt)

    def actor_loss(params: Params) -> jax.Array:
        return -jnp.mean(critic_forward(critic, obs, actor_forward(params, obs)))

    actor, actor_opt = adam_step(
        m.actor, jax.grad(actor_loss)(m.actor), m.actor_opt, hyper.learning_rate
    )
    new = m._replace(
        actor=actor,
        critic=critic,
        actor_target=polyak(m.actor_target, actor, hyper.tau),
        critic_target=polyak(m.critic_target, critic, hyper.tau),
        actor_opt=actor_opt,
        critic_opt=critic_opt,
    )
    if m.critic2 is not None and m.critic2_target is not None:
        new = new._replace(critic2_target=polyak(m.critic2_target, m.critic2, hyper.tau))
    if hyper.policy_delay == 1:
        return new
    # TD3: the actor and every target move only every policy_delay-th gradient step (SB3 counts
    # its updates from 1); the critics always
    delayed = (critic_opt.steps % hyper.policy_delay) == 0
    kept = new._replace(
        actor=m.actor,
        actor_opt=m.actor_opt,
        actor_target=m.actor_target,
        critic_target=m.critic_target,
        critic2_target=m.critic2_target,
    )
    return jax.tree.map(lambda x, y: jnp.where(delayed, x, y), new, kept)


def member_step(
    m: Member, batch: Minibatch, next_input: jax.Array, train: jax.Array, hyper: Hyper
) -> tuple[Member, jax.Array]:
    """One gradient step on ``batch`` when ``train`` (else ``m`` unchanged), and the actor's
    action on ``next_input`` (the observation the next action is chosen on)."""
    trained = _update(m, batch, hyper)
    new = jax.tree.map(lambda x, y: jnp.where(train, x, y), trained, m)
    return new, actor_forward(new.actor, next_input)
