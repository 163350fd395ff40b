"""``batched-ddpg``/``-td3``/``-sac`` policy files: one ``.npz`` of arrays and a JSON header,
no pickle.

A policy file holds a member's whole training state (actor, critics, their targets, the Adam
states and SAC's entropy coefficient) so that transfer continues exactly where the prior
stopped, and a header (:class:`PolicyHeader`) saying what the arrays are: which algorithm
(``ddpg``, ``td3``, ``sac``; a header without one is DDPG's, or TD3's when the file holds a
second critic, as files written before SAC were). Opened with ``allow_pickle=False``: a file
from someone else cannot run code (``docs/security.md``).

Nor can it take the machine's memory: before anything is decompressed, :func:`read_policy`
reads the zip's directory and every member's ``.npy`` header and refuses a member the format
does not name (the header and the state's arrays, ``.actor[0][0]``, ``.critic_opt.m[1][0]``,
...), a member larger than :data:`MAX_MEMBER_BYTES` or a file larger than
:data:`MAX_POLICY_BYTES` in all (sizes as the zip declares them, which also bound what is
read), more than :data:`MAX_MEMBERS` members, and an array that is not a plain number array of
at most three dimensions: each a ``ValueError`` naming the file.
"""

from __future__ import annotations

import json
import os
import re
import zipfile
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from acg_core.validate import parse_json

__all__ = [
    "FORMAT",
    "MAX_MEMBERS",
    "MAX_MEMBER_BYTES",
    "MAX_POLICY_BYTES",
    "POLICY_SUFFIX",
    "PolicyHeader",
    "read_policy",
    "write_policy",
]

FORMAT = "acg.batched-ddpg/1"
POLICY_SUFFIX = ".npz"
_HEADER = "__header__"
#: the largest member (one array) a policy file may declare: a 4096 x 4096 float32 layer
MAX_MEMBER_BYTES = 64 * 2**20
#: the most a whole policy file may declare, every member together
MAX_POLICY_BYTES = 512 * 2**20
#: the most members (arrays) a policy file may hold
MAX_MEMBERS = 4096
#: the state's arrays: a field of the member's state (DDPG's, TD3's or SAC's), then an Adam
#: state's ``m``/``v``/``steps``, then tuple indices (``.actor_opt.m[0][1]``)
_FIELDS = (
    "actor|critic|critic2|actor_target|critic_target|critic2_target|actor_opt|critic_opt|"
    "critic2_opt|log_std|log_ent_coef|ent_coef_opt|key"
)
_MEMBER = re.compile(rf"^(?:{_HEADER}|\.(?:{_FIELDS})(?:\.(?:m|v|steps))?(?:\[\d{{1,4}}\])*)\.npy$")
#: the number kinds an array may have (bool, int, uint, float): never objects
_KINDS = "biuf"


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
        try:
            return cls(
                obs_dim=int(data["obs_dim"]),
                act_dim=int(data["act_dim"]),
                net_arch=tuple(int(n) for n in data["net_arch"]),
                action_low=tuple(float(v) for v in data["action_low"]),
                action_high=tuple(float(v) for v in data["action_high"]),
                task={str(k): float(v) for k, v in dict(data["task"]).items()},
                algorithm=str(data.get("algorithm", "ddpg")),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(
                f"{path}: not a batched-ddpg policy header ({type(exc).__name__}: {exc})"
            ) from None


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
        _check_members(path)
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ValueError(f"{path}: not a readable .npz policy ({exc})") from None
    raw = arrays.pop(_HEADER, None)
    if raw is None:
        raise ValueError(f"{path}: no header; not a batched-ddpg policy")
    try:
        data = parse_json(raw.tobytes().decode())
    except ValueError as exc:  # UnicodeDecodeError too
        raise ValueError(f"{path}: the header is not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: the header is not a JSON object; not a batched-ddpg policy")
    if "algorithm" not in data and any(k.startswith(".critic2[") for k in arrays):
        data["algorithm"] = "td3"  # written before headers named their algorithm
    return arrays, PolicyHeader.from_json(data, path)


def _check_members(path: str) -> None:
    """Refuse, from the zip's directory and the ``.npy`` headers alone (nothing
    decompressed beyond them), what the format does not hold or what is too large.

    :raises ValueError: naming the member and what is accepted.
    """
    with zipfile.ZipFile(path) as archive:
        members = archive.infolist()
        if len(members) > MAX_MEMBERS:
            raise ValueError(f"{len(members)} members; accepted: at most {MAX_MEMBERS}")
        total = 0
        for info in members:
            if not _MEMBER.match(info.filename):
                raise ValueError(
                    f"member {info.filename[:80]!r} is not one of the format's arrays; "
                    "accepted: __header__ and the state's arrays (.actor[0][0], ...)"
                )
            if info.file_size > MAX_MEMBER_BYTES:
                raise ValueError(
                    f"member {info.filename} declares {info.file_size} bytes; accepted: at "
                    f"most {MAX_MEMBER_BYTES}"
                )
            total += info.file_size
            if total > MAX_POLICY_BYTES:
                raise ValueError(
                    f"the members declare more than {MAX_POLICY_BYTES} bytes in all; accepted: "
                    f"at most {MAX_POLICY_BYTES}"
                )
            with archive.open(info) as member:
                _check_array_header(member, info)


def _check_array_header(member: Any, info: zipfile.ZipInfo) -> None:
    """The member's ``.npy`` header: a plain number array of at most three dimensions whose
    data is exactly what the member declares (the header a 1-D ``uint8`` array)."""
    fmt = np.lib.format
    version = fmt.read_magic(member)
    if version == (1, 0):
        shape, _, dtype = fmt.read_array_header_1_0(member)
    else:
        shape, _, dtype = fmt.read_array_header_2_0(member)
    name = info.filename
    if dtype.kind not in _KINDS or dtype.hasobject or len(shape) > 3:
        raise ValueError(
            f"member {name} is a {dtype} array of shape {shape}; accepted: a number array of "
            "at most 3 dimensions"
        )
    if name == _HEADER + ".npy" and (dtype != np.uint8 or len(shape) != 1):
        raise ValueError(f"member {name} is {dtype}{list(shape)}; accepted: a uint8 vector")
    if int(np.prod(shape, dtype=np.int64)) * dtype.itemsize > info.file_size:
        raise ValueError(
            f"member {name}: shape {shape} of {dtype} is more than the {info.file_size} "
            "bytes it declares"
        )
