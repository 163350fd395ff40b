"""The algorithm table: one record per learner name, the one place that says which SB3/SBX
class a name is, which action spaces it takes, whether it keeps a replay buffer, and what its
transfer copies.

Everything else reads it: the options (which keys apply), the learner (how a model is built and
a prior loaded), the backends (the class, SBX's train states) and the config-time action-space
check (:func:`check_action_space`). Importing this module imports neither torch, JAX nor SB3.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from acg_core.errors import OptionError

__all__ = ["ALGORITHMS", "Algorithm", "algorithm", "check_action_space", "names_accepting"]


@dataclass(frozen=True)
class Algorithm:
    """One learner's algorithm.

    :param name: the ``[learner] name`` (``ppo``).
    :param class_name: the class in ``stable_baselines3`` and ``sbx`` (``PPO``).
    :param action_spaces: the ``gymnasium.spaces`` classes its policies act in.
    :param off_policy: keeps a replay buffer (``learning_starts``, ``carry_replay_buffer``,
        ``transfer_learning_starts``); on-policy algorithms collect rollouts instead.
    :param action_noise: takes SB3's ``action_noise`` (``noise_std``, ``noise_type``).
    :param critic_burn_in: has an actor and a critic that ``transfer_critic_burn_in`` can tell
        apart (DDPG, TD3, SAC).
    :param epsilon_greedy: explores with an epsilon schedule (DQN).
    :param sbx_states: the SBX policy's train states a transfer copies; ``None`` when SBX does
        not offer the algorithm (``backend = "jax"`` is refused).

    What a transfer copies on torch is every state dict SB3 saves (``docs/learners.md``).
    """

    name: str
    class_name: str
    action_spaces: tuple[str, ...]
    off_policy: bool = True
    action_noise: bool = False
    critic_burn_in: bool = False
    epsilon_greedy: bool = False
    sbx_states: tuple[str, ...] | None = None

    @property
    def on_policy(self) -> bool:
        return not self.off_policy

    def accepts(self, action_space: Any) -> bool:
        """Whether the algorithm's policies act in ``action_space`` (a ``gymnasium`` space)."""
        import gymnasium.spaces

        kinds = tuple(getattr(gymnasium.spaces, n) for n in self.action_spaces)
        return isinstance(action_space, kinds)


_BOX = ("Box",)
_ANY = ("Box", "Discrete", "MultiDiscrete", "MultiBinary")
_ACTOR_CRITIC = {"action_noise": True, "critic_burn_in": True}
_SBX_ACTOR_CRITIC = ("actor_state", "qf_state")

ALGORITHMS: dict[str, Algorithm] = {
    a.name: a
    for a in (
        Algorithm("ddpg", "DDPG", _BOX, **_ACTOR_CRITIC, sbx_states=_SBX_ACTOR_CRITIC),
        Algorithm("td3", "TD3", _BOX, **_ACTOR_CRITIC, sbx_states=_SBX_ACTOR_CRITIC),
        Algorithm("sac", "SAC", _BOX, **_ACTOR_CRITIC, sbx_states=_SBX_ACTOR_CRITIC),
        Algorithm("ppo", "PPO", _ANY, off_policy=False, sbx_states=("actor_state", "vf_state")),
        Algorithm("a2c", "A2C", _ANY, off_policy=False),  # SBX has no A2C
        Algorithm("dqn", "DQN", ("Discrete",), epsilon_greedy=True, sbx_states=("qf_state",)),
    )
}


def algorithm(name: str) -> Algorithm:
    """The record of ``name`` (``ddpg`` ... ``dqn``)."""
    return ALGORITHMS[name]


def names_accepting(action_space: Any) -> list[str]:
    """The learner names whose algorithm acts in ``action_space``."""
    return [a.name for a in ALGORITHMS.values() if a.accepts(action_space)]


def check_action_space(name: str, action_space: Any, where: str) -> None:
    """Refuse an action space the algorithm cannot act in.

    :param where: the task whose environment has ``action_space`` (its label).
    :raises OptionError: with key ``name``, naming the space, what the algorithm accepts and
        the learners that would accept the space.
    """
    record = algorithm(name)
    if record.accepts(action_space):
        _check_bounded(name, action_space, where)
        return
    others = names_accepting(action_space)
    raise OptionError(
        f"acts only in {' / '.join(record.action_spaces)} action spaces, but task {where}'s "
        f"action space is {action_space}",
        key="name",
        value=name,
        accepted=f"a learner for it: {', '.join(others)}" if others else "no SB3 learner does",
    )


def _check_bounded(name: str, action_space: Any, where: str) -> None:
    """Refuse a ``Box`` action space with an infinite bound (``gymnasium.wrappers.ClipAction``
    makes one): SB3 scales actions into the bounds and asserts they are finite, so the run
    would fail at its first attempt."""
    import numpy as np
    from gymnasium import spaces

    if isinstance(action_space, spaces.Box) and not (
        np.isfinite(action_space.low).all() and np.isfinite(action_space.high).all()
    ):
        raise OptionError(
            f"task {where}'s action space {action_space} has an infinite bound, which no SB3 "
            "algorithm acts in",
            key="name",
            value=name,
            accepted="a Box action space with finite low and high (leave out a wrapper that "
            "unbounds it, such as gymnasium.wrappers.ClipAction)",
        )
