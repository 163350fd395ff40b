"""Transfer-only training controls of the torch learners: critic burn-in and a learning-rate
factor (``transfer_critic_burn_in``, ``transfer_lr_factor``; docs/learners.md).

Both run in the worker and import Stable-Baselines3 lazily. Neither re-implements SB3's update:

* **critic burn-in** subclasses the algorithm and splits ``train()``: the first ``N`` gradient
  steps run SB3's own ``train()`` one step at a time with the actor's update switched off --
  for DDPG/TD3 by making the step miss its ``policy_delay`` turn (SB3 then updates neither the
  actor nor the targets, so the critic target's Polyak step is done here, exactly as SB3 does
  it in that turn); for SAC by holding the actor's and the entropy coefficient's optimiser
  steps (SAC updates its critic target on its own). Every later step is plain SB3.
* **the learning-rate factor** scales the model's learning rate before training; SB3 sets the
  optimisers' rates from it (``lr_schedule``) at every ``train()`` call, so it also overrides
  the rates stored in the prior's optimiser state.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["ScaledSchedule", "scale_learning_rate", "with_critic_burn_in"]

_CLASSES: dict[type, type] = {}


def with_critic_burn_in(cls: type) -> type:
    """A subclass of the SB3 algorithm ``cls`` whose first ``critic_burn_in`` gradient steps
    (an attribute, 0 by default) update only the critic and its target network."""
    if cls not in _CLASSES:
        _CLASSES[cls] = type(f"{cls.__name__}CriticBurnIn", (_CriticBurnIn, cls), {})
    return _CLASSES[cls]


def scale_learning_rate(model: Any, factor: float) -> None:
    """Multiply ``model``'s learning rate (a number, or a schedule such as ``"lin_<x>"``'s) by
    ``factor``: actor, critic and, for SAC, the entropy coefficient."""
    if factor == 1.0:
        return
    rate = model.learning_rate
    model.learning_rate = ScaledSchedule(rate, factor) if callable(rate) else float(rate) * factor
    model._setup_lr_schedule()


class ScaledSchedule:
    """A learning-rate schedule times a factor (a class, so that SB3 can save it)."""

    def __init__(self, schedule: Any, factor: float) -> None:
        self.schedule = schedule
        self.factor = factor

    def __call__(self, progress_remaining: float) -> float:
        return float(self.schedule(progress_remaining)) * self.factor

    def __repr__(self) -> str:
        return f"ScaledSchedule({self.schedule!r}, {self.factor})"


class _CriticBurnIn:
    """Mixin over an SB3 off-policy algorithm (listed first in the bases)."""

    #: gradient steps left during which only the critic is updated
    critic_burn_in: int = 0

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "critic_burn_in"]  # type: ignore[misc]

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        held = min(gradient_steps, self.critic_burn_in)
        for _ in range(held):
            self.critic_burn_in -= 1
            _critic_step(self, batch_size)
        if gradient_steps > held:
            super().train(gradient_steps - held, batch_size)  # type: ignore[misc]


def _critic_step(model: Any, batch_size: int) -> None:
    """One gradient step of SB3's ``train()`` that updates the critic and its target only."""
    train = super(_CriticBurnIn, model).train
    if hasattr(model, "policy_delay"):  # DDPG, TD3
        from stable_baselines3.common.utils import polyak_update

        with _missed_policy_turn(model):
            train(1, batch_size)
        polyak_update(model.critic.parameters(), model.critic_target.parameters(), model.tau)
        polyak_update(model.critic_batch_norm_stats, model.critic_batch_norm_stats_target, 1.0)
    else:  # SAC
        optimisers = [model.actor.optimizer, getattr(model, "ent_coef_optimizer", None)]
        with _held_steps([o for o in optimisers if o is not None]):
            train(1, batch_size)


@contextmanager
def _missed_policy_turn(model: Any) -> Iterator[None]:
    """TD3's ``train()`` updates the actor (and the targets) when ``_n_updates % policy_delay
    == 0``; the next step is ``_n_updates + 1``, which a delay of ``_n_updates + 2`` misses."""
    delay = model.policy_delay
    model.policy_delay = model._n_updates + 2
    try:
        yield
    finally:
        model.policy_delay = delay


@contextmanager
def _held_steps(optimisers: list[Any]) -> Iterator[None]:
    """Turn ``step()`` of each optimiser into a no-op (gradients are still computed and
    cleared; parameters and optimiser state stay as they are)."""
    for optimiser in optimisers:
        optimiser.step = _no_step
    try:
        yield
    finally:
        for optimiser in optimisers:
            del optimiser.step


def _no_step(*_args: Any, **_kwargs: Any) -> None:
    return None
