"""The two backends behind the learners: Stable-Baselines3 (PyTorch) and SBX (JAX).

Everything here runs in the worker process and imports its backend lazily, so that
``import acg_sb3`` (done by the plugin manager in the main process) never imports torch or JAX.
The two backends share SB3's algorithm API; they differ in how threads are limited and in how a
prior's networks are copied into a new model (:func:`load_prior_networks`).
"""

from __future__ import annotations

import json
import os
import zipfile
from typing import Any

from acg_core.errors import OptionError

from .algorithms import algorithm as algorithm_record

#: the first stable-baselines3 whose ``load`` has ``deserialization_mode="safe"``
SAFE_LOAD_SB3 = "2.10"

__all__ = [
    "SAFE_LOAD_SB3",
    "algorithm_class",
    "check_jax",
    "check_spaces",
    "jax_available",
    "jax_loads_safely",
    "limit_threads",
    "load_prior_networks",
    "make_action_noise",
    "read_spaces",
    "read_tensors",
    "space_record",
]


def jax_available() -> bool:
    """True when SBX and JAX can be imported (the optional extra ``acg[jax]``)."""
    import importlib.util

    try:
        return all(importlib.util.find_spec(m) is not None for m in ("sbx", "jax", "flax"))
    except (ImportError, ValueError):  # a module set to None in sys.modules, a broken install
        return False


def jax_loads_safely() -> bool:
    """True when this stable-baselines3 can open an SBX zip through its restricted unpickler
    (``deserialization_mode="safe"``, SB3 >= :data:`SAFE_LOAD_SB3`): what ``backend = "jax"``
    needs to load a prior (transfer, ``evaluate``, ``policy``). Imports stable-baselines3
    (and so torch)."""
    import inspect

    from stable_baselines3.common.base_class import BaseAlgorithm

    return "deserialization_mode" in inspect.signature(BaseAlgorithm.load).parameters


def _installed(package: str) -> str:
    from importlib import metadata

    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "not installed"


def check_jax(*, transfers: bool) -> None:
    """Refuse ``backend = "jax"`` where the installed libraries cannot serve it: without SBX
    and JAX nothing runs; with a stable-baselines3 older than :data:`SAFE_LOAD_SB3` an attempt
    learns from scratch but no prior can be opened safely (:func:`jax_loads_safely`), so a
    command that ``transfers`` (Algorithm 1, the direct baseline, ``acg train``) would fail
    every transfer: it is refused before it starts.

    :raises OptionError: on ``backend``, naming the version needed and what is accepted.
    """
    if not jax_available():
        raise OptionError(
            "needs SBX and JAX (pip install 'acg[jax]'), which are not installed",
            key="backend",
            value="jax",
            accepted="'torch', or 'jax' once sbx-rl, jax and flax are installed",
        )
    if transfers and not jax_loads_safely():
        raise OptionError(
            f"transfer needs stable-baselines3 >= {SAFE_LOAD_SB3} to open an SBX prior safely "
            f"(deserialization_mode='safe'; installed: {_installed('stable-baselines3')})",
            key="backend",
            value="jax",
            accepted=f"'torch', or 'jax' with stable-baselines3 >= {SAFE_LOAD_SB3}; "
            "without it only acg baseline scratch and the curriculum methods run on 'jax'",
        )


def limit_threads(threads: int, backend: str) -> None:
    """Limit torch, BLAS and (before JAX is first imported) XLA to ``threads`` threads.

    Attempts run one per worker process, so more than one thread per worker only makes the
    workers compete for the same cores.
    """
    n = str(threads)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = n
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(threads)
    except ImportError:  # pragma: no cover - threadpoolctl comes with scikit-learn and numpy users
        pass
    if backend == "torch":
        import torch

        if torch.get_num_threads() != threads:
            torch.set_num_threads(threads)
    else:
        flags = os.environ.get("XLA_FLAGS", "")
        if "intra_op_parallelism_threads" not in flags:
            extra = "--xla_cpu_multi_thread_eigen=false" if threads == 1 else ""
            os.environ["XLA_FLAGS"] = f"{flags} {extra} intra_op_parallelism_threads={n}".strip()
        os.environ.setdefault("JAX_PLATFORMS", "cpu")


