"""Vectorised and normalised training: ``n_envs``, ``vec_env`` and ``normalize`` (docs/learners.md,
"Vectorised and normalised training").

* ``n_envs = 1`` and ``normalize = false`` (the defaults): the algorithm gets the task's one
  ``gymnasium.Env`` and wraps it itself (``Monitor``, ``DummyVecEnv``), exactly as before these
  options existed.
* otherwise the training environment is built here, as SB3's ``make_vec_env`` builds it: each of
  the ``n_envs`` environments from the task's factory, wrapped in ``Monitor``, in a
  ``DummyVecEnv`` (``vec_env = "dummy"``, one process) or a ``SubprocVecEnv``
  (``vec_env = "subproc"``, one process per environment, started by ``forkserver`` -- ``spawn``
  where that is missing -- never ``fork``, since torch is loaded), then in SB3's
  ``VecNormalize`` when ``normalize`` is set. SB3 seeds environment ``i`` with
  ``seed + i`` at its first reset (``VecEnv.seed``, from the attempt's seed).

VecNormalize's statistics travel inside the policy zip, as member :data:`STATS_MEMBER`: JSON
(no pickle) holding the options that change what the policy sees (``norm_obs``, ``clip_obs``,
``epsilon``) with the others, and every running mean, variance and count as plain numbers. The
policy's SHA-256, which the run store records, covers them. :func:`load_statistics` reads them
as untrusted input: its size bounded before it is decompressed, every array's shape that of
the new model's own statistics, every number finite, variances >= 0, counts > 0; anything
else is a ``ValueError`` naming the file, on one line.
"""

from __future__ import annotations

import functools
import json
import math
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = [
    "NORMALIZE_DEFAULTS",
    "STATS_MEMBER",
    "TrainingEnv",
    "check_normalize",
    "freeze",
    "load_statistics",
    "make_training_env",
    "normalize_settings",
    "read_statistics",
    "save_statistics",
    "statistics_limit",
    "vec_normalize",
]

#: the policy zip's member holding the VecNormalize statistics
STATS_MEMBER = "acg_vecnormalize.json"
_FORMAT = "acg-vecnormalize/1"
#: VecNormalize's own defaults; ``gamma`` defaults to the learner's ``gamma`` (as RL Zoo does)
NORMALIZE_DEFAULTS: dict[str, Any] = {
    "norm_obs": True,
    "norm_reward": True,
    "clip_obs": 10.0,
    "clip_reward": 10.0,
    "gamma": 0.99,
    "epsilon": 1e-8,
}
#: the options that change the observations the policy sees: a prior's must be the learner's
_OBSERVATION_OPTIONS = ("norm_obs", "clip_obs", "epsilon")


def normalize_settings(options: Mapping[str, Any]) -> dict[str, Any] | None:
    """VecNormalize's keyword arguments for validated learner ``options``, or ``None`` when
    ``normalize`` is false."""
    given = options.get("normalize", False)
    if given is False:
        return None
    settings = dict(NORMALIZE_DEFAULTS)
    if "gamma" in options:
        settings["gamma"] = float(options["gamma"])
    if isinstance(given, Mapping):
        settings.update(given)
    for key in ("clip_obs", "clip_reward", "gamma", "epsilon"):
        settings[key] = float(settings[key])
    return settings


@dataclass
class TrainingEnv:
    """What :func:`make_training_env` built: ``env`` goes to the algorithm; ``first`` is the
    first environment when it lives in this process (a curriculum's hooks are called on it),
    else ``None``."""

    env: Any
    first: Any

    def close(self) -> None:
        self.env.close()


def _monitored(make_env: Any) -> Any:
    from stable_baselines3.common.monitor import Monitor

    return Monitor(make_env())


def _same(env: Any) -> Any:
    from stable_baselines3.common.monitor import Monitor

    return Monitor(env)


def _start_method() -> str:
    import multiprocessing

    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


def make_training_env(
    make_env: Any, options: Mapping[str, Any], *, n_envs: int | None = None
) -> TrainingEnv:
    """The training environment of an attempt (the module docstring). ``n_envs`` overrides
    the option (screening and ``policy()`` build one environment: they never step it)."""
    n = int(options.get("n_envs", 1)) if n_envs is None else n_envs
    settings = normalize_settings(options)
    if n == 1 and settings is None:
        env = make_env()
        return TrainingEnv(env, env)
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    first = None
    if n == 1 or options.get("vec_env", "dummy") == "dummy":
        envs = [make_env() for _ in range(n)]
        first = envs[0]
        venv: Any = DummyVecEnv([functools.partial(_same, e) for e in envs])
    else:
        fns: list[Any] = [functools.partial(_monitored, make_env) for _ in range(n)]
        venv = SubprocVecEnv(fns, start_method=_start_method())
    if settings is not None:
        venv = vec_normalize(venv, settings)
    return TrainingEnv(venv, first)


