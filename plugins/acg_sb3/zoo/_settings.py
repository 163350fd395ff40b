"""The installed RL Zoo's entry for a learner and an env id, read (never imported) and
translated into ``[learner]`` options: :func:`zoo_settings` (see :mod:`acg_sb3.zoo`)."""

from __future__ import annotations

import copy
import difflib
import importlib.metadata
import importlib.util
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from acg_core.errors import OptionError

from ..algorithms import ALGORITHMS
from ..options import MANAGED, constructor_arguments
from ..policies import POLICIES
from ._literal import NotALiteral, Symbol, parse_literal

__all__ = ["INSTALL", "ZooSettings", "zoo_settings"]

#: what to install when the zoo is missing
INSTALL = "pip install 'acg[zoo]'"
_KEY = "hyperparams"
_VALUE = "zoo"
#: ``activation_fn=nn.<class>`` → the name ``policy_kwargs.activation_fn`` takes
_ACTIVATIONS = {
    "ReLU": "relu",
    "Tanh": "tanh",
    "ELU": "elu",
    "GELU": "gelu",
    "LeakyReLU": "leaky_relu",
}
_TORCH_NN = ("nn", "th.nn", "torch.nn")
#: policy keywords that name a class, and the keywords that belong to that class
_CLASS_KWARGS = {
    "optimizer_class": "optimizer_kwargs",
    "features_extractor_class": "features_extractor_kwargs",
}
_SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")
#: zoo keys ``acg`` does not take, and why
_NOT_TRANSLATED = {
    "frame_stack": "the zoo stacks frames on the vectorised env (VecFrameStack, after "
    "VecNormalize); acg has no such option, and gymnasium's FrameStackObservation stacks on a "
    "new first axis, which SB3's CnnPolicy does not take",
    "env_kwargs": "the env's constructor keywords belong in the gymnasium parametriser",
    "monitor_kwargs": "acg records episodes itself (no Monitor files)",
    "callback": "acg owns the training loop's callbacks",
    "vec_env_wrapper": "acg has no VecEnv wrappers but normalize",
    "replay_buffer_class": "a class cannot be given in TOML (HER: no goal-conditioned envs)",
    "replay_buffer_kwargs": "belongs to replay_buffer_class",
}


@dataclass(frozen=True)
class ZooSettings:
    """One zoo entry, translated.

    :param options: ``[learner]`` options (JSON values, as ``validate_options`` takes them).
    :param wrappers: the gymnasium parametriser's ``wrappers`` (dotted paths or one-key tables).
    :param n_timesteps: the zoo's training budget for the env, a suggestion (``None``: none).
    :param untranslated: ``"key = value: why"`` for each zoo key ``acg`` does not take.
    :param entry: the file's entry used: the env id, or ``"atari"``.
    """

    algorithm: str
    env_id: str
    options: Mapping[str, Any]
    wrappers: tuple[Any, ...] = ()
    n_timesteps: int | None = None
    untranslated: tuple[str, ...] = ()
    entry: str = ""
    version: str = ""
    file: str = ""

    @property
    def source(self) -> str:
        """``rl_zoo3 2.9.2 ppo.yml [CartPole-v1]``: where the settings came from."""
        return f"rl_zoo3 {self.version} {Path(self.file).name} [{self.entry}]"


@dataclass
class _Translation:
    options: dict[str, Any] = field(default_factory=dict)
    wrappers: tuple[Any, ...] = ()
    n_timesteps: int | None = None
    untranslated: list[str] = field(default_factory=list)

    def skip(self, key: str, value: Any, why: str) -> None:
        self.untranslated.append(f"{key} = {value!r}: {why}")


# -- the files --------------------------------------------------------------------------------
def _directory() -> Path:
    """The installed zoo's ``hyperparams`` folder, found without importing ``rl_zoo3``."""
    try:
        spec = importlib.util.find_spec("rl_zoo3")
        import yaml  # noqa: F401  (the zoo's own dependency; the extra brings it)
    except (ImportError, ValueError):
        spec = None
    locations = list(spec.submodule_search_locations or []) if spec else []
    if not locations:
        raise OptionError(
            "needs RL Zoo (the rl_zoo3 package), which is not installed",
            key=_KEY,
            value=_VALUE,
            accepted=f"install it: {INSTALL}",
        )
    return Path(locations[0]) / "hyperparams"


