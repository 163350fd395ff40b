"""``batched-ddpg``, ``batched-td3``, ``batched-sac``: the SB3 learners' attempts, trained many
at once in JAX.

Environments that offer a functional form (the ``mjx`` simulator's) are stepped inside the
compiled program (:mod:`acg_batched.ondevice`, option ``on_device``); others in a Python loop
(:mod:`acg_batched.training`).

A learner instance holds only its validated options (it pickles to a worker cheaply); JAX is
imported inside :meth:`BatchedDDPGLearner.learn_batch`. ``learn`` is a batch of one, so an
attempt gives the same outcome whichever way an executor runs it.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator, Sequence
from typing import Any

from acg_core.interfaces import (
    AttemptContext,
    AttemptOutcome,
    AttemptSpec,
    EnvFactory,
    Evaluation,
    Learner,
    Policy,
)

from .options import check_spaces, validate_options

__all__ = ["BatchedDDPGLearner", "BatchedSACLearner", "BatchedTD3Learner", "limit_threads"]


def limit_threads(threads: int) -> None:
    """Limit BLAS and, before JAX is first imported, XLA to ``threads`` threads. The platform
    is left to JAX: a CUDA install trains on the GPU with no change."""
    n = str(threads)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = n
    flags = os.environ.get("XLA_FLAGS", "")
    if "intra_op_parallelism_threads" not in flags:
        extra = "--xla_cpu_multi_thread_eigen=false" if threads == 1 else ""
        os.environ["XLA_FLAGS"] = f"{flags} {extra} intra_op_parallelism_threads={n}".strip()


class BatchedDDPGLearner(Learner):
    """DDPG with the SB3 learner's defaults and rules, vectorised over the attempts of a batch.

    :param options: the ``[learner]`` table without ``name``; see ``docs/learners.md``,
        "Batched DDPG" for every key and its default. Invalid keys raise
        :class:`~acg_core.errors.OptionError` here, in the main process.
    """

    #: the algorithm of the compiled program: ``ddpg``, ``td3`` or ``sac``
    algorithm = "ddpg"
    #: evaluates on ``spec.eval_env`` when given (curriculum methods, docs/curricula.md)
    separate_evaluation = True

    def __init__(self, **options: Any) -> None:
        self.given = dict(options)
        self.options = validate_options(options, self.algorithm)
        self.batch_size = int(self.options["batch_attempts"])

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in self.given.items())})"

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, BatchedDDPGLearner)
            and type(other) is type(self)
            and other.options == self.options
        )

    def __hash__(self) -> int:
        return hash((type(self), repr(sorted(self.options.items()))))

    def check_spaces(self, observation_space: Any, action_space: Any, task: str) -> None:
        """Refuse, before any training (``acg config check``, plan start), a task whose
        observation is not a flat float vector or whose actions are not a ``Box``."""
        check_spaces(f"batched-{self.algorithm}", observation_space, action_space, task)

    def learn(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        """One attempt: a batch of one (the same numbers as inside any batch)."""
        for _, outcome in self.learn_batch([spec], [make_env], [context]):
            return outcome
        raise RuntimeError("learn_batch() gave no outcome")  # pragma: no cover

    def learn_batch(
        self,
        specs: Sequence[AttemptSpec],
        make_envs: Sequence[EnvFactory],
        contexts: Sequence[AttemptContext],
    ) -> Iterator[tuple[int, AttemptOutcome]]:
        """Train the attempts together; yield each as it finishes (``acg_batched.training``)."""
        limit_threads(int(self.options["threads"]))
        from .ondevice import on_device, train_on_device
        from .training import train_batch

        forms = on_device(self.options, make_envs)
        if forms is not None:
            yield from train_on_device(self.options, specs, forms, contexts)
            return
        yield from train_batch(self.options, specs, make_envs, contexts)

    def evaluate(self, spec: AttemptSpec, make_env: EnvFactory) -> Evaluation:
        """The prior's return on ``spec.task`` before training: the attempt's t = 0
        evaluation (same seed, same episodes). Nothing is trained or saved."""
        limit_threads(int(self.options["threads"]))
        from .ondevice import first_evaluation_on_device, on_device
        from .training import first_evaluation

        start = time.perf_counter()
        forms = on_device(self.options, [make_env])
        if forms is not None:
            mean, steps = first_evaluation_on_device(self.options, spec, forms[0])
        else:
            mean, steps = first_evaluation(self.options, spec, make_env)
        return Evaluation(
            mean_return=mean,
            eval_timesteps=steps,
            episodes=int(self.options["eval_episodes"]),
            info={"wall_seconds": round(time.perf_counter() - start, 3)},
        )

    def policy(self, spec: AttemptSpec, make_env: EnvFactory) -> Policy:
        """``spec.prior_policy`` loaded as a transfer loads it, acting as evaluations do:
        the deterministic action (SAC: the squashed mean)."""
        limit_threads(int(self.options["threads"]))
        from .training import load_policy

        return load_policy(self.options, spec, make_env)


class BatchedTD3Learner(BatchedDDPGLearner):
    """TD3 in the same program: twin critics (the lower one's target), the actor and the
    targets updated every ``policy_delay``-th gradient step, target policy smoothing; SB3's
    TD3 defaults (``policy_delay`` 2, ``target_policy_noise`` 0.2, ``target_noise_clip`` 0.5)
    over the ``td3`` learner's. Options: ``docs/learners.md``, "Batched DDPG"."""

    algorithm = "td3"


class BatchedSACLearner(BatchedDDPGLearner):
    """SAC in the same program: a squashed Gaussian actor with a state-dependent log std, twin
    critics, the entropy coefficient learned towards ``target_entropy`` (SB3's ``"auto"``) or
    fixed; SB3's SAC numerics over the ``sac`` learner's defaults (no action noise: it explores
    by sampling, with a JAX key per member from the attempt's seed). Evaluations act with the
    squashed mean. Options: ``docs/learners.md``, "Batched DDPG"."""

    algorithm = "sac"
