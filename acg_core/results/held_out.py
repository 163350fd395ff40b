"""The held-out test set's records: one stored policy's return on one test task, and the share
of the test set a method's policy masters over its training.

What the test set is and when it is evaluated: ``acg_core.evaluation`` and
``docs/evaluation.md``. A policy *masters* a test task when :meth:`Learner.evaluate
<acg_core.interfaces.Learner.evaluate>` gives it a mean return at or above the run's threshold:
the learner's own solve rule, on a task it was (possibly) never trained on.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass

from acg_core.task import Task

__all__ = ["HeldOutEvaluation", "HeldOutPoint", "held_out_curve", "held_out_key"]


def held_out_key(method: str, policy: str, task: Task, seed: int) -> str:
    """The identity of one test-set evaluation: the same method, policy file (relative to the
    run directory), test task and evaluation seed are the same evaluation."""
    text = json.dumps(["held-out", method, policy, task.key, seed])
    return hashlib.sha256(text.encode()).hexdigest()[:24]


@dataclass(frozen=True)
class HeldOutEvaluation:
    """One policy of one method evaluated on one task of the test set.

    :param method: the method whose policy it is (``plan``, ``direct``, ``scratch``, a
        curriculum method).
    :param timesteps: the method's training timesteps when this policy was its current one
        (Algorithm 1's search counted in full, the initial task's training included).
    :param policy: the policy file, relative to the run directory.
    :param task: the test task.
    :param seed: the evaluation's seed.
    :param mean_return: the learner's mean evaluation return on ``task``.
    :param eval_timesteps: environment steps the evaluation took.
    :param threshold: the run's solve threshold.
    :param wall_seconds: how long the evaluation took.
    """

    method: str
    timesteps: int
    policy: str
    task: Task
    seed: int
    mean_return: float
    eval_timesteps: int
    threshold: float
    wall_seconds: float = 0.0

    @property
    def key(self) -> str:
        return held_out_key(self.method, self.policy, self.task, self.seed)

    @property
    def mastered(self) -> bool:
        return self.mean_return >= self.threshold


@dataclass(frozen=True)
class HeldOutPoint:
    """The share of the test set one policy masters: ``mastered`` of ``tasks`` test tasks, at
    ``timesteps`` of the method's training."""

    timesteps: int
    policy: str
    mastered: int
    tasks: int

    @property
    def share(self) -> float:
        return self.mastered / self.tasks if self.tasks else 0.0


def held_out_curve(
    evaluations: Iterable[HeldOutEvaluation], method: str
) -> tuple[HeldOutPoint, ...]:
    """``method``'s points over its training, in timestep order: one per policy, counting the
    test tasks it masters among those it was evaluated on."""
    by_policy: dict[tuple[int, str], list[HeldOutEvaluation]] = {}
    for e in evaluations:
        if e.method == method:
            by_policy.setdefault((e.timesteps, e.policy), []).append(e)
    return tuple(
        HeldOutPoint(t, policy, sum(e.mastered for e in found), len(found))
        for (t, policy), found in sorted(by_policy.items())
    )
