"""The ``[learner]`` options of ``batched-ddpg``, ``-td3`` and ``-sac``: names, defaults,
validation (one table: :data:`DEFAULTS` and what each algorithm adds, :data:`ALGORITHMS`).

Validation runs in the main process when the config is loaded, so it imports no JAX. The
training defaults are the SB3 DDPG learner's (``acg_sb3.options``: learning rate, buffer,
warm-up, minibatch, network) and Stable-Baselines3's own (``tau``, ``gamma``, one gradient step
per environment step), so that sample efficiency is comparable; the evaluation options and
their defaults are the SB3 learner's too. TD3 and SAC add SB3's own options of theirs with
SB3's defaults, and SAC takes the ``sac`` learner's ``noise_std`` (0).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from acg_core.errors import OptionError, check_options
from acg_core.validate import integer, is_finite_number

from .sb3 import ACG_OPTIONS, ALGORITHM_DEFAULTS

__all__ = [
    "ALGORITHMS",
    "DEFAULTS",
    "SAC_DEFAULTS",
    "TD3_DEFAULTS",
    "check_spaces",
    "defaults_of",
    "ent_coef_of",
    "updates_of",
    "validate_options",
]

_SB3 = ALGORITHM_DEFAULTS["ddpg"]

#: every option and its default
DEFAULTS: dict[str, Any] = {
    "learning_rate": _SB3["learning_rate"],
    "buffer_size": _SB3["buffer_size"],
    "learning_starts": _SB3["learning_starts"],
    "batch_size": _SB3["batch_size"],  # minibatch size, as in SB3
    "net_arch": list(_SB3["policy_kwargs"]["net_arch"]),
    "tau": 0.005,  # SB3's DDPG defaults
    "gamma": 0.99,
    # SB3's update-to-data: a gradient phase after every ``train_freq`` environment steps
    # (the "step" unit), of ``gradient_steps`` steps (-1: as many as steps collected)
    "train_freq": 1,
    "gradient_steps": 1,
    "noise_std": ACG_OPTIONS["noise_std"],
    "eval_every": ACG_OPTIONS["eval_every"],
    "eval_episodes": ACG_OPTIONS["eval_episodes"],
    "evaluate_prior": ACG_OPTIONS["evaluate_prior"],
    "report_every": ACG_OPTIONS["report_every"],
    "threads": ACG_OPTIONS["threads"],
    # the batch: attempts per learn_batch call (0: every attempt an executor groups), and the
    # lanes of the compiled program (a member's numbers depend on this, not on the batch)
    "batch_attempts": 0,
    "lanes": 4,  # fastest per member on this project's CPU (docs/results/bench_batched.md)
    # environments inside the compiled program (acg_batched.ondevice): "auto" when every
    # environment of a batch offers a functional form (simulator "mjx"), true: required
    "on_device": "auto",
}

#: the options ``batched-td3`` adds, with SB3's TD3 defaults
TD3_DEFAULTS: dict[str, Any] = {
    "policy_delay": 2,
    "target_policy_noise": 0.2,
    "target_noise_clip": 0.5,
}

#: the options ``batched-sac`` adds, with SB3's SAC defaults; and the ``sac`` learner's
#: ``noise_std`` (none: SAC explores by sampling its actor)
SAC_DEFAULTS: dict[str, Any] = {
    "ent_coef": "auto",  # "auto", "auto_<initial value>", or a fixed number
    "target_entropy": "auto",  # "auto" (-act_dim) or a number
    "noise_std": ALGORITHM_DEFAULTS["sac"]["noise_std"],
}

#: the algorithms of the program, and what each adds to (or changes in) :data:`DEFAULTS`
ALGORITHMS: dict[str, dict[str, Any]] = {"ddpg": {}, "td3": TD3_DEFAULTS, "sac": SAC_DEFAULTS}

_INTEGERS = {
    "buffer_size": 1,
    "learning_starts": 0,
    "batch_size": 1,
    "eval_every": 1,
    "eval_episodes": 1,
    "report_every": 1,
    "threads": 1,
    "batch_attempts": 0,
    "lanes": 1,
}
_FRACTIONS = {"tau": "a number in (0, 1]", "gamma": "a number in (0, 1]"}


def validate_options(options: Mapping[str, Any], algorithm: str = "ddpg") -> dict[str, Any]:
    """``options`` (a ``[learner]`` table without ``name``) checked and merged over
    :func:`defaults_of` the ``algorithm``; the result also names the ``algorithm``.

    :raises OptionError: naming the key, the value and what is accepted.
    """
    defaults = defaults_of(algorithm)
    check_options(dict(options), list(defaults), plugin=f"batched-{algorithm}")
    merged = {**defaults, **options}
    if algorithm == "td3":
        _check_td3(merged)
    if algorithm == "sac":
        _check_sac(merged)
    for key, low in _INTEGERS.items():
        integer(
            key,
            merged[key],
            low=low,
            accepted=f"an integer >= {low}",
            message=f"must be an integer >= {low}",
        )
    for key, accepted in _FRACTIONS.items():
        value = merged[key]
        if not (is_finite_number(value) and 0 < value <= 1):
            raise OptionError("invalid value", key=key, value=value, accepted=accepted)
    for key in ("learning_rate", "noise_std"):
        value = merged[key]
        low_ok = value > 0 if key == "learning_rate" else value >= 0
        if not (is_finite_number(value) and low_ok):
            accepted = "a number > 0" if key == "learning_rate" else "a number >= 0"
            raise OptionError("invalid value", key=key, value=value, accepted=accepted)
    arch = merged["net_arch"]
    if not (
        isinstance(arch, list)
        and arch
        and all(isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in arch)
    ):
        raise OptionError(
            "invalid network architecture",
            key="net_arch",
            value=arch,
            accepted="a list of layer sizes, e.g. [64, 64] (actor and critic alike)",
        )
    merged["algorithm"] = algorithm
    merged["train_freq"] = _train_freq(merged["train_freq"], algorithm)
    _check_gradient_steps(merged["gradient_steps"])
    _check_on_device(merged["on_device"], algorithm)
    _check_on_device_updates(merged)
    if not isinstance(merged["evaluate_prior"], bool):
        raise OptionError(
            "must be true or false",
            key="evaluate_prior",
            value=merged["evaluate_prior"],
            accepted="true, false",
        )
    return merged


def defaults_of(algorithm: str) -> dict[str, Any]:
    """Every option of ``batched-<algorithm>`` and its default."""
    return {**DEFAULTS, **ALGORITHMS[algorithm]}


def ent_coef_of(value: Any) -> tuple[bool, float] | None:
    """SB3's ``ent_coef`` as (learned?, initial or fixed value); ``None`` when not accepted."""
    if isinstance(value, str) and (value == "auto" or value.startswith("auto_")):
        try:
            init = float(value[5:]) if value != "auto" else 1.0
        except ValueError:
            return None
        return (True, init) if math.isfinite(init) and init > 0 else None
    if is_finite_number(value) and value >= 0:
        return False, float(value)
    return None