def algorithm_class(algorithm: str, backend: str) -> type:
    """The SB3 (``torch``) or SBX (``jax``) class of ``algorithm`` (a name of the table in
    :mod:`acg_sb3.algorithms`: ``ddpg``, ``td3``, ``sac``, ``ppo``, ``a2c``, ``dqn``).

    :raises ValueError: for ``jax`` and an algorithm SBX does not offer (A2C).
    """
    record = algorithm_record(algorithm)
    name = record.class_name
    if backend == "torch":
        import stable_baselines3

        return getattr(stable_baselines3, name)
    try:
        import sbx
    except ImportError as exc:
        raise ImportError(
            "backend = 'jax' needs SBX: pip install 'acg[jax]' (sbx-rl and jax)"
        ) from exc
    if record.sbx_states is None:
        raise ValueError(f"SBX offers no {name}: use backend = 'torch' for {algorithm}")
    return getattr(sbx, name)


def make_action_noise(std: float, kind: str, action_dim: int) -> Any:
    """Exploration noise on the normalised action ([-1, 1]); ``None`` when ``std`` is 0.

    SB3 adds the noise to the scaled action, so ``std`` is a fraction of the half range.
    """
    if std <= 0:
        return None
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    mean, sigma = np.zeros(action_dim), std * np.ones(action_dim)
    if kind == "normal":
        return NormalActionNoise(mean, sigma)
    return OrnsteinUhlenbeckActionNoise(mean, sigma)


