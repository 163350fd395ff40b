"""The replay buffer carried to a transfer (``carry_replay_buffer = true``), without pickle.

SB3's ``save_replay_buffer`` pickles the buffer object, and unpickling a file from a run
directory can run any code in it (``docs/security.md``). The buffer is therefore written as a
NumPy ``.npz`` of its arrays and position, and read back with ``allow_pickle=False`` into the
new model's own buffer (built by SB3 for the task's spaces), after checking every array's shape
and dtype against it.

A buffer is only loaded when its policy vouches for it: :func:`save_replay` writes the
buffer's SHA-256 into the policy zip (member :data:`DIGEST_MEMBER`), whose own SHA-256 the run
store records and checks before a transfer starts from it; :func:`load_replay` refuses a buffer
whose policy zip records no digest (one placed beside a prior, or written before digests were)
or another one. Before anything is decompressed it also refuses a member the format does not
name or one larger than the new model's buffer needs, and after loading a ``pos`` outside
``0 .. buffer_size - 1`` or a ``full`` that is not a boolean: a ``ValueError`` naming the file.

A ``Dict`` observation space gives SB3's ``DictReplayBuffer`` (one array per key for the
observations and the next observations): each is a member of its own, ``observations.<i>``
and ``next_observations.<i>`` for the ``i``-th key in the space's (sorted) order, and is
checked and loaded like the others.
"""

from __future__ import annotations

import hashlib
import zipfile
from typing import Any

__all__ = ["DIGEST_MEMBER", "REPLAY_SUFFIX", "load_replay", "recorded_digest", "save_replay"]

#: A policy saved with ``carry_replay_buffer = true`` has its replay buffer beside it.
REPLAY_SUFFIX = ".replay.npz"
#: the policy zip's member holding the replay buffer's SHA-256 (hex)
DIGEST_MEMBER = "acg_replay_buffer.sha256"
_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
#: room for an ``.npy`` header beside a member's data
_NPY_HEADER = 4096


def _sha256(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _arrays(buffer: Any) -> dict[str, Any]:
    """The buffer's own arrays by member name (a ``DictReplayBuffer``'s observation dicts as
    one array per key, ``observations.<i>``); ``next_observations`` is absent with SB3's
    ``optimize_memory_usage``."""
    arrays: dict[str, Any] = {}
    for name in _ARRAYS:
        value = getattr(buffer, name, None)
        if isinstance(value, dict):
            arrays.update({f"{name}.{i}": value[key] for i, key in enumerate(value)})
        elif value is not None:
            arrays[name] = value
    return arrays


def save_replay(model: Any, path: str, policy: str) -> str:
    """Write ``model``'s replay buffer to ``path`` and its SHA-256 into the ``policy`` zip
    (already saved); returns ``path``."""
    import numpy as np

    buffer = model.replay_buffer
    arrays = _arrays(buffer)
    with open(path, "wb") as f:
        np.savez(f, pos=np.int64(buffer.pos), full=np.bool_(buffer.full), **arrays)
    with zipfile.ZipFile(policy, "a") as archive:
        archive.writestr(DIGEST_MEMBER, _sha256(path))
    return path


def recorded_digest(policy: str) -> str | None:
    """The replay buffer's SHA-256 the ``policy`` zip records, or ``None``."""
    try:
        with zipfile.ZipFile(policy) as archive:
            if DIGEST_MEMBER not in archive.namelist():
                return None
            if archive.getinfo(DIGEST_MEMBER).file_size != 64:
                return None
            text = archive.read(DIGEST_MEMBER).decode("ascii", "replace").strip()
    except (OSError, zipfile.BadZipFile):
        return None
    return text if len(text) == 64 else None


def load_replay(model: Any, path: str, policy: str) -> None:
    """Fill ``model``'s replay buffer from ``path``, the buffer saved beside ``policy``.

    :raises ValueError: naming the file when ``policy`` records no SHA-256 for it or another
        one, a member the format does not name or larger than this buffer needs, an array
        whose shape or dtype differs (another buffer size or other spaces), a ``pos`` or
        ``full`` out of range, or a file that is not such an ``.npz``.
    """
    import numpy as np

    expected = recorded_digest(policy)
    if expected is None:
        raise ValueError(
            f"replay buffer {path!r}: its policy {policy!r} records no SHA-256 for it (placed "
            "beside the policy, or written before acg recorded one); refused (accepted: a "
            "buffer saved with its policy; remove the file or set carry_replay_buffer = false)"
        )
    if _sha256(path) != expected:
        raise ValueError(
            f"replay buffer {path!r}: its SHA-256 differs from the {expected[:16]}… its policy "
            "records; the file was changed or replaced, refused"
        )
    buffer = model.replay_buffer
    arrays = _arrays(buffer)
    _check_members(path, arrays)
    try:
        with np.load(path, allow_pickle=False) as data:
            loaded = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"replay buffer {path!r} is not a readable .npz ({exc})") from None
    for key, mine in arrays.items():
        theirs = loaded.get(key)
        if theirs is None or theirs.shape != mine.shape or theirs.dtype != mine.dtype:
            found = "missing" if theirs is None else f"{theirs.dtype}{list(theirs.shape)}"
            raise ValueError(
                f"replay buffer {path!r}: {key} is {found}, this learner's buffer needs "
                f"{mine.dtype}{list(mine.shape)} (same buffer_size, n_envs and spaces)"
            )
    pos, full = _position(loaded, int(buffer.buffer_size), path)
    for key, mine in arrays.items():
        mine[...] = loaded[key]
    buffer.pos, buffer.full = pos, full


def _check_members(path: str, arrays: dict[str, Any]) -> None:
    """Refuse, from the zip's directory alone, a member the format does not name (the arrays,
    ``pos`` and ``full``) or one that declares more than this buffer's array of that name."""
    limits = {"pos.npy": _NPY_HEADER + 8, "full.npy": _NPY_HEADER + 8}
    for key, mine in arrays.items():
        limits[key + ".npy"] = _NPY_HEADER + int(mine.nbytes)
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
    except (OSError, zipfile.BadZipFile) as exc:
        raise ValueError(f"replay buffer {path!r} is not a readable .npz ({exc})") from None
    for info in members:
        limit = limits.get(info.filename)
        if limit is None:
            raise ValueError(
                f"replay buffer {path!r}: member {info.filename[:80]!r} is not one of the "
                f"format's; accepted: {', '.join(sorted(limits))}"
            )
        if info.file_size > limit:
            raise ValueError(
                f"replay buffer {path!r}: member {info.filename} declares {info.file_size} "
                f"bytes; this learner's buffer holds at most {limit}"
            )


def _position(loaded: dict[str, Any], size: int, path: str) -> tuple[int, bool]:
    """``pos`` (an integer from 0 to ``size - 1``) and ``full`` (a boolean), each a scalar."""
    pos, full = loaded.get("pos"), loaded.get("full")
    if pos is None or pos.shape != () or pos.dtype.kind not in "iu" or not 0 <= int(pos) < size:
        found = None if pos is None else f"{pos.dtype}{list(pos.shape)} {pos.tolist()!r:.40}"
        raise ValueError(
            f"replay buffer {path!r}: pos is {found}; accepted: an integer from 0 to "
            f"{size - 1} (this learner's buffer_size - 1)"
        )
    if full is None or full.shape != () or full.dtype != bool:
        found = None if full is None else f"{full.dtype}{list(full.shape)}"
        raise ValueError(f"replay buffer {path!r}: full is {found}; accepted: a boolean")
    return int(pos), bool(full)