def _version() -> str:
    try:
        return importlib.metadata.version("rl_zoo3")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


@lru_cache(maxsize=16)
def _load(path: Path) -> dict[str, Any]:
    import yaml

    data = yaml.safe_load(path.read_text())
    return data if isinstance(data, dict) else {}


def _file(algorithm: str, directory: Path) -> Path:
    path = directory / f"{algorithm}.yml"
    if algorithm not in ALGORITHMS or not path.is_file():
        having = sorted(a for a in ALGORITHMS if (directory / f"{a}.yml").is_file())
        raise OptionError(
            f"RL Zoo ({directory}) has no settings for the learner {algorithm!r}",
            key=_KEY,
            value=_VALUE,
            accepted="the learners it has settings for: " + (", ".join(having) or "none"),
        )
    return path


def _is_atari(env_id: str) -> bool:
    import gymnasium

    spec = gymnasium.envs.registry.get(env_id)
    return spec is not None and "AtariEnv" in str(spec.entry_point)


def _entry(algorithm: str, env_id: str, path: Path, table: Mapping[str, Any]) -> str:
    if env_id in table:
        return env_id
    if "atari" in table and _is_atari(env_id):
        return "atari"
    ids = [k for k in table if k not in ("default", "atari")]
    near = difflib.get_close_matches(env_id, ids, n=5, cutoff=0.5)
    others = sorted(
        a for a in ALGORITHMS if a != algorithm and env_id in _load_if(path.parent / f"{a}.yml")
    )
    also = f"; {', '.join(others)} have settings for {env_id!r}" if others else ""
    raise OptionError(
        f"RL Zoo ({path.name}) has no {algorithm} settings for the env {env_id!r}{also}",
        key=_KEY,
        value=_VALUE,
        accepted=_ids_accepted(near, ids, path),
    )


def _ids_accepted(near: list[str], ids: list[str], path: Path) -> str:
    if near:
        return "the ids near it: " + ", ".join(near)
    if len(ids) <= 10:
        return "one of its ids (none is near it): " + ", ".join(ids)
    return f"one of its {len(ids)} ids (none is near it; see {path})"


def _load_if(path: Path) -> dict[str, Any]:
    return _load(path) if path.is_file() else {}


# -- the entry point --------------------------------------------------------------------------
def zoo_settings(algorithm: str, env_id: str, *, directory: Path | None = None) -> ZooSettings:
    """RL Zoo's settings for the learner ``algorithm`` (``ppo``...) on the gymnasium id
    ``env_id`` (``"module:EnvId"`` is looked up as ``EnvId``), translated.

    :param directory: a folder of zoo-format files (``ppo.yml``...) instead of the installed
        zoo's.
    :raises OptionError: naming ``hyperparams``: the zoo is not installed, has no file for the
        learner (naming those it has), or no entry for the env (naming the ids near it); or an
        entry's Python string is not a literal (refused, not evaluated).
    """
    root = _directory() if directory is None else Path(directory)
    path = _file(algorithm, root)
    table = _load(path)
    env = env_id.partition(":")[2] or env_id
    entry = _entry(algorithm, env, path, table)
    hyperparams = copy.deepcopy(table[entry])  # the loaded file is cached: never shared
    if not isinstance(hyperparams, Mapping):
        raise OptionError(
            f"{path}: the entry {entry!r} is not a table",
            key=_KEY,
            value=_VALUE,
            accepted="a zoo file of tables",
        )
    try:
        out = _translate(algorithm, hyperparams)
    except NotALiteral as exc:
        raise OptionError(
            f"{path} [{entry}]: {exc} (refused, not evaluated)",
            key=_KEY,
            value=_VALUE,
            accepted="a zoo file whose Python strings are literals or dict(...)",
        ) from None
    return ZooSettings(
        algorithm=algorithm,
        env_id=env_id,
        options=out.options,
        wrappers=out.wrappers,
        n_timesteps=out.n_timesteps,
        untranslated=tuple(out.untranslated),
        entry=entry,
        version=_version() if directory is None else "(files)",
        file=str(path),
    )


