"""The learners: DDPG (the default), TD3, SAC, PPO, A2C and DQN over Stable-Baselines3, or SBX
with ``backend = "jax"`` (all but A2C). What differs between them is read from one table,
:mod:`acg_sb3.algorithms`.

A learner instance holds only its validated options, so it pickles to a worker process
cheaply; torch, JAX and SB3 are imported inside :meth:`SB3Learner.learn`.

One attempt, from scratch or by transfer::

    train_env = make_training_env(make_env, options)   (n_envs, vec_env, normalize: vecenv)
    model = Algorithm(policy, train_env, seed=spec.seed, action_noise=..., **options)
                                                  (policy: configured, else from the space)
    if spec.prior_policy:                       # transfer
        check the prior's spaces against the task's   (ValueError naming both)
        copy all of its networks into the model       (actor, critic, targets, optimisers)
        learning_starts = 0                           (no random warm-up actions, ever)
        DQN: epsilon = exploration_final_eps          (no epsilon = 1 schedule either)
        its VecNormalize statistics                   (normalize; they keep updating)
        optionally load its replay buffer             (carry_replay_buffer = true)
        optionally: critic-only first gradient steps  (transfer_critic_burn_in, torch)
                    scaled learning rates             (transfer_lr_factor, torch)
    model.learn(budget, callback=AttemptCallback)    (evaluate, solve, budget, cancel)
    model.save(policy_path)                          (a zip that plain DDPG.load opens)
    VecNormalize statistics into the zip             (normalize: acg_vecnormalize.json)

With ``spec.checkpoint_every = k > 0`` (torch only: ``checkpoints``), the callback saves the
model as the final policy is saved (the zip, its VecNormalize statistics; not the replay buffer)
at the first step at or past each multiple of ``k``, to ``<policy_path>.ckpt-<timesteps>.zip``;
a checkpoint loads as a prior exactly like the final policy.

:meth:`SB3Learner.evaluate` (zero-shot screening) builds the same model from the same spec and
runs the same first evaluation (:meth:`SB3Learner._first_evaluation`, the one place for it), so
its return is the attempt's return at t = 0. It and :meth:`SB3Learner.policy` (``acg render``)
build one training environment whatever ``n_envs`` is (they never step it: the networks do not
depend on it) and use the prior's VecNormalize statistics frozen.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from acg_core.interfaces import (
    AttemptContext,
    AttemptOutcome,
    AttemptSpec,
    EnvFactory,
    Evaluation,
    Learner,
    Policy,
)

from .algorithms import check_action_space
from .options import validate_options
from .policies import check_policy
from .replay import REPLAY_SUFFIX
from .vecenv import check_normalize

if TYPE_CHECKING:
    from .zoo import ZooResolution

__all__ = [
    "REPLAY_SUFFIX",
    "A2CLearner",
    "DDPGLearner",
    "DQNLearner",
    "PPOLearner",
    "SACLearner",
    "SB3Learner",
    "TD3Learner",
    "eval_seed",
]


def eval_seed(seed: int) -> int:
    """The seed of an attempt's evaluation environment, a stream apart from the training
    environment's (which SB3 seeds with ``seed``). The evaluation environment is reset with it
    once; later evaluations continue its stream, so each evaluation sees fresh start states."""
    return seed + 1_000_003


class SB3Learner(Learner):
    """An SB3/SBX algorithm as an ``acg`` learner.

    :param options: the ``[learner]`` table without ``name``; see ``docs/learners.md`` for
        every key and its default. Unknown or invalid keys raise
        :class:`~acg_core.errors.OptionError` here, in the main process.
    """

    #: a name of :data:`acg_sb3.algorithms.ALGORITHMS`; set by the subclasses.
    algorithm: str = ""
    #: evaluates on ``spec.eval_env`` when given (curriculum methods, docs/curricula.md)
    separate_evaluation = True

    #: saves checkpoints (``spec.checkpoint_every``); the SBX backend does not (``__init__``)
    checkpoints = True

    def __init__(self, **options: Any) -> None:
        self.given = dict(options)
        self.options = validate_options(self.algorithm, options)
        if self.backend != "torch":
            self.checkpoints = False

    @classmethod
    def resolve_config(
        cls, options: Mapping[str, Any], parametriser: str, parametriser_options: Mapping[str, Any]
    ) -> ZooResolution | None:
        """``hyperparams = "zoo"``: RL Zoo's settings for the parametriser's env under the
        user's keys (:func:`acg_sb3.zoo.resolve_hyperparams`; called by the config loader,
        :mod:`acg_core.config.resolve`); ``None`` without ``hyperparams``."""
        from .zoo import resolve_hyperparams

        return resolve_hyperparams(cls.algorithm, options, parametriser, parametriser_options)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in self.given.items())})"

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, SB3Learner)
            and type(other) is type(self)
            and (other.options == self.options)
        )

    def __hash__(self) -> int:
        return hash((type(self), repr(sorted(self.options.items()))))

    @property
    def backend(self) -> str:
        return str(self.options["backend"])

    def check_spaces(self, observation_space: Any, action_space: Any, task: str) -> None:
        """Refuse, before any training, a task whose action space the algorithm cannot act in
        (DQN: Discrete only; DDPG, TD3, SAC: Box only; PPO, A2C: any of the four), or whose
        observation space the policy cannot take (the configured ``policy``, else the one
        chosen for the space: :mod:`acg_sb3.policies`)."""
        check_action_space(self.algorithm, action_space, task)
        check_policy(self.options, observation_space, task)
        check_normalize(self.options, observation_space, task)

    def check_libraries(self, *, transfers: bool) -> None:
        """Refuse ``backend = "jax"`` where SBX is missing, or where a command that
        ``transfers`` meets a stable-baselines3 that cannot open an SBX prior safely
        (:func:`acg_sb3.backends.check_jax`)."""
        if self.backend == "jax":
            from .backends import check_jax

            check_jax(transfers=transfers)

    # -- zero-shot screening -------------------------------------------------------------
    def evaluate(self, spec: AttemptSpec, make_env: EnvFactory) -> Evaluation:
        """The prior's return on ``spec.task`` before any training: the model the attempt would
        build from ``spec`` and the evaluation it would run at t = 0 (with ``evaluate_prior``),
        same seed, same ``eval_episodes``. Nothing is trained or saved."""
        from .backends import limit_threads
        from .vecenv import freeze, make_training_env

        limit_threads(int(self.options["threads"]), self.backend)
        start = time.perf_counter()
        train_env = make_training_env(make_env, self.options, n_envs=1)
        eval_env = make_env()
        try:
            model = self.build_model(spec, train_env.env)
            freeze(model)
            mean, steps = self._first_evaluation(model, eval_env, spec)
        finally:
            train_env.close()
            eval_env.close()
        return Evaluation(
            mean_return=mean,
            eval_timesteps=steps,
            episodes=int(self.options["eval_episodes"]),
            info={"wall_seconds": round(time.perf_counter() - start, 3)},
        )

    # -- watching a stored policy --------------------------------------------------------
    def policy(self, spec: AttemptSpec, make_env: EnvFactory) -> Policy:
        """``spec.prior_policy`` loaded as a transfer and :meth:`evaluate` load it (the model
        :meth:`build_model` makes for ``spec``, by the algorithm table of ``backends``), acting
        as evaluations do: deterministically."""
        from .backends import limit_threads
        from .evaluation import DeterministicPolicy
        from .vecenv import freeze, make_training_env

        if spec.prior_policy is None:
            raise ValueError("policy() needs spec.prior_policy: the stored policy file to load")
        limit_threads(int(self.options["threads"]), self.backend)
        env = make_training_env(make_env, self.options, n_envs=1)
        try:
            model = self.build_model(spec, env.env)
        finally:
            env.close()
        freeze(model)
        return DeterministicPolicy(model)

    def _seed_evaluation(self, eval_env: Any, spec: AttemptSpec) -> None:
        eval_env.reset(seed=eval_seed(spec.seed))
        eval_env.action_space.seed(eval_seed(spec.seed))

    def _first_evaluation(self, model: Any, eval_env: Any, spec: AttemptSpec) -> tuple[float, int]:
        """Seed the evaluation environment from ``spec.seed`` and evaluate ``model`` once: the
        attempt's t = 0 evaluation and the screening's (mean return, environment steps)."""
        from .evaluation import evaluate

        self._seed_evaluation(eval_env, spec)
        return evaluate(model, eval_env, int(self.options["eval_episodes"]))

    # -- the attempt ----------------------------------------------------------------------
    def learn(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        """Run one attempt (see the module docstring) and return its outcome.

        :raises ValueError: when the budget is smaller than ``n_envs`` (one step would pass
            it), or for ``n_envs > 1`` with a curriculum method's training environment (given
            with ``spec.eval_env``: one environment whose curriculum picks each episode's task,
            which cannot be split).
        """
        from .backends import limit_threads
        from .vecenv import make_training_env

        n_envs = int(self.options["n_envs"])
        if n_envs > 1 and spec.eval_env is not None:
            raise ValueError(
                f"n_envs = {n_envs}: a curriculum method's training environment is one "
                "environment whose curriculum picks each episode's task; set n_envs = 1 for "
                "curriculum methods"
            )
        if spec.budget < n_envs:
            raise ValueError(
                f"the attempt's budget of {spec.budget} timesteps is smaller than n_envs = "
                f"{n_envs} (one step of the environments takes {n_envs}); lower n_envs"
            )
        limit_threads(int(self.options["threads"]), self.backend)
        start = time.perf_counter()
        train_env = make_training_env(make_env, self.options)
        eval_env = (spec.eval_env or make_env)()
        try:
            return self._learn(spec, train_env, eval_env, context, start)
        finally:
            train_env.close()
            eval_env.close()

    def build_model(self, spec: AttemptSpec, train_env: Any) -> Any:
        """The algorithm object for ``spec`` on ``train_env`` (a ``gymnasium.Env`` or the
        ``VecEnv`` of :func:`acg_sb3.vecenv.make_training_env`): configured, seeded and, on
        transfer, holding the prior's networks (and VecNormalize statistics). Public so that
        benchmarks can time plain SB3 ``learn()`` on the exact same model."""
        from .algorithms import algorithm
        from .backends import algorithm_class, check_spaces, make_action_noise
        from .options import constructor_kwargs

        record = algorithm(self.algorithm)
        cls = algorithm_class(self.algorithm, self.backend)
        kwargs = constructor_kwargs(self.algorithm, self.options, train_env.observation_space)
        log = self._log_dir(spec)
        if log is not None:
            kwargs["tensorboard_log"] = os.path.dirname(log)
        transfer = spec.prior_policy is not None
        if transfer:
            check_spaces(
                str(spec.prior_policy), train_env.observation_space, train_env.action_space
            )
            if record.off_policy:
                # SB3 acts uniformly at random while num_timesteps < learning_starts; on
                # transfer that would throw the prior's behaviour away: warm-up is for scratch.
                kwargs["learning_starts"] = 0
            if record.epsilon_greedy:
                # DQN's schedule starts at epsilon = 1 (random actions) for the same reason.
                kwargs["exploration_initial_eps"] = _final_epsilon(cls, kwargs)
        burn_in = int(self.options["transfer_critic_burn_in"]) if transfer else 0
        if burn_in:
            from .transfer import with_critic_burn_in

            cls = with_critic_burn_in(cls)
        if record.action_noise:
            kwargs["action_noise"] = make_action_noise(
                float(self.options["noise_std"]),
                str(self.options["noise_type"]),
                int(train_env.action_space.shape[0]),
            )
        model = cls(env=train_env, seed=spec.seed, **kwargs)
        if transfer:
            self._load_prior(model, str(spec.prior_policy), burn_in)
        return model

    def _load_prior(self, model: Any, prior: str, burn_in: int) -> None:
        """Copy the prior's networks (VecNormalize statistics, buffer) into ``model`` and apply
        the transfer-only training options."""
        from .backends import load_prior_networks
        from .replay import load_replay
        from .transfer import scale_learning_rate
        from .vecenv import load_statistics

        load_statistics(model, prior)  # first: it refuses a normalize mismatch in one line
        load_prior_networks(model, prior, self.backend, self.algorithm)
        replay = prior + REPLAY_SUFFIX
        if self.options["carry_replay_buffer"] and os.path.exists(replay):
            load_replay(model, replay, prior)  # only a buffer the prior records
        if burn_in:
            model.critic_burn_in = burn_in
        if self.backend == "torch":
            scale_learning_rate(model, float(self.options["transfer_lr_factor"]))

    def _learn(
        self,
        spec: AttemptSpec,
        train_env: Any,
        eval_env: Any,
        context: AttemptContext,
        start: float,
    ) -> AttemptOutcome:
        from .evaluation import make_callback

        model = self.build_model(spec, train_env.env)
        first = train_env.first  # a curriculum's environment, when it is one
        if getattr(first, "accepts_values", False) and self.backend == "torch":
            from .values import critic_values

            first.accept_values(critic_values(model))
        transfer = spec.prior_policy is not None
        t0: tuple[int, float] | None = None
        first_steps = 0
        if transfer and self.options["evaluate_prior"]:
            # A prior that already reaches the threshold solves the task with no training
            # (and is not first degraded by updates from a near-empty replay buffer).
            mean, first_steps = self._first_evaluation(model, eval_env, spec)
            t0 = (0, mean)
            context.report(0, mean)
            if mean >= spec.threshold:
                policy, files = self._save(model, spec.policy_path)
                return AttemptOutcome(
                    solved=True,
                    timesteps=0,
                    curve=(t0,),
                    policy=policy,
                    files=files,
                    eval_timesteps=first_steps,
                    info={
                        "algorithm": self.algorithm,
                        "backend": self.backend,
                        "transfer": True,
                        "cancelled": False,
                        "solved_by_prior": True,
                        "wall_seconds": round(time.perf_counter() - start, 3),
                        **({"checkpoints": []} if self._checkpoint_every(spec) else {}),
                    },
                )
        else:
            self._seed_evaluation(eval_env, spec)
        callback = make_callback(
            eval_env=eval_env,
            budget=spec.budget,
            threshold=spec.threshold,
            eval_every=int(self.options["eval_every"]),
            eval_episodes=int(self.options["eval_episodes"]),
            context=context,
            report_every=int(self.options["report_every"]),
            hold_updates=int(self.options["transfer_learning_starts"]) if transfer else 0,
            n_envs=int(self.options["n_envs"]),
            checkpoint_every=self._checkpoint_every(spec),
            checkpoint=functools.partial(self._save_checkpoint, model, spec.policy_path),
        )
        log = self._log_dir(spec)
        model.learn(
            total_timesteps=spec.budget,
            callback=callback,
            reset_num_timesteps=True,
            **({"tb_log_name": os.path.basename(log)} if log is not None else {}),
        )
        timesteps = callback.solved_at if callback.solved else min(callback.timesteps, spec.budget)
        context.report(timesteps)
        policy, files = self._save(model, spec.policy_path)
        checkpoints = [[t, path] for t, path in callback.checkpoints]
        return AttemptOutcome(
            solved=callback.solved,
            timesteps=int(timesteps),
            curve=((t0,) if t0 else ()) + tuple(callback.curve),
            policy=policy,
            files=files + tuple(str(path) for _, path in checkpoints),
            eval_timesteps=int(callback.eval_timesteps) + first_steps,
            info={
                "algorithm": self.algorithm,
                "backend": self.backend,
                "transfer": transfer,
                "cancelled": callback.cancelled,
                "wall_seconds": round(time.perf_counter() - start, 3),
                "steps_per_second": round(
                    callback.timesteps / max(time.perf_counter() - start, 1e-9), 1
                ),
                **getattr(first, "curriculum_info", dict)(),
                **({"checkpoints": checkpoints} if callback.checkpoint_every else {}),
            },
        )

    def _checkpoint_every(self, spec: AttemptSpec) -> int:
        """``spec.checkpoint_every`` for a learner that saves checkpoints, else 0 (ignored)."""
        return int(spec.checkpoint_every) if self.checkpoints else 0

    def _save_checkpoint(self, model: Any, policy_path: str, timesteps: int) -> str:
        """Save ``model`` as the checkpoint at ``timesteps`` next to the policy (the zip and its
        VecNormalize statistics, as :meth:`_save` saves the final policy); its path."""
        base = policy_path[: -len(".zip")] if policy_path.endswith(".zip") else policy_path
        path = f"{base}.ckpt-{timesteps}.zip"
        _save_zip(model, path)
        return path

    def _log_dir(self, spec: AttemptSpec) -> str | None:
        """The attempt's TensorBoard run (``tensorboard = true`` and a ``spec.log_dir``)."""
        if not self.options["tensorboard"] or not spec.log_dir:
            return None
        return os.path.normpath(spec.log_dir)

    def _save(self, model: Any, policy_path: str) -> tuple[str, tuple[str, ...]]:
        """Save the policy (and, with ``carry_replay_buffer``, its replay buffer); the policy's
        path and the other files, for :class:`AttemptOutcome`."""
        from .replay import save_replay

        path = policy_path if policy_path.endswith(".zip") else policy_path + ".zip"
        _save_zip(model, path)
        if self.options["carry_replay_buffer"]:
            return path, (save_replay(model, path + REPLAY_SUFFIX, path),)
        return path, ()


