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

__all__ = [
    "ACG_OPTIONS",
    "ALGORITHM_DEFAULTS",
    "MANAGED",
    "constructor_arguments",
    "constructor_kwargs",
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
}

#: Constructor defaults that differ from SB3's, per algorithm (measured on the pendulum family:
#: see docs/learners.md). Everything not listed keeps SB3's own default.
_COMMON: dict[str, Any] = {
    "learning_rate": 1e-3,
    "buffer_size": 100_000,
    "learning_starts": 1000,
    "batch_size": 256,
    "policy_kwargs": {"net_arch": [64, 64]},
}
ALGORITHM_DEFAULTS: dict[str, dict[str, Any]] = {
    "ddpg": dict(_COMMON),
    "td3": dict(_COMMON),
    "sac": {**_COMMON, "noise_std": 0.0},
}

#: Constructor arguments ``acg`` sets itself; a config may not set them.
MANAGED: dict[str, str] = {
    "env": "the task's environment comes from the simulator",
    "seed": "every attempt is seeded from its spec (run seed, iteration, task)",
    "action_noise": "use noise_std and noise_type",
    "_init_setup_model": "internal to SB3",
}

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
    "tensorboard_log",
    "policy_kwargs",
    "verbose",
    "seed",
    "device",
    "_init_setup_model",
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
    merged: dict[str, Any] = {**ACG_OPTIONS, **ALGORITHM_DEFAULTS[algorithm]}
    backend = options.get("backend", merged["backend"])
    if backend not in _BACKENDS:
        raise OptionError(
            "unknown backend",
            key="backend",
            value=backend,
            accepted=" or ".join(repr(b) for b in _BACKENDS),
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
        _integer(key, merged[key], low)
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
    for flag in ("carry_replay_buffer", "evaluate_prior"):
        if not isinstance(merged[flag], bool):
            raise OptionError(
                "must be true or false", key=flag, value=merged[flag], accepted="true, false"
            )
    _check_transfer_options(merged, backend)
    _check_train_freq(merged.get("train_freq"))
    _check_policy_kwargs(merged.get("policy_kwargs"))
    for key in options:
        if key in _PASS_THROUGH:
            check, accepted_text = _PASS_THROUGH[key]
            if not check(options[key]):
                raise OptionError(
                    "invalid value", key=key, value=options[key], accepted=accepted_text
                )
    if backend == "jax" and merged.get("device", "cpu") not in ("cpu", "auto"):
        raise OptionError(
            "the jax backend chooses its device itself",
            key="device",
            value=merged["device"],
            accepted="leave it out",
        )
    return merged


#: Constructor arguments passed through to SB3/SBX, checked here so that a bad value is refused
#: when the config is loaded (exit 2) instead of failing the first attempt.
_PASS_THROUGH: dict[str, tuple[Any, str]] = {
    "policy": (lambda v: v == "MlpPolicy", '"MlpPolicy" (observations are vectors)'),
    "learning_rate": (lambda v: is_finite_number(v) and v > 0, "a number > 0"),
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
}

_POLICY_KWARGS = (
    "net_arch",
    "activation_fn",
    "n_critics",
    "share_features_extractor",
    "normalize_images",
    "optimizer_kwargs",
    "log_std_init",
    "use_expln",
    "clip_mean",
    "layer_norm",
    "dropout_rate",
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
            parts = [arch.get("pi", []), arch.get("qf", [])]
            layers = [*parts[0], *parts[1]] if all(isinstance(p, list) for p in parts) else None
        if layers is None or not all(
            isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in layers
        ):
            raise OptionError(
                "invalid network architecture",
                key="policy_kwargs.net_arch",
                value=arch,
                accepted="a list of layer sizes, or { pi = [...], qf = [...] }",
            )
    act = value.get("activation_fn")
    if act is not None and act not in ACTIVATIONS:
        raise OptionError(
            "unknown activation",
            key="policy_kwargs.activation_fn",
            value=act,
            accepted=", ".join(ACTIVATIONS),
        )


def constructor_kwargs(algorithm: str, merged: Mapping[str, Any]) -> dict[str, Any]:
    """The keyword arguments for the SB3/SBX constructor (without ``env``, ``seed`` and
    ``action_noise``), from validated options. Runs in the worker: it may import the backend.

    TOML has no tuples or callables, so ``train_freq = [n, "step"]`` becomes a tuple and
    ``policy_kwargs.activation_fn = "relu"`` the backend's activation.
    """
    backend = merged["backend"]
    names = set(constructor_arguments(algorithm, backend)) - set(MANAGED)
    kwargs = {k: v for k, v in merged.items() if k in names}
    kwargs.setdefault("policy", "MlpPolicy")
    kwargs.setdefault("verbose", 0)
    if backend == "torch":
        kwargs.setdefault("device", "cpu")
    else:
        kwargs.pop("device", None)
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    pk = dict(kwargs.get("policy_kwargs") or {})
    if isinstance(pk.get("net_arch"), Mapping):
        pk["net_arch"] = dict(pk["net_arch"])
    if isinstance(pk.get("activation_fn"), str):
        pk["activation_fn"] = _activation(pk["activation_fn"], backend)
    kwargs["policy_kwargs"] = pk
    return kwargs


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