def _check_sac(merged: Mapping[str, Any]) -> None:
    if ent_coef_of(merged["ent_coef"]) is None:
        raise OptionError(
            "invalid entropy coefficient",
            key="ent_coef",
            value=merged["ent_coef"],
            accepted='"auto", "auto_<initial value > 0>" (learned), or a number >= 0 (fixed)',
        )
    entropy = merged["target_entropy"]
    if not (entropy == "auto" or is_finite_number(entropy)):
        raise OptionError(
            "invalid target entropy",
            key="target_entropy",
            value=entropy,
            accepted='"auto" (minus the action dimension) or a number',
        )


def _check_td3(merged: Mapping[str, Any]) -> None:
    integer(
        "policy_delay",
        merged["policy_delay"],
        low=1,
        accepted="an integer >= 1",
        message="must be an integer >= 1",
    )
    for key in ("target_policy_noise", "target_noise_clip"):
        value = merged[key]
        if not (is_finite_number(value) and value >= 0):
            raise OptionError("invalid value", key=key, value=value, accepted="a number >= 0")


def _train_freq(value: Any, algorithm: str) -> int:
    """SB3's ``train_freq`` as its number of environment steps: ``n`` or ``[n, "step"]``;
    the episode unit is refused (a batch's members end their episodes at different steps)."""
    pair = isinstance(value, (list, tuple)) and len(value) == 2
    n, unit = (value[0], value[1]) if pair else (value, "step")
    ok_n = isinstance(n, int) and not isinstance(n, bool) and n >= 1
    if pair and unit == "episode" and ok_n:
        raise OptionError(
            f"batched-{algorithm} trains every n environment steps, not every n episodes",
            key="train_freq",
            value=value,
            accepted='an integer >= 1, or [n, "step"] (the SB3 learners take "episode")',
        )
    if not (ok_n and unit == "step"):
        raise OptionError(
            "invalid train frequency",
            key="train_freq",
            value=value,
            accepted='an integer >= 1, or [n, "step"]',
        )
    return int(n)


