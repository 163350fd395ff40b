"""Evaluation and the attempt's rules inside SB3's training loop.

:class:`AttemptCallback` is the one place where the solve and budget semantics live:

* every ``eval_every`` training timesteps (and once at the budget) the current policy runs
  ``eval_episodes`` deterministic episodes on a separate evaluation environment; the mean
  return is a point of the learning curve. Timesteps are counted as SB3 counts them: a step of
  ``n_envs`` environments is ``n_envs`` timesteps, so the evaluation falls at the first step
  whose count reaches or passes each multiple of ``eval_every`` (with ``n_envs = 1``: at every
  multiple); progress reports and cancel checks follow ``report_every`` the same way;
* the attempt is solved when that mean reaches the threshold; training stops at once and the
  attempt's timesteps are the training timesteps at that evaluation;
* training never goes past the budget (SB3 collects whole ``train_freq`` rollouts and would
  otherwise overshoot by up to ``train_freq - 1`` steps). With ``n_envs`` environments the
  last step is the last one that keeps the count within the budget: an attempt takes
  ``budget // n_envs * n_envs`` timesteps, up to ``n_envs - 1`` fewer than the budget, and
  reports that count (its final evaluation is at that step);
* on transfer, gradient updates are held back for ``transfer_learning_starts`` timesteps while
  the prior's own policy (plus noise) fills the replay buffer -- never random actions;
* with ``checkpoint_every = k > 0`` (``AttemptSpec.checkpoint_every``), the policy is saved as a
  checkpoint at the first step whose count reaches or passes each multiple of ``k`` (the same
  rule as evaluations), before that step's evaluation: the model saved is the model evaluated.

SB3 calls ``_on_step`` right after each environment step, once ``num_timesteps`` counts it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["AttemptCallback", "DeterministicPolicy", "evaluate", "make_callback"]


def _normaliser(model: Any) -> Any:
    """``model``'s VecNormalize (``normalize``), or ``None``: its statistics are read, never
    updated, by ``normalize_obs``."""
    get = getattr(model, "get_vec_normalize_env", None)
    return get() if get is not None else None


def evaluate(model: Any, env: Any, episodes: int) -> tuple[float, int]:
    """Mean return of ``episodes`` deterministic episodes of ``model`` on ``env``, and the
    environment steps they took. ``env`` is a plain ``gymnasium.Env`` already seeded.

    With ``normalize``, the policy sees each observation normalised by the model's current
    VecNormalize statistics, which this does not update; the returns are the environment's
    own rewards."""
    returns, steps = [], 0
    norm = _normaliser(model)
    for _ in range(episodes):
        obs, _ = env.reset()
        done, total = False, 0.0
        while not done:
            seen = obs if norm is None else norm.normalize_obs(obs)
            action, _ = model.predict(seen, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            steps += 1
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns)), steps


class DeterministicPolicy:
    """A loaded model as an :class:`~acg_core.interfaces.Policy`: the action evaluations
    take (``predict(..., deterministic=True)``, on the observation normalised by the model's
    frozen VecNormalize statistics with ``normalize``)."""

    def __init__(self, model: Any) -> None:
        self.model = model
        self.normaliser = _normaliser(model)

    def act(self, observation: Any) -> Any:
        if self.normaliser is not None:
            observation = self.normaliser.normalize_obs(observation)
        action, _ = self.model.predict(observation, deterministic=True)
        return action


def make_callback(**kwargs: Any) -> Any:
    """Build an :class:`AttemptCallback` (a subclass of SB3's ``BaseCallback``, created here so
    that importing this module does not import SB3)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class _Callback(AttemptCallback, BaseCallback):
        def __init__(self) -> None:
            BaseCallback.__init__(self)
            AttemptCallback.__init__(self, **kwargs)

    return _Callback()


