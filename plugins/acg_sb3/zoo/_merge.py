"""A zoo entry's options merged with the user's ``[learner]`` keys and the defaults, each
resolved key with its source (``zoo``, ``user``, ``default``), and the lines ``acg config check
--show`` prints."""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from ..options import ACG_OPTIONS, ALGORITHM_DEFAULTS
from ._settings import ZooSettings

__all__ = ["SB3_DEFAULTS", "ResolvedOption", "merge", "show_lines", "zoo_defaults"]

#: SB3's own constructor defaults where ``acg``'s differ (``ALGORITHM_DEFAULTS``): what the zoo's
#: runs used for a key its entry leaves out (``tests/sb3/test_zoo.py`` checks them against the
#: installed SB3). ``policy_kwargs = {}`` leaves the network to SB3's policy (PPO/A2C/DQN
#: [64, 64], TD3/DDPG [400, 300], SAC [256, 256]).
_OFF_POLICY = {"buffer_size": 1_000_000, "learning_starts": 100, "batch_size": 256}
SB3_DEFAULTS: dict[str, dict[str, Any]] = {
    "ddpg": {"learning_rate": 1e-3, **_OFF_POLICY, "policy_kwargs": {}},
    "td3": {"learning_rate": 1e-3, **_OFF_POLICY, "policy_kwargs": {}},
    "sac": {"learning_rate": 3e-4, **_OFF_POLICY, "policy_kwargs": {}},
    "ppo": {"policy_kwargs": {}},
    "a2c": {"policy_kwargs": {}},
    "dqn": {"buffer_size": 1_000_000, "policy_kwargs": {}},
}


@dataclass(frozen=True)
class ResolvedOption:
    """One learner option as resolved: its value and where it came from."""

    key: str
    value: Any
    source: Literal["zoo", "user", "default"]


def zoo_defaults(algorithm: str) -> dict[str, Any]:
    """The values of the keys a zoo entry leaves out: ``acg``'s own options' defaults, and
    SB3's constructor defaults where ``acg``'s differ (:data:`SB3_DEFAULTS`), since the zoo
    tuned its entries over SB3's."""
    defaults = {**ACG_OPTIONS, **ALGORITHM_DEFAULTS[algorithm]}
    return copy.deepcopy({**defaults, **SB3_DEFAULTS[algorithm]})


def merge(
    user_options: Mapping[str, Any], zoo: ZooSettings, defaults: Mapping[str, Any]
) -> tuple[dict[str, Any], list[ResolvedOption]]:
    """``defaults`` overlaid by the zoo's options, overlaid by the user's (each key whole: a
    user's ``policy_kwargs`` replaces the zoo's table); and every resolved key, in key order,
    with its source."""
    merged: dict[str, Any] = {}
    sources: dict[str, Literal["zoo", "user", "default"]] = {}
    layers: tuple[tuple[Literal["zoo", "user", "default"], Mapping[str, Any]], ...] = (
        ("default", defaults),
        ("zoo", zoo.options),
        ("user", user_options),
    )
    for source, layer in layers:
        for key, value in layer.items():
            merged[key] = copy.deepcopy(value)  # the result is the caller's to change
            sources[key] = source
    return merged, [ResolvedOption(k, merged[k], sources[k]) for k in sorted(merged)]


def show_lines(
    resolved: list[ResolvedOption], zoo: ZooSettings, *, own_wrappers: bool = False
) -> list[str]:
    """The lines ``acg config check --show`` prints: each option with its source, the zoo's
    wrappers (``own_wrappers``: the parametriser's own ``wrappers`` replace them) and suggested
    budget, and what was not translated."""
    width = max((len(r.key) for r in resolved), default=0)
    lines = [f"learner options ({zoo.algorithm}, from {zoo.source}):"]
    lines += [f"  {r.key:<{width}} = {_toml(r.value)}  ({r.source})" for r in resolved]
    if zoo.wrappers:
        used = "not used: the parametriser's own wrappers are given" if own_wrappers else "zoo"
        lines.append(f"  wrappers = {_toml(list(zoo.wrappers))}  ({used})")
    if zoo.n_timesteps is not None:
        lines.append(f"  zoo's suggested budget: {zoo.n_timesteps:,} timesteps (not applied)")
    lines += [f"  not translated: {u}" for u in zoo.untranslated]
    return lines


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, Mapping):
        inner = ", ".join(f"{_toml_key(k)} = {_toml(v)}" for k, v in value.items())
        return "{ " + inner + " }" if inner else "{}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def _toml_key(key: Any) -> str:
    text = str(key)
    bare = text and all(c.isalnum() or c in "_-" for c in text)
    return text if bare else _toml(text)