class DDPGLearner(SB3Learner):
    """DDPG (Lillicrap et al.), the paper's learner and the default: deterministic actor,
    one critic, Gaussian exploration noise."""

    algorithm = "ddpg"


class TD3Learner(SB3Learner):
    """TD3 (Fujimoto et al.): DDPG with twin critics, delayed actor updates and target policy
    smoothing."""

    algorithm = "td3"


class SACLearner(SB3Learner):
    """SAC (Haarnoja et al.): stochastic actor with an entropy bonus; no added action noise by
    default, the policy explores by itself. Transfer also carries the entropy coefficient."""

    algorithm = "sac"


class PPOLearner(SB3Learner):
    """PPO (Schulman et al.): on-policy, clipped policy updates over ``n_steps`` rollouts; Box,
    Discrete, MultiDiscrete and MultiBinary actions. No replay buffer."""

    algorithm = "ppo"


class A2CLearner(SB3Learner):
    """A2C (Mnih et al.): synchronous advantage actor-critic, on-policy, one update per
    ``n_steps`` rollout; the same action spaces as PPO. Torch only (SBX has no A2C)."""

    algorithm = "a2c"


class DQNLearner(SB3Learner):
    """DQN (Mnih et al.): a Q-network with a target network and a replay buffer, epsilon-greedy
    exploration; Discrete actions only."""

    algorithm = "dqn"


def _save_zip(model: Any, path: str) -> None:
    """``model`` saved at ``path`` (a zip that plain SB3 ``load`` opens), its VecNormalize
    statistics added as the zip's member ``acg_vecnormalize.json`` (``normalize``)."""
    from .vecenv import save_statistics

    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    model.save(path)
    norm = model.get_vec_normalize_env()
    if norm is not None:
        save_statistics(norm, path)


def _final_epsilon(cls: type, kwargs: dict[str, Any]) -> float:
    """The configured ``exploration_final_eps``, else the class's default."""
    import inspect

    if "exploration_final_eps" in kwargs:
        return float(kwargs["exploration_final_eps"])
    default = inspect.signature(cls).parameters["exploration_final_eps"].default
    return float(default)
