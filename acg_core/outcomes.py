"""What plugins return, checked: a learner's outcome field by field, a cost's every number.

A plugin is code someone else wrote: what it returns is input like any file.
:func:`check_outcome` is the one place an outcome is judged (``docs/plugins.md``, "What the
engine checks"); a violation becomes the attempt's error, naming the learner plugin, the field
and the value, and the run fails cleanly on it. It is also the boundary where numbers become
Python's own: numpy scalars (``np.int64`` timesteps, ``np.bool_`` solved, ``np.float64``
returns, numpy values in ``info``) come out as ``int``/``bool``/``float``, so nothing stored
or written as JSON ever holds a foreign type. :class:`CheckedCost` does the same for a cost.
The errors themselves live in :mod:`acg_core.errors` and are re-exported here, where plugins
and the engine have always imported them.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np

from acg_core.errors import CostError, NonFiniteObservation, OutcomeError
from acg_core.interfaces import Attempt, AttemptOutcome, AttemptSpec, CostFunction
from acg_core.task import Task, TaskSpace

__all__ = [
    "CHECKPOINTS",
    "CheckedCost",
    "CostError",
    "NonFiniteObservation",
    "OutcomeError",
    "check_outcome",
    "checked_checkpoints",
    "checked_curve",
]

#: the key of :attr:`AttemptOutcome.info` under which a learner lists its checkpoints
CHECKPOINTS = "checkpoints"


def _integer(value: object) -> TypeGuard[int]:
    """An integer of any kind (numpy's too), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _finite(value: object) -> TypeGuard[float]:
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an integer past a float's range (10**400) is no finite float
        return False


def _fail(learner: str, field: str, value: object, accepted: str) -> OutcomeError:
    return OutcomeError(f"learner '{learner}' returned {field} = {value!r}; accepted: {accepted}")


def check_outcome(outcome: object, spec: AttemptSpec, learner: str) -> AttemptOutcome:
    """``outcome`` when every field keeps the contract, its numbers made Python's own
    (``int`` timesteps, ``bool`` solved, ``(int, float)`` curve points, plain ``info``).

    :raises OutcomeError: naming ``learner``, the first bad field and its value.
    """
    if not isinstance(outcome, AttemptOutcome):
        raise OutcomeError(
            f"learner '{learner}' returned {type(outcome).__name__}, not AttemptOutcome"
        )
    if not isinstance(outcome.solved, (bool, np.bool_)):
        raise _fail(learner, "solved", outcome.solved, "True or False")
    t = outcome.timesteps
    if not _integer(t) or not 0 <= t <= spec.budget:
        raise _fail(learner, "timesteps", t, f"an integer from 0 to the budget {spec.budget}")
    e = outcome.eval_timesteps
    if not _integer(e) or e < 0:
        raise _fail(learner, "eval_timesteps", e, "an integer >= 0")
    curve = checked_curve(outcome.curve, spec.budget, learner)
    if not isinstance(outcome.info, Mapping):
        raise _fail(learner, "info", outcome.info, "a mapping")
    _check_files(outcome, learner)
    info = {str(k): _plain(v) for k, v in outcome.info.items()}
    if CHECKPOINTS in info:
        info[CHECKPOINTS] = checked_checkpoints(info[CHECKPOINTS], outcome, spec, learner)
    return dataclasses.replace(
        outcome,
        solved=bool(outcome.solved),
        timesteps=int(t),
        eval_timesteps=int(e),
        curve=curve,
        info=info,
    )


def checked_checkpoints(
    checkpoints: Any, outcome: AttemptOutcome, spec: AttemptSpec, learner: str
) -> list[list[int | str]]:
    """``info["checkpoints"]`` as ``[[int timesteps, path], ...]`` when it keeps the contract
    of :attr:`~acg_core.interfaces.Learner.checkpoints`: asked for (``spec.checkpoint_every``
    ``k > 0``), each point a pair of integer timesteps and a path listed in ``outcome.files``;
    timesteps increasing, ``k <= t <= outcome.timesteps``, at most one per multiple of ``k``.

    :raises OutcomeError: naming ``info['checkpoints']`` (or the bad point) and its value.
    """
    field, k = f"info[{CHECKPOINTS!r}]", spec.checkpoint_every
    if k <= 0:
        raise _fail(learner, field, checkpoints, "none: the attempt asked for no checkpoints")
    if not isinstance(checkpoints, (list, tuple)):
        raise _fail(learner, field, checkpoints, "a list of [timesteps, path] pairs")
    out: list[list[int | str]] = []
    seen: set[str] = set()
    last = 0
    for i, point in enumerate(checkpoints):
        ok = isinstance(point, (list, tuple)) and len(point) == 2
        t, path = point if ok else (None, None)
        if not (_integer(t) and k <= t <= outcome.timesteps and t // k > last // k):
            accepted = (
                f"[timesteps, path], timesteps an integer from checkpoint_every = {k} to the "
                f"attempt's {outcome.timesteps}, increasing, at most one per multiple of {k}"
            )
            raise _fail(learner, f"{field}[{i}]", point, accepted)
        if not (isinstance(path, str) and path in outcome.files) or path in seen:
            accepted = "a path that outcome.files lists, each checkpoint its own"
            raise _fail(learner, f"{field}[{i}]", point, accepted)
        seen.add(path)
        last = int(t)
        out.append([last, path])
    return out


def _plain(value: Any) -> Any:
    """``value`` with numpy scalars and arrays (at any depth of lists, tuples and dicts)
    made Python's own, so that ``info`` is stored as the numbers it holds."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def checked_curve(curve: Any, budget: int, learner: str) -> tuple[tuple[int, float], ...]:
    """The curve as ``(int, float)`` pairs: timesteps integers, non-decreasing, within the
    budget; returns finite.

    :raises OutcomeError: naming the first bad point.
    """
    try:
        points = list(curve)
    except TypeError:
        raise _fail(learner, "curve", curve, "a sequence of (timesteps, mean return)") from None
    out: list[tuple[int, float]] = []
    last = 0
    for i, point in enumerate(points):
        ok = isinstance(point, (tuple, list)) and len(point) == 2
        t, r = point if ok else (None, None)
        if not (_integer(t) and last <= int(t) <= budget):
            accepted = f"integer timesteps, non-decreasing, from 0 to the budget {budget}"
            raise _fail(learner, f"curve[{i}]", point, accepted)
        if not _finite(r):
            raise _fail(learner, f"curve[{i}]", point, "a finite mean return")
        last = int(t)
        out.append((last, float(r)))
    return tuple(out)


def _check_files(outcome: AttemptOutcome, learner: str) -> None:
    files = [("policy", outcome.policy)] if outcome.policy is not None else []
    files += [(f"files[{i}]", f) for i, f in enumerate(outcome.files)]
    for field, path in files:
        if not isinstance(path, str) or not path or not Path(path).is_file():
            raise _fail(learner, field, path, "the path of a file the learner wrote")


class CheckedCost(CostFunction):
    """A cost function whose every answer is checked: :meth:`cost` must be a finite number,
    :meth:`lower_bound` ``None`` or a finite number; anything else raises :class:`CostError`."""

    def __init__(self, inner: CostFunction, name: str) -> None:
        self.inner, self.name = inner, name

    def cost(self, attempt: Attempt, task: Task, target: Task, space: TaskSpace) -> float:
        value = self._call("cost", task, lambda: self.inner.cost(attempt, task, target, space))
        if value is None:
            raise CostError(self._bad("cost", task, value))
        return value

    def lower_bound(self, task: Task, target: Task, space: TaskSpace, budget: int) -> float | None:
        return self._call(
            "lower_bound", task, lambda: self.inner.lower_bound(task, target, space, budget)
        )

    def _call(self, what: str, task: Task, call: Callable[[], object]) -> float | None:
        try:
            value = call()
        except KeyboardInterrupt:  # the user's Ctrl-C: the run stops, in order
            raise
        except BaseException as exc:  # SystemExit too: a plugin never ends acg
            raise CostError(
                f"cost '{self.name}' raised in {what}() for task {task.label}: "
                f"{type(exc).__name__}: {exc}"
            ) from None
        if value is None and what == "lower_bound":
            return None
        if not _finite(value):
            raise CostError(self._bad(what, task, value))
        return float(value)

    def _bad(self, what: str, task: Task, value: object) -> str:
        return (
            f"cost '{self.name}' returned {value!r} from {what}() for task {task.label}; "
            "accepted: a finite number"
        )
