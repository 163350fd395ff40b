"""``batched-ddpg``/``-td3``/``-sac`` policy files: one ``.npz`` of arrays and a JSON header,
no pickle.

A policy file holds a member's whole training state (actor, critics, their targets, the Adam
states and SAC's entropy coefficient) so that transfer continues exactly where the prior
stopped, and a header (:class:`PolicyHeader`) saying what the arrays are: which algorithm
(``ddpg``, ``td3``, ``sac``; a header without one is DDPG's, or TD3's when the file holds a
second critic, as files written before SAC were). Opened with ``allow_pickle=False``: a file
from someone else cannot run code (``docs/security.md``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

__all__ = ["FORMAT", "POLICY_SUFFIX", "PolicyHeader", "read_policy", "write_policy"]

FORMAT = "acg.batched-ddpg/1"
POLICY_SUFFIX = ".npz"
_HEADER = "__header__"


@dataclass(frozen=True)
class PolicyHeader:
    """What a policy file's arrays are: the format, the networks' shapes, the task."""

    obs_dim: int
    act_dim: int
    net_arch: tuple[int, ...]
    action_low: tuple[float, ...]
    action_high: tuple[float, ...]
    task: Mapping[str, float]
    format: str = FORMAT
    #: the learner that wrote it: ``ddpg``, ``td3`` or ``sac``
    algorithm: str = "ddpg"

    def to_json(self) -> dict[str, Any]:
        data = asdict(self)
        data["net_arch"] = list(self.net_arch)
        data["action_low"], data["action_high"] = list(self.action_low), list(self.action_high)
        data["task"] = dict(self.task)
        return data

    @classmethod
    def from_json(cls, data: Mapping[str, Any], path: str) -> PolicyHeader:
        if data.get("format") != FORMAT:
            raise ValueError(
                f"{path}: not a batched-ddpg policy (format {data.get('format')!r}, "
                f"accepted: {FORMAT!r})"
            )
        return cls(
            obs_dim=int(data["obs_dim"]),
            act_dim=int(data["act_dim"]),
            net_arch=tuple(int(n) for n in data["net_arch"]),
            action_low=tuple(float(v) for v in data["action_low"]),
            action_high=tuple(float(v) for v in data["action_high"]),
            task={str(k): float(v) for k, v in dict(data["task"]).items()},
            algorithm=str(data.get("algorithm", "ddpg")),
        )


def write_policy(path: str, arrays: Mapping[str, np.ndarray], header: PolicyHeader) -> str:
    """Write ``arrays`` and ``header`` to ``path`` (``.npz`` added when missing); the path."""
    path = path if path.endswith(POLICY_SUFFIX) else path + POLICY_SUFFIX
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    text = json.dumps(header.to_json(), sort_keys=True).encode()
    payload = {**arrays, _HEADER: np.frombuffer(text, dtype=np.uint8)}
    with open(path, "wb") as f:
        np.savez(f, **payload)  # type: ignore[arg-type]
    return path


def read_policy(path: str) -> tuple[dict[str, np.ndarray], PolicyHeader]:
    """The arrays and header of a policy file.

    :raises ValueError: naming the file when it is not a ``batched-ddpg`` policy.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable .npz policy ({exc})") from None
    raw = arrays.pop(_HEADER, None)
    if raw is None:
        raise ValueError(f"{path}: no header; not a batched-ddpg policy")
    data = json.loads(raw.tobytes().decode())
    if "algorithm" not in data and any(k.startswith(".critic2[") for k in arrays):
        data["algorithm"] = "td3"  # written before headers named their algorithm
    return arrays, PolicyHeader.from_json(data, path)