def read_spaces(path: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """The observation and action space records of an SB3/SBX policy zip, read from its
    ``data`` JSON without unpickling anything (SB3 also keeps each space's cloudpickle there,
    base64-encoded under ``:serialized:``; that field is never decoded)."""
    if not os.path.exists(path):
        raise FileNotFoundError(f"prior policy {path!r} does not exist")
    if not zipfile.is_zipfile(path):
        raise ValueError(f"prior policy {path!r} is not an SB3 zip file")
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data").decode())
    except (KeyError, ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"prior policy {path!r} has no readable data record ({exc})") from None
    spaces: list[dict[str, Any]] = []
    for key in _SPACE_KEYS:
        record = data.get(key) if isinstance(data, dict) else None
        if not isinstance(record, dict):
            raise ValueError(f"prior policy {path!r} records no {key}")
        spaces.append(record)
    return spaces[0], spaces[1]


_SPACE_KEYS = ("observation_space", "action_space")


def space_record(space: Any) -> dict[str, Any]:
    """The fields of SB3's JSON record of ``space`` that :func:`check_spaces` compares: the
    class, shape, dtype and, for a ``Box``, the bounds as SB3 writes them (``str`` of the
    array); for a ``Dict`` (no shape, no dtype) its sub-spaces as SB3 writes them (``str`` of
    the key -> space mapping: every key, class, bounds, shape and dtype)."""
    shape = space.shape
    record: dict[str, Any] = {
        ":type:": str(type(space)),
        "_shape": list(shape) if shape is not None else None,
    }
    if isinstance(getattr(space, "spaces", None), dict):
        record["spaces"] = str(space.spaces)
    if getattr(space, "dtype", None) is not None:
        record["dtype"] = str(space.dtype)
    for bound in ("low", "high"):
        if hasattr(space, bound):
            record[bound] = str(getattr(space, bound))
    return record


def _one_line(text: Any, limit: int = 60) -> str:
    """SB3's ``str`` of a bound array (an image's runs over many lines) on one short line."""
    flat = " ".join(str(text).split())
    return flat if len(flat) <= limit else flat[: limit - 3] + "..."


def _describe(record: dict[str, Any]) -> str:
    kind = str(record.get(":type:", "?")).rsplit(".", 1)[-1].rstrip("'>")
    shape = record.get("_shape")
    if "spaces" in record:
        return f"{kind}({record['spaces']})"
    fields = [f"shape {tuple(shape) if isinstance(shape, list) else shape}"]
    fields += [f"{k} {_one_line(record[k])}" for k in ("dtype", "low", "high") if k in record]
    return f"{kind}({', '.join(fields)})"


def check_spaces(path: str, observation_space: Any, action_space: Any) -> None:
    """Raise ``ValueError`` naming both spaces when the prior's spaces differ from the task's.

    The task's observation space is compared as SB3 stores it (image ``Box`` es channels
    first: :func:`acg_sb3.policies.stored_observation_space`)."""
    from .policies import stored_observation_space

    prior_obs, prior_act = read_spaces(path)
    for what, prior, task in (
        ("observation", prior_obs, stored_observation_space(observation_space)),
        ("action", prior_act, action_space),
    ):
        wanted = space_record(task)
        found = {k: prior.get(k) for k in wanted}
        if found != wanted:
            raise ValueError(
                f"the prior policy {path!r} was trained with {what} space {_describe(found)}, "
                f"but this task's {what} space is {_describe(wanted)}; transfer needs the same "
                "spaces (same simulator family and observation layout)"
            )


def read_tensors(path: str) -> dict[str, Any]:
    """Every ``.pth`` member of a policy zip (state dicts and SAC's ``log_ent_coef``), each
    read by ``torch.load(weights_only=True)``: tensors and plain containers only, no code."""
    import io

    import torch

    out: dict[str, Any] = {}
    with zipfile.ZipFile(path) as archive:
        for name in archive.namelist():
            if name.endswith(".pth"):
                buffer = io.BytesIO(archive.read(name))
                out[name[: -len(".pth")]] = torch.load(
                    buffer, map_location="cpu", weights_only=True
                )
    return out


def load_prior_networks(model: Any, path: str, backend: str, algorithm: str) -> None:
    """Copy every network of the prior at ``path`` into ``model`` (the ``networks`` of
    ``algorithm``'s record): actor, critic and their target networks, their optimiser states
    and, for SAC, the entropy coefficient; PPO/A2C's policy and value networks and optimiser;
    DQN's Q-network and its target.

    The model keeps its own (configured) hyperparameters; only learned state is copied.
    :raises ValueError: when the networks' shapes differ (a different ``net_arch``).
    """
    if backend == "torch":
        _load_torch(model, path)
    else:
        states = algorithm_record(algorithm).sbx_states
        _load_jax(model, path, states or ())


def _load_torch(model: Any, path: str) -> None:
    import torch

    tensors = read_tensors(path)
    variables = tensors.pop("pytorch_variables", None)
    try:
        model.set_parameters(tensors, exact_match=True, device="cpu")
    except (RuntimeError, ValueError, KeyError, TypeError) as exc:
        raise ValueError(
            f"the prior policy {path!r} does not fit this learner's networks "
            "(same algorithm, backend and policy_kwargs.net_arch needed): "
            f"{(str(exc).splitlines() or [type(exc).__name__])[0]}"
        ) from None
    # set_parameters loads state dicts only; SAC's log entropy coefficient is a plain tensor.
    log_ent = variables.get("log_ent_coef") if isinstance(variables, dict) else None
    if log_ent is not None and getattr(model, "log_ent_coef", None) is not None:
        with torch.no_grad():
            model.log_ent_coef.copy_(log_ent)


def _load_jax(model: Any, path: str, states: tuple[str, ...]) -> None:
    """SBX keeps its networks' train states pickled in the zip's ``data`` record, so they are
    read only through SB3's restricted unpickler (``deserialization_mode="safe"``, SB3 >= 2.10,
    an allowlist of SBX, JAX and optax types); with an older SB3 a prior is refused rather than
    unpickled freely."""
    import jax

    if not jax_loads_safely():
        raise ValueError(
            f"the prior policy {path!r} cannot be opened safely: backend = 'jax' transfer needs "
            f"stable-baselines3 >= {SAFE_LOAD_SB3} (its deserialization_mode='safe'); upgrade it"
        )
    try:
        prior = type(model).load(path, device="cpu", deserialization_mode="safe")
    except Exception as exc:  # a torch zip, or another algorithm's, fails deep inside SBX
        raise ValueError(
            f"the prior policy {path!r} cannot be loaded by {type(model).__name__} of SBX "
            f"(a prior must come from the same algorithm and backend): {exc}"
        ) from None
    for name in states:
        new, old = getattr(model.policy, name), getattr(prior.policy, name)

        def shapes(s: Any) -> Any:
            return jax.tree_util.tree_map(lambda x: getattr(x, "shape", None), s.params)

        if shapes(new) != shapes(old):
            raise ValueError(
                f"the prior policy {path!r} does not fit this learner's networks ({name}: "
                "same algorithm and policy_kwargs.net_arch needed)"
            )
        setattr(model.policy, name, old)
    if getattr(prior, "ent_coef_state", None) is not None and hasattr(model, "ent_coef_state"):
        model.ent_coef_state = prior.ent_coef_state
