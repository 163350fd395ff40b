"""The ``[learner]`` options of the SB3 learners: their names, defaults and validation.

Validation runs in the main process when the config is loaded, so it must not import torch,
JAX or Stable-Baselines3: the constructor arguments each algorithm accepts are listed here by
hand (``tests/sb3/test_options.py`` checks the lists against the installed SB3 and SBX, so they
cannot drift silently).

The layout is flat: the keys of ``[learner]`` other than ``name`` are either an ``acg`` option
(:data:`ACG_OPTIONS`) or a constructor argument of the algorithm class (``learning_rate``,
``batch_size``, ``policy_kwargs``...), passed through unchanged except where noted in
:func:`constructor_kwargs`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from acg_core.errors import OptionError, check_options
from acg_core.validate import integer, is_finite_number, is_integer

from .algorithms import ALGORITHMS, Algorithm
from .policies import POLICIES, policy_for

__all__ = [
    "ACG_OPTIONS",
    "ALGORITHM_DEFAULTS",
    "MANAGED",
    "constructor_arguments",
    "constructor_kwargs",
    "is_schedule",
    "validate_options",
]

#: Options that belong to ``acg`` rather than to the SB3 constructor, with their defaults.
ACG_OPTIONS: dict[str, Any] = {
    "backend": "torch",  # "torch" (Stable-Baselines3) or "jax" (SBX, extra `acg[jax]`)
    "eval_every": 1000,  # training timesteps between evaluations
    "eval_episodes": 5,  # deterministic episodes per evaluation
    "noise_std": 0.1,  # Gaussian action noise, fraction of the half action range; 0 = none
    "noise_type": "normal",  # "normal" or "ornstein-uhlenbeck"
    "transfer_learning_starts": 0,  # on transfer: prior-policy steps before gradient updates
    "transfer_critic_burn_in": 0,  # on transfer: first gradient steps update only the critic
    "transfer_lr_factor": 1.0,  # on transfer: learning rates multiplied by this factor
    "carry_replay_buffer": False,  # on transfer: start from the prior's replay buffer
    "evaluate_prior": True,  # on transfer: evaluate the prior before training (solved at 0?)
    "threads": 1,  # torch intra-op, BLAS and XLA threads of the worker
    "report_every": 100,  # training timesteps between progress reports / cancel checks
    "tensorboard": False,  # SB3's TensorBoard log per attempt, under the run directory
    "n_envs": 1,  # training environments stepped together (SB3 counts n_envs timesteps a step)
    "vec_env": "dummy",  # "dummy" (one process) or "subproc" (one process per environment)
    "normalize": False,  # SB3's VecNormalize: false, true, or a table of its options
}
#: the most training environments of one attempt
MAX_ENVS = 64
_VEC_ENVS = ("dummy", "subproc")
#: ``normalize = { ... }``: VecNormalize's options, each with its check and what is accepted
_NORMALIZE_KEYS: dict[str, tuple[Any, str]] = {
    "norm_obs": (lambda v: isinstance(v, bool), "true or false"),
    "norm_reward": (lambda v: isinstance(v, bool), "true or false"),
    "clip_obs": (lambda v: is_finite_number(v) and v > 0, "a number > 0"),
    "clip_reward": (lambda v: is_finite_number(v) and v > 0, "a number > 0"),
    "gamma": (lambda v: is_finite_number(v) and 0 < v <= 1, "a number in (0, 1]"),
    "epsilon": (lambda v: is_finite_number(v) and v > 0, "a number > 0"),
}
#: constructor arguments that also take RL Zoo's ``"lin_<x>"`` (linear from x to 0)
SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")

#: Constructor defaults that differ from SB3's, per algorithm (measured on the pendulum family:
#: see docs/learners.md). Everything not listed keeps SB3's own default.
_COMMON: dict[str, Any] = {
    "learning_rate": 1e-3,
    "buffer_size": 100_000,
    "learning_starts": 1000,
    "batch_size": 256,
    "policy_kwargs": {"net_arch": [64, 64]},
}
#: PPO, A2C and DQN keep SB3's defaults but for the network (SB3's own [64, 64] for PPO/A2C,
#: written out so that every learner names it) and DQN's buffer (SB3: 1e6); settings measured
#: on CartPole are in examples/cartpole.toml.
_SMALL = {"noise_std": 0.0, "policy_kwargs": {"net_arch": [64, 64]}}
ALGORITHM_DEFAULTS: dict[str, dict[str, Any]] = {
    "ddpg": dict(_COMMON),
    "td3": dict(_COMMON),
    "sac": {**_COMMON, "noise_std": 0.0},
    "ppo": dict(_SMALL),
    "a2c": dict(_SMALL),
    "dqn": {**_SMALL, "buffer_size": 100_000},
}

#: Constructor arguments ``acg`` sets itself; a config may not set them.
MANAGED: dict[str, str] = {
    "env": "the task's environment comes from the simulator",
    "seed": "every attempt is seeded from its spec (run seed, iteration, task)",
    "action_noise": "use noise_std and noise_type",
    "tensorboard_log": "use tensorboard = true (one log per attempt under the run directory)",
    "_init_setup_model": "internal to SB3",
}

#: the arguments every SB3/SBX algorithm takes, besides ``policy`` and ``env``
_EVERY = ("tensorboard_log", "policy_kwargs", "verbose", "seed", "device", "_init_setup_model")
_BASE = (
    "policy",
    "env",
    "learning_rate",
    "buffer_size",
    "learning_starts",
    "batch_size",
    "tau",
    "gamma",
    "train_freq",
    "gradient_steps",
    "action_noise",
    "replay_buffer_class",
    "replay_buffer_kwargs",
    "n_steps",
    *_EVERY,
)
_ROLLOUT = (
    "policy",
    "env",
    "learning_rate",
    "n_steps",
    "gamma",
    "gae_lambda",
    "ent_coef",
    "vf_coef",
    "max_grad_norm",
    "use_sde",
    "sde_sample_freq",
    "rollout_buffer_class",
    "rollout_buffer_kwargs",
    "normalize_advantage",
    *_EVERY,
)
_PPO = ("batch_size", "n_epochs", "clip_range", "clip_range_vf", "target_kl")
_DQN = (
    *(k for k in _BASE if k != "action_noise"),
    "optimize_memory_usage",
    "target_update_interval",
    "exploration_fraction",
    "exploration_initial_eps",
    "exploration_final_eps",
)
_TORCH: dict[str, tuple[str, ...]] = {
    "ddpg": (*_BASE, "optimize_memory_usage"),
    "td3": (
        *_BASE,
        "optimize_memory_usage",
        "policy_delay",
        "target_policy_noise",
        "target_noise_clip",
        "stats_window_size",
    ),
    "sac": (
        *_BASE,
        "optimize_memory_usage",
        "ent_coef",
        "target_update_interval",
        "target_entropy",
        "use_sde",
        "sde_sample_freq",
        "use_sde_at_warmup",
        "stats_window_size",
    ),
    "ppo": (*_ROLLOUT, *_PPO, "stats_window_size"),
    "a2c": (*_ROLLOUT, "rms_prop_eps", "use_rms_prop", "stats_window_size"),
    "dqn": (*_DQN, "max_grad_norm", "stats_window_size"),
}
_JAX: dict[str, tuple[str, ...]] = {
    "ddpg": (*_BASE, "qf_learning_rate"),
    "td3": (
        *_BASE,
        "qf_learning_rate",
        "policy_delay",
        "target_policy_noise",
        "target_noise_clip",
        "stats_window_size",
        "param_resets",
    ),
    "sac": (
        *_BASE,
        "qf_learning_rate",
        "policy_delay",
        "ent_coef",
        "target_entropy",
        "use_sde",
        "sde_sample_freq",
        "use_sde_at_warmup",
        "stats_window_size",
        "param_resets",
    ),
    "ppo": (*_ROLLOUT, *_PPO),
    "dqn": _DQN,
}
_BACKENDS = ("torch", "jax")
_NOISES = ("normal", "ornstein-uhlenbeck")
#: ``policy_kwargs.activation_fn`` may name one of these; it is resolved in the worker.
ACTIVATIONS = ("relu", "tanh", "elu", "gelu", "leaky_relu")


def constructor_arguments(algorithm: str, backend: str) -> tuple[str, ...]:
    """The constructor arguments of ``algorithm`` (``ddpg``...) on ``backend``."""
    return (_TORCH if backend == "torch" else _JAX)[algorithm]


def _integer(key: str, value: Any, low: int) -> int:
    return integer(
        key, value, low=low, accepted=f"an integer >= {low}", message=f"must be an integer >= {low}"
    )


def validate_options(algorithm: str, options: Mapping[str, Any]) -> dict[str, Any]:
    """Check ``options`` (a ``[learner]`` table without ``name``) and return them merged over
    the defaults: ``acg`` options first, then constructor arguments.

    :raises OptionError: naming the key, the value and what is accepted.
    """
    record = ALGORITHMS[algorithm]
    merged: dict[str, Any] = {**ACG_OPTIONS, **ALGORITHM_DEFAULTS[algorithm]}
    backend = options.get("backend", merged["backend"])
    if backend not in _BACKENDS:
        raise OptionError(
            "unknown backend",
            key="backend",
            value=backend,
            accepted=" or ".join(repr(b) for b in _BACKENDS),
        )
    if backend == "jax" and record.sbx_states is None:
        raise OptionError(
            f"SBX offers no {record.class_name}",
            key="backend",
            value=backend,
            accepted=f"'torch' for {algorithm}",
        )
    for key, value in options.items():
        if key in MANAGED:
            raise OptionError(
                f"is set by acg ({MANAGED[key]})", key=key, value=value, accepted="leave it out"
            )
    accepted = [
        *ACG_OPTIONS,
        *(k for k in constructor_arguments(algorithm, backend) if k not in MANAGED),
    ]
    check_options(dict(options), accepted, plugin=algorithm)
    merged.update(options)

    _check_integers(merged)
    _check_flags_and_noise(merged)
    _check_applicable(record, merged)
    _check_transfer_options(merged, backend)
    _check_train_freq(merged.get("train_freq"))
    _check_vectorised(merged)
    _check_policy_kwargs(merged.get("policy_kwargs"))
    checks = {**_PASS_THROUGH, **(_ON_POLICY_CHECKS if record.on_policy else {})}
    for key in options:
        if key in checks:
            check, accepted_text = checks[key]
            if not check(options[key]):
                raise OptionError(
                    "invalid value", key=key, value=options[key], accepted=accepted_text
                )
    _check_schedules(merged, backend)
    if backend == "jax" and merged.get("policy", "MlpPolicy") != "MlpPolicy":
        raise OptionError(
            "backend = 'jax' (SBX) builds MlpPolicy only",
            key="policy",
            value=merged["policy"],
            accepted="\"MlpPolicy\" with backend = 'jax', or backend = 'torch'",
        )
    if backend == "jax" and merged.get("device", "cpu") not in ("cpu", "auto"):
        raise OptionError(
            "the jax backend chooses its device itself",
            key="device",
            value=merged["device"],
            accepted="leave it out",
        )
    return merged


def _check_integers(merged: Mapping[str, Any]) -> None:
    for key, low in (
        ("eval_every", 1),
        ("eval_episodes", 1),
        ("threads", 1),
        ("transfer_learning_starts", 0),
        ("transfer_critic_burn_in", 0),
        ("report_every", 1),
        ("learning_starts", 0),
        ("buffer_size", 1),
        ("batch_size", 1),
    ):
        if key in merged:  # learning_starts, buffer_size: off-policy; batch_size: not A2C
            _integer(key, merged[key], low)


def _check_flags_and_noise(merged: Mapping[str, Any]) -> None:
    std = merged["noise_std"]
    if (
        not isinstance(std, (int, float))
        or isinstance(std, bool)
        or not math.isfinite(std)
        or std < 0
    ):
        raise OptionError(
            "must be a number >= 0",
            key="noise_std",
            value=std,
            accepted="a number >= 0 (0 = no action noise)",
        )
    if merged["noise_type"] not in _NOISES:
        raise OptionError(
            "unknown noise type",
            key="noise_type",
            value=merged["noise_type"],
            accepted=", ".join(_NOISES),
        )
    for flag in ("carry_replay_buffer", "evaluate_prior", "tensorboard"):
        if not isinstance(merged[flag], bool):
            raise OptionError(
                "must be true or false", key=flag, value=merged[flag], accepted="true, false"
            )
    if merged["tensorboard"] and not _tensorboard_installed():
        raise OptionError(
            "needs the tensorboard package, which is not installed",
            key="tensorboard",
            value=True,
            accepted="false, or install it: pip install 'acg[tensorboard]'",
        )


def _tensorboard_installed() -> bool:
    import importlib.util

    try:
        return importlib.util.find_spec("tensorboard") is not None
    except (ImportError, ValueError):  # set to None in sys.modules, a broken install
        return False


#: ``acg`` options that only some algorithms have a use for: the key, the algorithm record's
#: attribute that must be true for any value but the neutral one, that value, and why.
_APPLICABLE: tuple[tuple[str, str, Any, str], ...] = (
    ("noise_std", "action_noise", 0, "{name} takes no action noise ({how})"),
    ("carry_replay_buffer", "off_policy", False, "{name} is on-policy: it has no replay buffer"),
    (
        "transfer_learning_starts",
        "off_policy",
        0,
        "{name} is on-policy: it has no replay buffer to fill before updating",
    ),
    (
        "transfer_critic_burn_in",
        "critic_burn_in",
        0,
        "{name} has no actor and critic to tell apart",
    ),
)


def _check_applicable(record: Algorithm, merged: Mapping[str, Any]) -> None:
    how = "it explores epsilon-greedily" if record.epsilon_greedy else "its policy samples"
    for key, needs, neutral, why in _APPLICABLE:
        if not getattr(record, needs) and merged[key] != neutral:
            raise OptionError(
                why.format(name=record.name, how=how),
                key=key,
                value=merged[key],
                accepted=f"{str(neutral).lower()} with {record.name}",
            )


#: Constructor arguments passed through to SB3/SBX, checked here so that a bad value is refused
#: when the config is loaded (exit 2) instead of failing the first attempt.
_PASS_THROUGH: dict[str, tuple[Any, str]] = {
    "policy": (
        lambda v: v in POLICIES,
        ", ".join(f'"{p}"' for p in POLICIES) + " (left out: chosen from the observation space)",
    ),
    "learning_rate": (
        lambda v: (is_finite_number(v) and v > 0) or is_schedule(v),
        'a number > 0, or "lin_<x>" (linear from x > 0 to 0 over the attempt)',
    ),
    "tau": (lambda v: is_finite_number(v) and 0 < v <= 1, "a number in (0, 1]"),
    "gamma": (lambda v: is_finite_number(v) and 0 < v <= 1, "a number in (0, 1]"),
    "gradient_steps": (
        lambda v: is_integer(v) and (v >= 1 or v == -1),
        "an integer >= 1, or -1 (as many as environment steps)",
    ),
    "verbose": (lambda v: is_integer(v) and 0 <= v <= 2, "0, 1 or 2"),
    "device": (
        lambda v: isinstance(v, str) and v in ("cpu", "auto"),
        '"cpu" or "auto" (this toolkit trains on the CPU)',
    ),
    "replay_buffer_class": (lambda v: False, "leave it out (a class cannot be given in TOML)"),
    "replay_buffer_kwargs": (lambda v: isinstance(v, Mapping), "a table"),
    "tensorboard_log": (lambda v: isinstance(v, str), "a directory path"),
    "optimize_memory_usage": (lambda v: isinstance(v, bool), "true or false"),
    "n_steps": (lambda v: is_integer(v) and v >= 1, "an integer >= 1"),
    "policy_delay": (lambda v: is_integer(v) and v >= 1, "an integer >= 1"),
    "target_policy_noise": (lambda v: is_finite_number(v) and v >= 0, "a number >= 0"),
    "target_noise_clip": (lambda v: is_finite_number(v) and v >= 0, "a number >= 0"),
    "stats_window_size": (lambda v: is_integer(v) and v >= 1, "an integer >= 1"),
    "ent_coef": (
        lambda v: (
            (is_finite_number(v) and v >= 0)
            or (
                isinstance(v, str)
                and (v == "auto" or (v.startswith("auto_") and _is_float_text(v[5:])))
            )
        ),
        '"auto", "auto_<initial value>" or a number >= 0',
    ),
    "target_update_interval": (lambda v: is_integer(v) and v >= 1, "an integer >= 1"),
    "target_entropy": (lambda v: is_finite_number(v) or v == "auto", '"auto" or a number'),
    "use_sde": (lambda v: isinstance(v, bool), "true or false"),
    "sde_sample_freq": (lambda v: is_integer(v) and v >= -1, "an integer >= -1"),
    "use_sde_at_warmup": (lambda v: isinstance(v, bool), "true or false"),
    # PPO, A2C
    "rollout_buffer_class": (lambda v: False, "leave it out (a class cannot be given in TOML)"),
    "rollout_buffer_kwargs": (lambda v: isinstance(v, Mapping), "a table"),
    "n_epochs": (lambda v: is_integer(v) and v >= 1, "an integer >= 1"),
    "gae_lambda": (lambda v: is_finite_number(v) and 0 <= v <= 1, "a number in [0, 1]"),
    "clip_range": (
        lambda v: (is_finite_number(v) and v > 0) or is_schedule(v),
        'a number > 0, or "lin_<x>" (linear from x > 0 to 0 over the attempt)',
    ),
    "clip_range_vf": (
        lambda v: (is_finite_number(v) and v > 0) or is_schedule(v),
        'a number > 0, or "lin_<x>" (linear from x > 0 to 0); omit: no clip',
    ),
    "normalize_advantage": (lambda v: isinstance(v, bool), "true or false"),
    "vf_coef": (lambda v: is_finite_number(v) and v >= 0, "a number >= 0"),
    "max_grad_norm": (lambda v: is_finite_number(v) and v > 0, "a number > 0"),
    "target_kl": (lambda v: is_finite_number(v) and v > 0, "a number > 0 (omit: no limit)"),
    "rms_prop_eps": (lambda v: is_finite_number(v) and v > 0, "a number > 0"),
    "use_rms_prop": (lambda v: isinstance(v, bool), "true or false"),
    # DQN
    "exploration_fraction": (lambda v: is_finite_number(v) and 0 < v <= 1, "a number in (0, 1]"),
    "exploration_initial_eps": (
        lambda v: is_finite_number(v) and 0 <= v <= 1,
        "a number in [0, 1]",
    ),
    "exploration_final_eps": (lambda v: is_finite_number(v) and 0 <= v <= 1, "a number in [0, 1]"),
}

#: Where PPO/A2C read a key differently from the off-policy algorithms.
_ON_POLICY_CHECKS: dict[str, tuple[Any, str]] = {
    "ent_coef": (lambda v: is_finite_number(v) and v >= 0, "a number >= 0"),
}

_POLICY_KWARGS = (
    "net_arch",
    "activation_fn",
    "n_critics",
    "share_features_extractor",
    "normalize_images",
    "optimizer_kwargs",
    "log_std_init",
    "ortho_init",
    "full_std",
    "use_expln",
    "clip_mean",
    "layer_norm",
    "dropout_rate",
)


def is_schedule(value: Any) -> bool:
    """RL Zoo's ``"lin_<x>"``: a schedule from ``x`` (a finite number > 0) down to 0."""
    if not isinstance(value, str) or not value.startswith("lin_"):
        return False
    return _is_float_text(value[4:]) and float(value[4:]) > 0