# -- the translation --------------------------------------------------------------------------
def _translate(algorithm: str, hyperparams: Mapping[str, Any]) -> _Translation:
    record = ALGORITHMS[algorithm]
    arguments = set(constructor_arguments(algorithm, "torch")) - set(MANAGED)
    out = _Translation()
    for key, value in hyperparams.items():
        if key == "n_timesteps":
            out.n_timesteps = int(value)
        elif key in _NOT_TRANSLATED:
            out.skip(key, value, _NOT_TRANSLATED[key])
        elif key == "env_wrapper":
            out.wrappers = _wrappers(value)
        elif key == "policy_kwargs":
            _policy_kwargs(value, out)
        elif key == "normalize":
            out.options["normalize"] = _normalize(value)
        elif key in ("noise_type", "noise_std"):
            if not record.action_noise:
                out.skip(key, value, f"{algorithm} takes no action noise")
            elif value is not None:
                out.options[key] = value.strip() if isinstance(value, str) else value
        elif key == "n_envs":
            out.options["n_envs"] = int(value)
        elif key in _SCHEDULED:
            _scheduled(key, value, out)
        elif key == "policy":
            if value in POLICIES:
                out.options[key] = value
            else:
                out.skip(key, value, "acg builds " + ", ".join(POLICIES) + " only")
        elif key in arguments:
            out.options[key] = value
        else:
            out.skip(key, value, f"not an option of acg's {algorithm}")
    return out


def _scheduled(key: str, value: Any, out: _Translation) -> None:
    if isinstance(value, str):
        kind, _, start = value.partition("_")
        if kind == "lin" and _positive_text(start):
            out.options[key] = value
        else:
            out.skip(key, value, 'acg takes a number or "lin_<x>" only')
    elif isinstance(value, (int, float)) and value < 0:
        out.skip(key, value, "the zoo ignores a negative value (SB3's default applies)")
    else:
        out.options[key] = value


def _positive_text(text: str) -> bool:
    try:
        return math.isfinite(float(text)) and float(text) > 0
    except ValueError:
        return False


def _wrappers(value: Any) -> tuple[Any, ...]:
    entries = value if isinstance(value, list) else [value]
    return tuple(dict(e) if isinstance(e, Mapping) else e for e in entries if e is not None)


def _normalize(value: Any) -> bool | dict[str, Any]:
    if isinstance(value, str):
        value = parse_literal(value)
    if isinstance(value, Mapping):
        return {str(k): v for k, v in value.items()}
    return bool(value)


def _policy_kwargs(value: Any, out: _Translation) -> None:
    parsed = parse_literal(value) if isinstance(value, str) else value
    if not isinstance(parsed, Mapping):
        raise NotALiteral(f"policy_kwargs is not a table: {value!r}")
    kwargs: dict[str, Any] = {}
    dropped = set()
    for key, item in parsed.items():
        name = f"policy_kwargs.{key}"
        if key in _CLASS_KWARGS:
            out.skip(name, str(item), "a class cannot be given in TOML")
            dropped.add(_CLASS_KWARGS[key])
        elif key == "activation_fn" and _activation(item) is not None:
            kwargs[key] = _activation(item)
        elif _has_symbol(item):
            out.skip(name, str(item), "names a Python object acg cannot take")
        else:
            kwargs[key] = item
    for key in sorted(dropped & set(kwargs)):
        owner = next(c for c, k in _CLASS_KWARGS.items() if k == key)
        out.skip(f"policy_kwargs.{key}", kwargs.pop(key), f"belongs to {owner}, not translated")
    out.options["policy_kwargs"] = kwargs


def _activation(item: Any) -> str | None:
    if not isinstance(item, Symbol):
        return None
    module, _, name = item.rpartition(".")
    return _ACTIVATIONS.get(name) if module in _TORCH_NN else None


def _has_symbol(item: Any) -> bool:
    if isinstance(item, Symbol):
        return True
    if isinstance(item, Mapping):
        return any(_has_symbol(v) for v in item.values())
    if isinstance(item, list):
        return any(_has_symbol(v) for v in item)
    return False
