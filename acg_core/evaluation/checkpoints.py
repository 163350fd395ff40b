"""An attempt's checkpoints, read from the store: its policy saved over training.

A learner that declares :attr:`~acg_core.interfaces.Learner.checkpoints` and is asked for them
(:attr:`~acg_core.interfaces.AttemptSpec.checkpoint_every` ``> 0``) lists them in its outcome as
``info["checkpoints"] = [[timesteps, path], ...]``, each path also one of ``outcome.files``, so
the engine records its SHA-256 (:func:`acg_core.outcomes.checked_checkpoints` holds the learner
to it). The learner writes the paths where it saved them (absolute, or under a Ray worker's
copy of the run directory); the store's record of each file, :attr:`Attempt.files`, holds it
relative to the run directory. :func:`checkpoints_of` is the one reader: it gives each
checkpoint as that stored path, which ``RunDirectory.prior_policy(path, attempt.files)`` turns
into the file a learner opens, checked against its SHA-256, exactly like a final policy.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from pathlib import PurePath
from typing import TypeGuard

from acg_core.interfaces import Attempt
from acg_core.outcomes import CHECKPOINTS

__all__ = ["Checkpoint", "checkpoints_of"]


@dataclass(frozen=True)
class Checkpoint:
    """One checkpoint of an attempt.

    :param timesteps: the attempt's training timesteps when the policy was saved.
    :param policy: the policy file, relative to the run directory (as the store records it).
    """

    timesteps: int
    policy: str


def checkpoints_of(attempt: Attempt) -> tuple[Checkpoint, ...]:
    """``attempt``'s checkpoints in order of timesteps; ``()`` when it has none (asked for none,
    its learner saves none, or its budget ended before the first).

    :raises ValueError: naming the attempt when its ``info["checkpoints"]`` is not a list of
        ``[timesteps, path]`` with increasing integer timesteps, each path a file whose
        SHA-256 the attempt records (a store edited by hand, or from elsewhere).
    """
    given = attempt.info.get(CHECKPOINTS)
    if given is None:
        return ()
    if not isinstance(given, (list, tuple)):
        raise _bad(attempt, given, "a list of [timesteps, path]")
    out: list[Checkpoint] = []
    for point in given:
        ok = isinstance(point, (list, tuple)) and len(point) == 2
        t, path = point if ok else (None, None)
        last = out[-1].timesteps if out else 0
        if not (_integer(t) and t > last and isinstance(path, str)):
            raise _bad(attempt, point, "[timesteps, path], timesteps integers, increasing")
        out.append(Checkpoint(int(t), _recorded(attempt, path)))
    return tuple(out)


def _integer(value: object) -> TypeGuard[int]:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _recorded(attempt: Attempt, path: str) -> str:
    """The stored (relative) path of the file the learner wrote at ``path``: the longest of
    the attempt's recorded files that ``path`` ends with, component by component."""
    parts = PurePath(path).parts
    best: str | None = None
    for f in attempt.files:
        tail = PurePath(f.path).parts
        if tail and parts[-len(tail) :] == tail and (best is None or len(f.path) > len(best)):
            best = f.path
    if best is None:
        raise _bad(attempt, path, "a file whose SHA-256 the attempt records")
    return best


def _bad(attempt: Attempt, value: object, accepted: str) -> ValueError:
    where = f"{attempt.method} iteration {attempt.iteration} task {attempt.label}"
    return ValueError(
        f"the attempt {where} (seed {attempt.seed}) records info['checkpoints'] "
        f"{value!r:.120}; accepted: {accepted}"
    )
