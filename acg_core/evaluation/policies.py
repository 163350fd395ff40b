"""Each method's policies over its training: the ``(timesteps, policy)`` points its held-out
evaluations are made at, read from the run's store.

``timesteps`` is the method's total training when the policy became its current one, the way
its result counts it (Algorithm 1's search in full, the initial task's training included):

* ``plan``: π₀ at the initial attempt's timesteps; then each chosen task's policy at the
  timesteps of every attempt of every iteration up to and including the one that chose it (the
  iterations' attempts as ``curriculum.json`` records them, whose sum is the run's
  ``search_timesteps``);
* ``direct``: π₀, then the direct attempt on the target at π₀'s timesteps plus its own;
* ``scratch`` (its attempt on the target) and the curriculum methods (their one attempt): each
  checkpoint (``[evaluation] every``), then the final policy at the attempt's timesteps;
* a method that did not solve the target ends at its last policy: for the one-attempt methods
  and ``direct`` at everything they spent; for ``plan`` (stuck or failed) the last policy it
  chose stays at the timesteps it became current, and is its policy from there on.

A policy whose attempt failed (no policy file) gives no point.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from acg_core.errors import StoreError
from acg_core.evaluation.checkpoints import checkpoints_of
from acg_core.files import FileDigest
from acg_core.interfaces import Attempt
from acg_core.methods import INITIAL, Method
from acg_core.results import BaselineResult, Curriculum, MethodResult
from acg_core.storage.store import RunStore
from acg_core.task import Task

__all__ = ["PolicyPoint", "policies_of", "policy_points"]


@dataclass(frozen=True)
class PolicyPoint:
    """One policy of a method and the method's training timesteps when it became current.

    :param timesteps: the method's total training timesteps then.
    :param policy: the policy file, relative to the run directory.
    :param files: the SHA-256 of the files of the attempt that wrote it (the policy's among
        them), checked before the policy is opened.
    """

    timesteps: int
    policy: str
    files: tuple[FileDigest, ...]


def policies_of(
    method: str, result: MethodResult, attempts: Iterable[Attempt], target: Task
) -> tuple[PolicyPoint, ...]:
    """``method``'s policy points, in timestep order, from its stored ``result`` and the run
    directory's stored ``attempts`` (every method's: π₀ is the ``initial`` method's)."""
    found = [a for a in attempts if a.policy and not a.error]
    by_policy = {a.policy: a for a in found if a.policy}
    initial = next((a for a in found if a.method == INITIAL and a.iteration == 0), None)
    if isinstance(result, Curriculum):
        return _plan(result, by_policy, initial)
    if method == Method.DIRECT.value:
        return _direct(result, by_policy, initial, target)
    return _one_attempt(result, by_policy, target)


def _point(timesteps: int, attempt: Attempt | None) -> list[PolicyPoint]:
    if attempt is None or attempt.policy is None:
        return []
    return [PolicyPoint(int(timesteps), attempt.policy, attempt.files)]


def _plan(
    result: Curriculum, by_policy: Mapping[str, Attempt], initial: Attempt | None
) -> tuple[PolicyPoint, ...]:
    path = result.curriculum
    if not path:  # failed at M_0: its policy, at what it spent
        return tuple(_point(initial.timesteps, initial)) if initial else ()
    spent = path[0].timesteps
    points = _point(spent, by_policy.get(path[0].policy or ""))
    stages = iter(path[1:])
    for record in result.iterations:
        spent += sum(row.timesteps for row in record.attempts)
        if record.chosen_label is None:
            continue
        step = next(stages, None)
        if step is not None:
            points += _point(spent, by_policy.get(step.policy or ""))
    return _ordered(points)


def _target_row_attempt(
    result: BaselineResult, by_policy: Mapping[str, Attempt], target: Task
) -> Attempt | None:
    row = next((r for r in result.tasks if Task.of(r.params) == target), None)
    if row is None or row.policy is None:
        return None
    return by_policy.get(row.policy)


def _direct(
    result: BaselineResult,
    by_policy: Mapping[str, Attempt],
    initial: Attempt | None,
    target: Task,
) -> tuple[PolicyPoint, ...]:
    if initial is None:
        return ()
    attempt = _target_row_attempt(result, by_policy, target)
    later = _point(initial.timesteps + attempt.timesteps, attempt) if attempt else []
    return _ordered(_point(initial.timesteps, initial) + later)


def _one_attempt(
    result: BaselineResult, by_policy: Mapping[str, Attempt], target: Task
) -> tuple[PolicyPoint, ...]:
    attempt = _target_row_attempt(result, by_policy, target)
    if attempt is None:
        return ()
    try:
        saved = checkpoints_of(attempt)
    except ValueError as exc:
        raise StoreError(f"{exc} (a store written by acg holds none such)") from None
    points = [
        PolicyPoint(c.timesteps, c.policy, attempt.files)
        for c in saved
        if c.timesteps < attempt.timesteps
    ]
    return _ordered(points + _point(attempt.timesteps, attempt))


def _ordered(points: list[PolicyPoint]) -> tuple[PolicyPoint, ...]:
    """In timestep order, each policy once (a policy two stages share: its first)."""
    seen: set[str] = set()
    out = []
    for p in sorted(points, key=lambda p: p.timesteps):
        if p.policy not in seen:
            seen.add(p.policy)
            out.append(p)
    return tuple(out)


def policy_points(store: RunStore, method: str, target: Task) -> tuple[PolicyPoint, ...]:
    """``method``'s policy points from a run store (none when its result is not stored)."""
    result = store.result(method)
    if result is None:
        return ()
    return policies_of(method, result, store.attempts(), target)