def vec_normalize(venv: Any, settings: Mapping[str, Any]) -> Any:
    """``venv`` in SB3's ``VecNormalize`` with ``settings``; a ``Dict`` observation is
    normalised key by key, over its ``Box`` entries that are not images."""
    import gymnasium
    from stable_baselines3.common.preprocessing import is_image_space
    from stable_baselines3.common.vec_env import VecNormalize

    keys = None
    space = venv.observation_space
    if isinstance(space, gymnasium.spaces.Dict):
        keys = [
            k
            for k, s in space.spaces.items()
            if isinstance(s, gymnasium.spaces.Box) and not is_image_space(s)
        ]
    return VecNormalize(venv, norm_obs_keys=keys, **settings)


def freeze(model: Any) -> None:
    """Use ``model``'s statistics as they are: no more updates, raw rewards (evaluation,
    screening, ``policy()``)."""
    norm = model.get_vec_normalize_env()
    if norm is not None:
        norm.training = False
        norm.norm_reward = False


# -- the statistics in the policy zip ------------------------------------------------------
def _rms(rms: Any) -> dict[str, Any]:
    import numpy as np

    return {
        "mean": np.asarray(rms.mean, dtype=np.float64).tolist(),
        "var": np.asarray(rms.var, dtype=np.float64).tolist(),
        "count": float(rms.count),
    }


def _observation_stats(norm: Any) -> dict[str, Any]:
    obs_rms = getattr(norm, "obs_rms", None) if norm.norm_obs else None
    if obs_rms is None:
        return {}
    if isinstance(obs_rms, dict):
        return {k: _rms(v) for k, v in obs_rms.items()}
    return {"": _rms(obs_rms)}


def save_statistics(norm: Any, policy: str) -> None:
    """Append ``norm``'s statistics and options to the (saved) ``policy`` zip."""
    record = {
        "format": _FORMAT,
        "options": {k: getattr(norm, k) for k in NORMALIZE_DEFAULTS},
        "obs_rms": _observation_stats(norm),
        "ret_rms": _rms(norm.ret_rms),
    }
    with zipfile.ZipFile(policy, "a") as archive:
        archive.writestr(STATS_MEMBER, json.dumps(record))