def _check_vectorised(merged: Mapping[str, Any]) -> None:
    n = merged["n_envs"]
    if not is_integer(n) or not 1 <= n <= MAX_ENVS:
        raise OptionError(
            "invalid number of environments",
            key="n_envs",
            value=n,
            accepted=f"an integer from 1 to {MAX_ENVS}",
        )
    if merged["vec_env"] not in _VEC_ENVS:
        raise OptionError(
            "unknown vectorised environment",
            key="vec_env",
            value=merged["vec_env"],
            accepted=" or ".join(f'"{v}"' for v in _VEC_ENVS),
        )
    given = merged["normalize"]
    if isinstance(given, bool):
        return
    if not isinstance(given, Mapping):
        raise OptionError(
            "must be true, false or a table",
            key="normalize",
            value=given,
            accepted="true, false, or a table of " + ", ".join(_NORMALIZE_KEYS),
        )
    for key, value in given.items():
        if key not in _NORMALIZE_KEYS:
            raise OptionError(
                "unknown VecNormalize option",
                key=f"normalize.{key}",
                value=value,
                accepted=", ".join(_NORMALIZE_KEYS),
            )
        check, accepted = _NORMALIZE_KEYS[key]
        if not check(value):
            raise OptionError(
                "invalid value", key=f"normalize.{key}", value=value, accepted=accepted
            )


