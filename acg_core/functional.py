"""The functional form of an environment: pure functions a learner can compile and batch.

A simulator's ``gymnasium.Env`` may offer, besides the usual stateful API, its dynamics as pure
(JAX) functions of explicit state: ``env.unwrapped.functional()`` returns a
:class:`FunctionalEnv` (or ``None`` when it has none). A learner that knows this form can step
many environments inside one compiled program (``acg_batched``'s on-device path); every other
learner ignores it and uses the gym API. The shape follows gymnasium's experimental ``FuncEnv``
(reset, transition and observation as functions of a state), reduced to what a learner needs.

* ``params`` is a frozen record (a JAX pytree) of everything that differs between tasks of a
  family. Environments whose :attr:`FunctionalEnv.signature` is equal share ``reset`` and
  ``step``, so their ``params`` stack along a leading axis and ``jax.vmap`` runs them together.
* ``reset(params, key) -> (state, obs)``: a new episode, its start-state noise drawn from the
  JAX ``key``.
* ``step(params, state, action) -> (state, obs, reward, terminated)``: one environment step;
  ``action`` lies in the gym env's action space.
* Truncation is the caller's, as gymnasium's ``TimeLimit`` is: an episode that has not
  terminated is truncated after :attr:`FunctionalEnv.episode_steps` steps.

This module imports no JAX: the core only names the protocol.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import Any, Protocol, runtime_checkable

__all__ = ["FunctionalEnv", "functional_form"]


@runtime_checkable
class FunctionalEnv(Protocol):
    """An environment's dynamics as pure functions (see the module docstring)."""

    #: the task's parameters, a JAX pytree
    params: Any
    #: length of the (flat) observation vector
    observation_size: int
    #: length of the (flat) action vector
    action_size: int
    #: steps after which an episode that has not terminated is truncated
    episode_steps: int

    @property
    def signature(self) -> Hashable:
        """Equal for environments whose ``reset``/``step`` are the same functions and whose
        ``params`` have the same structure (they stack and ``vmap`` together)."""
        ...

    def reset(self, params: Any, key: Any) -> tuple[Any, Any]:
        """``(state, observation)`` of a new episode, its noise drawn from ``key``."""
        ...

    def step(self, params: Any, state: Any, action: Any) -> tuple[Any, Any, Any, Any]:
        """``(state, observation, reward, terminated)`` after ``action``."""
        ...


def functional_form(env: Any) -> FunctionalEnv | None:
    """The functional form ``env`` (any gym env, wrappers included) offers, or ``None``."""
    offer = getattr(getattr(env, "unwrapped", env), "functional", None)
    if not callable(offer):
        return None
    form = offer()
    return form if isinstance(form, FunctionalEnv) else None