def read_statistics(policy: str, limit: int = 1 << 26) -> dict[str, Any] | None:
    """The statistics record of ``policy`` (parsed JSON, not yet checked), or ``None`` when
    the zip has no such member.

    :raises ValueError: for a member larger than ``limit`` bytes or one that is not JSON.
    """
    try:
        with zipfile.ZipFile(policy) as archive:
            if STATS_MEMBER not in archive.namelist():
                return None
            size = archive.getinfo(STATS_MEMBER).file_size
            if size > limit:
                raise ValueError(
                    f"prior policy {policy!r}: {STATS_MEMBER} declares {size} bytes, more than "
                    f"the {limit} its observation space needs; refused"
                )
            text = archive.read(STATS_MEMBER).decode("utf-8")
        record = json.loads(text)
    except (zipfile.BadZipFile, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(
            f"prior policy {policy!r}: {STATS_MEMBER} is not readable JSON ({exc})"
        ) from None
    if not isinstance(record, dict):
        raise ValueError(f"prior policy {policy!r}: {STATS_MEMBER} is not a JSON object")
    return record


def _bad(policy: str, what: str) -> ValueError:
    return ValueError(f"prior policy {policy!r}: VecNormalize statistics refused: {what}")


def _array(policy: str, where: str, value: Any, shape: tuple[int, ...], low: float) -> Any:
    import numpy as np

    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise _bad(policy, f"{where} is not an array of numbers") from None
    if array.shape != tuple(shape):
        raise _bad(policy, f"{where} has shape {list(array.shape)}, the task needs {list(shape)}")
    if not np.all(np.isfinite(array)) or np.any(array < low):
        raise _bad(policy, f"{where} holds a non-finite number or one below {low}")
    return array


def _load_rms(policy: str, where: str, record: Any, rms: Any) -> None:
    if not isinstance(record, dict) or set(record) != {"mean", "var", "count"}:
        raise _bad(policy, f"{where} is not a record of mean, var and count")
    shape = tuple(rms.mean.shape)
    mean = _array(policy, f"{where}.mean", record["mean"], shape, -math.inf)
    var = _array(policy, f"{where}.var", record["var"], shape, 0.0)
    count = record["count"]
    if not isinstance(count, (int, float)) or isinstance(count, bool) or not 0 < count < math.inf:
        raise _bad(policy, f"{where}.count is {count!r:.40}; accepted: a finite number > 0")
    rms.mean, rms.var, rms.count = mean, var, float(count)


def _check_options(policy: str, record: Mapping[str, Any], norm: Any) -> None:
    stored = record.get("options")
    if not isinstance(stored, dict):
        raise _bad(policy, "no options record")
    for key in _OBSERVATION_OPTIONS:
        if stored.get(key) != getattr(norm, key):
            raise ValueError(
                f"prior policy {policy!r} was trained with normalize.{key} = "
                f"{stored.get(key)!r:.40}, this learner has {getattr(norm, key)!r}; the policy "
                "needs the observations it was trained on (set the same value)"
            )


def statistics_limit(norm: Any) -> int:
    """The most bytes a statistics member for ``norm``'s shapes can need."""
    stats = _observation_stats(norm)
    numbers = sum(2 * len(_flat(s["mean"])) + 1 for s in stats.values()) + 3
    return 4096 + 64 * len(stats) + 40 * numbers


def _flat(value: Any) -> list[Any]:
    import numpy as np

    return list(np.asarray(value).reshape(-1))


def load_statistics(model: Any, policy: str) -> None:
    """Start ``model``'s VecNormalize from the statistics in the prior ``policy``.

    :raises ValueError: when one of the two has statistics and the other none (a prior saved
        with ``normalize`` loaded by a learner without it, or the reverse), when the options
        that shape the observations differ, or when the statistics are malformed.
    """
    norm = model.get_vec_normalize_env()
    record = read_statistics(policy, statistics_limit(norm) if norm is not None else 1 << 16)
    if norm is None:
        if record is not None:
            raise ValueError(
                f"prior policy {policy!r} was trained with normalize = true (its zip holds "
                f"{STATS_MEMBER}); this learner has normalize = false: set normalize as the "
                "prior's learner had it"
            )
        return
    if record is None:
        raise ValueError(
            f"prior policy {policy!r} holds no VecNormalize statistics (trained with "
            "normalize = false); this learner has normalize set: set normalize = false, or "
            "start from a prior trained with it"
        )
    if record.get("format") != _FORMAT:
        raise _bad(policy, f"format {str(record.get('format'))[:40]!r}; accepted: {_FORMAT!r}")
    _check_options(policy, record, norm)
    stored = record.get("obs_rms")
    obs_rms = getattr(norm, "obs_rms", None) if norm.norm_obs else None
    mine = {} if obs_rms is None else obs_rms if isinstance(obs_rms, dict) else {"": obs_rms}
    if not isinstance(stored, dict) or set(stored) != set(mine):
        found = sorted(stored) if isinstance(stored, dict) else stored
        raise _bad(policy, f"obs_rms keys {str(found)[:60]}, the task needs {sorted(mine)}")
    for key, rms in mine.items():
        _load_rms(policy, f"obs_rms[{key!r}]" if key else "obs_rms", stored[key], rms)
    _load_rms(policy, "ret_rms", record.get("ret_rms"), norm.ret_rms)


def check_normalize(options: Mapping[str, Any], observation_space: Any, task: str) -> None:
    """Refuse ``normalize`` (with ``norm_obs``) for an observation space VecNormalize cannot
    normalise: anything but a ``Box`` or a ``Dict``, or an image (its policy normalises
    images itself).

    :raises OptionError: on ``normalize``, naming the task's space.
    """
    import gymnasium

    from acg_core.errors import OptionError

    settings = normalize_settings(options)
    if settings is None or not settings["norm_obs"]:
        return
    ok = isinstance(observation_space, gymnasium.spaces.Dict)
    if isinstance(observation_space, gymnasium.spaces.Box):
        from stable_baselines3.common.preprocessing import is_image_space

        ok = not is_image_space(observation_space)
    if not ok:
        raise OptionError(
            f"VecNormalize normalises Box (not image) and Dict observations, but task {task}'s "
            f"observation space is {observation_space}",
            key="normalize",
            value=options["normalize"],
            accepted="false, or { norm_obs = false } to normalise rewards only",
        )