def _check_gradient_steps(value: Any) -> None:
    ok = isinstance(value, int) and not isinstance(value, bool) and (value >= 1 or value == -1)
    if not ok:
        raise OptionError(
            "invalid value",
            key="gradient_steps",
            value=value,
            accepted="an integer >= 1, or -1 (as many as environment steps collected)",
        )


def updates_of(options: Mapping[str, Any]) -> tuple[int, int]:
    """(``train_freq``, gradient steps per phase): ``gradient_steps = -1`` is ``train_freq``
    (SB3: as many as the rollout's steps)."""
    freq, steps = int(options["train_freq"]), int(options["gradient_steps"])
    return freq, freq if steps == -1 else steps


#: the algorithms whose program can run with the environments on the device
ON_DEVICE_ALGORITHMS = ("ddpg", "td3")


def _check_on_device(choice: Any, algorithm: str) -> None:
    if not (isinstance(choice, bool) or choice == "auto"):
        raise OptionError(
            "invalid value", key="on_device", value=choice, accepted='"auto", true, false'
        )
    if choice is True and algorithm not in ON_DEVICE_ALGORITHMS:
        raise OptionError(
            f"batched-{algorithm} does not run on device",
            key="on_device",
            value=choice,
            accepted='"auto" or false (on device: batched-ddpg, batched-td3)',
        )


def _check_on_device_updates(merged: Mapping[str, Any]) -> None:
    """The on-device program does one gradient step per environment step: ``on_device =
    true`` with another ratio is refused (``"auto"`` then keeps the batch on the CPU loop)."""
    if merged["on_device"] is not True:
        return
    for key in ("train_freq", "gradient_steps"):
        if merged[key] != 1:
            raise OptionError(
                "the on-device program does one gradient step per environment step",
                key=key,
                value=merged[key],
                accepted='1 with on_device = true, or on_device = "auto" / false (the CPU loop)',
            )


def check_spaces(name: str, observation_space: Any, action_space: Any, task: str) -> None:
    """Refuse a task the compiled program cannot train on: it takes a flat observation vector
    (a 1-dimensional float ``Box``) and acts in a ``Box``. A ``Dict``, an image or any other
    observation space is refused here, before any training (the SB3 learners take them:
    ``MultiInputPolicy``, ``CnnPolicy``).

    :param name: the learner's name (``batched-ddpg``...), the refused key's value.
    :raises OptionError: with key ``name``, naming the space and what is accepted.
    """
    obs_shape = getattr(observation_space, "shape", None)
    flat = (
        type(observation_space).__name__ == "Box"
        and obs_shape is not None
        and len(obs_shape) == 1
        and getattr(observation_space.dtype, "kind", "") == "f"
    )
    if not flat:
        raise OptionError(
            f"takes a flat observation vector (a 1-dimensional float Box), but task {task}'s "
            f"observation space is {observation_space}",
            key="name",
            value=name,
            accepted="an SB3 learner for it (ddpg, td3, sac: MultiInputPolicy for a Dict, "
            "CnnPolicy for images)",
        )
    if type(action_space).__name__ != "Box":
        raise OptionError(
            f"acts only in Box action spaces, but task {task}'s action space is {action_space}",
            key="name",
            value=name,
            accepted="a Box action space, or an SB3 learner for it",
        )
