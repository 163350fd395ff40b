"""The replay buffer carried to a transfer (``carry_replay_buffer = true``), without pickle.

SB3's ``save_replay_buffer`` pickles the buffer object, and unpickling a file from a run
directory can run any code in it (``docs/security.md``). The buffer is therefore written as a
NumPy ``.npz`` of its arrays and position, and read back with ``allow_pickle=False`` into the
new model's own buffer (built by SB3 for the task's spaces), after checking every array's shape
and dtype against it.
"""

from __future__ import annotations

from typing import Any

__all__ = ["REPLAY_SUFFIX", "load_replay", "save_replay"]

#: A policy saved with ``carry_replay_buffer = true`` has its replay buffer beside it.
REPLAY_SUFFIX = ".replay.npz"
_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def save_replay(model: Any, path: str) -> str:
    """Write ``model``'s replay buffer to ``path``; returns ``path``."""
    import numpy as np

    buffer = model.replay_buffer
    arrays = {k: getattr(buffer, k) for k in _ARRAYS if getattr(buffer, k, None) is not None}
    with open(path, "wb") as f:
        np.savez(f, pos=np.int64(buffer.pos), full=np.bool_(buffer.full), **arrays)
    return path


def load_replay(model: Any, path: str) -> None:
    """Fill ``model``'s replay buffer from ``path``.

    :raises ValueError: naming the array whose shape or dtype differs (another buffer size or
        other spaces), or a file that is not such an ``.npz``.
    """
    import numpy as np

    buffer = model.replay_buffer
    try:
        with np.load(path, allow_pickle=False) as data:
            loaded = {k: data[k] for k in data.files}
    except (OSError, ValueError) as exc:
        raise ValueError(f"replay buffer {path!r} is not a readable .npz ({exc})") from None
    for key in _ARRAYS:
        mine = getattr(buffer, key, None)
        if mine is None:
            continue
        theirs = loaded.get(key)
        if theirs is None or theirs.shape != mine.shape or theirs.dtype != mine.dtype:
            found = "missing" if theirs is None else f"{theirs.dtype}{list(theirs.shape)}"
            raise ValueError(
                f"replay buffer {path!r}: {key} is {found}, this learner's buffer needs "
                f"{mine.dtype}{list(mine.shape)} (same buffer_size and spaces)"
            )
        mine[...] = theirs
    buffer.pos = int(loaded["pos"])
    buffer.full = bool(loaded["full"])