class AttemptCallback:
    """Evaluates, reports, enforces the budget and stops on solve or cancel.

    :param eval_env: the evaluation environment (seeded by the caller).
    :param budget: the most training timesteps.
    :param threshold: mean evaluation return that counts as solved.
    :param eval_every: training timesteps between evaluations.
    :param eval_episodes: episodes per evaluation.
    :param context: the engine's :class:`~acg_core.interfaces.AttemptContext`.
    :param report_every: timesteps between progress reports and cancel checks.
    :param hold_updates: timesteps during which gradient updates are held back (transfer).
    :param n_envs: the timesteps of one step of the training environment (``n_envs``).
    :param evaluator: ``() -> (mean return, environment steps)`` replacing
        ``evaluate(model, eval_env, eval_episodes)`` (a learner that evaluates elsewhere, e.g.
        on the JAX device); the rule around it is unchanged.
    :param checkpoint_every: training timesteps between checkpoints (``0``: none).
    :param checkpoint: ``timesteps -> path``: save the current policy as the checkpoint at
        ``timesteps`` and return the file's path; each is kept in :attr:`checkpoints`.
    """

    model: Any

    def __init__(
        self,
        *,
        eval_env: Any,
        budget: int,
        threshold: float,
        eval_every: int,
        eval_episodes: int,
        context: Any,
        report_every: int = 100,
        hold_updates: int = 0,
        evaluator: Callable[[], tuple[float, int]] | None = None,
        n_envs: int = 1,
        checkpoint_every: int = 0,
        checkpoint: Callable[[int], str] | None = None,
    ) -> None:
        self.eval_env = eval_env
        self.budget = budget
        self.threshold = threshold
        self.eval_every = eval_every
        self.eval_episodes = eval_episodes
        self.context = context
        self.report_every = report_every
        self.hold_updates = hold_updates
        self.evaluator = evaluator
        self.n_envs = n_envs
        self.checkpoint_every = checkpoint_every if checkpoint is not None else 0
        self.checkpoint = checkpoint
        #: ``(timesteps, path)`` of every checkpoint saved, in order
        self.checkpoints: list[tuple[int, str]] = []
        self.curve: list[tuple[int, float]] = []
        self.eval_timesteps = 0
        self.solved_at: int | None = None
        self.cancelled = False
        self.timesteps = 0
        self._gradient_steps: int | None = None

    # -- SB3 hooks -------------------------------------------------------------------------
    def _on_training_start(self) -> None:
        if self.hold_updates > 0:
            self._gradient_steps = self.model.gradient_steps
            self.model.gradient_steps = 0  # SB3 skips train() when this is 0

    def _on_step(self) -> bool:
        t = self.model.num_timesteps
        self.timesteps = t
        if self._gradient_steps is not None and t >= self.hold_updates:
            self.model.gradient_steps, self._gradient_steps = self._gradient_steps, None
        last = t + self.n_envs > self.budget  # the next step would pass the budget
        if self.checkpoint is not None and self.checkpoint_every:
            self._checkpoint(t, self.checkpoint)
        if self._crossed(t, self.eval_every) or last:
            if self.evaluator is not None:
                mean, steps = self.evaluator()
            else:
                mean, steps = evaluate(self.model, self.eval_env, self.eval_episodes)
            self.eval_timesteps += steps
            self.curve.append((t, mean))
            self.context.report(t, mean)
            if mean >= self.threshold:
                self.solved_at = t
                return False
        elif self._crossed(t, self.report_every):
            self.context.report(t)
        if self._crossed(t, self.report_every) and self.context.cancelled():
            self.cancelled = True
            return False
        return not last

    def _checkpoint(self, t: int, save: Callable[[int], str]) -> None:
        """Save a checkpoint when this step's count ``t`` reached or passed a multiple of
        ``checkpoint_every`` (never at 0: ``t >= n_envs``)."""
        if self._crossed(t, self.checkpoint_every):
            self.checkpoints.append((t, save(t)))

    def _crossed(self, t: int, every: int) -> bool:
        """This step's count ``t`` reached or passed a multiple of ``every`` (``t % every == 0``
        with one environment)."""
        return t // every > (t - self.n_envs) // every

    def _on_training_end(self) -> None:
        if self._gradient_steps is not None:
            self.model.gradient_steps, self._gradient_steps = self._gradient_steps, None

    # -- result ----------------------------------------------------------------------------
    @property
    def solved(self) -> bool:
        return self.solved_at is not None