def _check_schedules(merged: Mapping[str, Any], backend: str) -> None:
    for key in SCHEDULED:
        if backend == "jax" and is_schedule(merged.get(key)):
            raise OptionError(
                "schedules are built for backend = 'torch' only",
                key=key,
                value=merged[key],
                accepted="a number with backend = 'jax', or backend = 'torch'",
            )


def _is_float_text(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def _check_transfer_options(merged: Mapping[str, Any], backend: str) -> None:
    factor = merged["transfer_lr_factor"]
    if not is_finite_number(factor) or factor <= 0:
        raise OptionError(
            "must be a number > 0",
            key="transfer_lr_factor",
            value=factor,
            accepted="a number > 0 (1 = the configured learning rates)",
        )
    if backend != "jax":
        return
    # Not implemented for SBX: its train step is one jit-compiled function (actor and critic
    # updates together), and SBX was not installed where these options were built and tested.
    if merged["transfer_critic_burn_in"] != 0:
        raise OptionError(
            "is not available with backend = 'jax' (SBX)",
            key="transfer_critic_burn_in",
            value=merged["transfer_critic_burn_in"],
            accepted="0 with backend = 'jax', or backend = 'torch'",
        )
    if factor != 1.0:
        raise OptionError(
            "is not available with backend = 'jax' (SBX)",
            key="transfer_lr_factor",
            value=factor,
            accepted="1.0 with backend = 'jax', or backend = 'torch'",
        )


def _check_train_freq(value: Any) -> None:
    if value is None:
        return
    ok = (isinstance(value, int) and not isinstance(value, bool) and value >= 1) or (
        isinstance(value, (list, tuple))
        and len(value) == 2
        and isinstance(value[0], int)
        and not isinstance(value[0], bool)
        and value[0] >= 1
        and value[1] in ("step", "episode")
    )
    if not ok:
        raise OptionError(
            "invalid train frequency",
            key="train_freq",
            value=value,
            accepted='an integer >= 1, or [n, "step"] / [n, "episode"]',
        )


def _check_policy_kwargs(value: Any) -> None:
    if value is None:
        return
    if not isinstance(value, Mapping):
        raise OptionError(
            "must be a table",
            key="policy_kwargs",
            value=value,
            accepted="a table such as { net_arch = [64, 64] }",
        )
    for key in value:
        if key not in _POLICY_KWARGS:
            raise OptionError(
                "unknown policy argument",
                key=f"policy_kwargs.{key}",
                value=value[key],
                accepted=", ".join(_POLICY_KWARGS),
            )
    arch = value.get("net_arch")
    if arch is not None:
        layers = arch if isinstance(arch, list) else None
        if isinstance(arch, Mapping):
            parts = [arch.get(k, []) for k in ("pi", "qf", "vf")]
            known = set(arch) <= {"pi", "qf", "vf"}
            lists = known and all(isinstance(p, list) for p in parts)
            layers = [n for p in parts for n in p] if lists else None
        if layers is None or not all(
            isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in layers
        ):
            raise OptionError(
                "invalid network architecture",
                key="policy_kwargs.net_arch",
                value=arch,
                accepted="a list of layer sizes, or { pi = [...], qf = [...] } "
                "({ pi = [...], vf = [...] } for ppo, a2c)",
            )
    act = value.get("activation_fn")
    if act is not None and act not in ACTIVATIONS:
        raise OptionError(
            "unknown activation",
            key="policy_kwargs.activation_fn",
            value=act,
            accepted=", ".join(ACTIVATIONS),
        )


def constructor_kwargs(
    algorithm: str, merged: Mapping[str, Any], observation_space: Any = None
) -> dict[str, Any]:
    """The keyword arguments for the SB3/SBX constructor (without ``env``, ``seed`` and
    ``action_noise``), from validated options. Runs in the worker: it may import the backend.

    ``policy`` is the configured one, else the one :func:`acg_sb3.policies.policy_for` chooses
    for ``observation_space`` (``MlpPolicy`` when no space is given).

    TOML has no tuples or callables, so ``train_freq = [n, "step"]`` becomes a tuple and
    ``policy_kwargs.activation_fn = "relu"`` the backend's activation, and RL Zoo's
    ``"lin_<x>"`` (``learning_rate``, ``clip_range``, ``clip_range_vf``) SB3's
    ``LinearSchedule(x, 0, 1)``.
    """
    backend = merged["backend"]
    names = set(constructor_arguments(algorithm, backend)) - set(MANAGED)
    kwargs = {k: v for k, v in merged.items() if k in names}
    if "policy" not in kwargs:
        kwargs["policy"] = (
            "MlpPolicy" if observation_space is None else policy_for(observation_space, backend)
        )
    kwargs.setdefault("verbose", 0)
    if backend == "torch":
        kwargs.setdefault("device", "cpu")
    else:
        kwargs.pop("device", None)
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    for key in SCHEDULED:
        if is_schedule(kwargs.get(key)):
            kwargs[key] = _linear_schedule(float(kwargs[key][4:]))
    pk = dict(kwargs.get("policy_kwargs") or {})
    if isinstance(pk.get("net_arch"), Mapping):
        pk["net_arch"] = dict(pk["net_arch"])
    if isinstance(pk.get("activation_fn"), str):
        pk["activation_fn"] = _activation(pk["activation_fn"], backend)
    kwargs["policy_kwargs"] = pk
    return kwargs


def _linear_schedule(start: float) -> Any:
    """SB3's ``LinearSchedule`` from ``start`` (progress remaining 1) to 0 (progress remaining
    0): RL Zoo's ``lin_<x>``, ``progress_remaining * x``."""
    from stable_baselines3.common.utils import LinearSchedule

    return LinearSchedule(start, 0.0, 1.0)


def _activation(name: str, backend: str) -> Any:
    if backend == "torch":
        import torch.nn as nn

        return {
            "relu": nn.ReLU,
            "tanh": nn.Tanh,
            "elu": nn.ELU,
            "gelu": nn.GELU,
            "leaky_relu": nn.LeakyReLU,
        }[name]
    import flax.linen as fnn

    return {
        "relu": fnn.relu,
        "tanh": fnn.tanh,
        "elu": fnn.elu,
        "gelu": fnn.gelu,
        "leaky_relu": fnn.leaky_relu,
    }[name]
