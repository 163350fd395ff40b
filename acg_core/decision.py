"""Algorithm 1's decisions, as pure functions of an iteration's attempts.

:func:`attempt_order` says in which order an iteration attempts its candidates; :func:`decide`
says what the iteration's attempts mean: the curriculum is complete, a task is chosen (with the
tasks it prunes), the budget grows, or the run is stuck or failed. Neither runs anything, writes
anything or emits anything: the engine does that with the :class:`Decision` (steps 3–6 of
Algorithm 1 in ``docs/algorithm.md``). This is the seam search strategies plug into.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from acg_core.interfaces import Attempt, CostFunction, Decision, Outcome
from acg_core.task import Task, TaskSpace

__all__ = [
    "MAX_BUDGET",
    "Bounds",
    "Decision",
    "Outcome",
    "attempt_order",
    "decide",
    "grown_budget",
    "must_attempt",
    "skip_order",
]
#: the largest budget an iteration may grow to without a ``max_budget``: the store's (SQLite's)
#: 64-bit integers
MAX_BUDGET = 2**63 - 1
# Decision and Outcome live in acg_core.interfaces, beside the Strategy interface that returns
# them; they are re-exported here, where the decisions are made.


def attempt_order(candidates: Sequence[Task], target: Task) -> list[Task]:
    """The target first (if it is solved the curriculum is complete and the other attempts need
    not run), then the other candidates in the space's order."""
    return [target, *(t for t in candidates if t != target)]


def decide(
    attempts: Sequence[Attempt],
    candidates: Sequence[Task],
    space: TaskSpace,
    cost: CostFunction,
    budget: int,
    *,
    growth: float = 1.0,
    max_budget: int | None = None,
) -> Decision:
    """Algorithm 1's steps 3–6 for one iteration.

    :param attempts: the iteration's attempts, in :func:`attempt_order` (the target's first).
    :param candidates: the iteration's candidates.
    :param space: the task space (its target, ``between`` and order break ties).
    :param cost: scores each solved attempt; the minimum is chosen (ties: the first task in the
        space's order).
    :param budget: this iteration's budget ``B``.
    :param growth: a stuck iteration is retried with ``ceil(B * growth)`` when ``growth > 1``
        and that is at most ``max_budget``.
    """
    target = space.target
    if attempts and attempts[0].task == target and attempts[0].solved:
        return Decision(
            Outcome.COMPLETE, budget, chosen=target, solved=(target,), discarded=tuple(attempts[1:])
        )
    failed = next((a for a in attempts if a.error), None)
    if failed is not None:
        return Decision(Outcome.FAILED, budget, failure=failed)
    solved = [a for a in attempts if a.solved]
    difficult = tuple(a.task for a in attempts if a.difficult)
    if not solved:
        grown = grown_budget(budget, growth, max_budget)
        if grown is not None:
            return Decision(Outcome.GROW, grown, difficult=difficult, candidates=tuple(candidates))
        return Decision(Outcome.STUCK, budget, difficult=difficult)
    costs = {a.task: float(cost.cost(a, a.task, target, space)) for a in solved}
    chosen = min(solved, key=lambda a: (costs[a.task], space.index(a.task))).task
    solved_tasks = {a.task for a in solved}
    pruned = tuple(
        t for t in candidates if t not in solved_tasks and not space.between(t, chosen, target)
    )
    removed = solved_tasks | set(pruned)
    return Decision(
        Outcome.CHOSEN,
        budget,
        chosen=chosen,
        costs=costs,
        solved=tuple(a.task for a in solved),
        difficult=difficult,
        pruned=pruned,
        candidates=tuple(t for t in candidates if t not in removed),
    )


def grown_budget(budget: int, growth: float, max_budget: int | None = None) -> int | None:
    """A stuck iteration's next budget, ``ceil(budget * growth)``, or ``None`` (the run is
    stuck) when ``growth`` is not above 1 or the grown budget would pass ``max_budget`` (or
    :data:`MAX_BUDGET` without one). Never overflows: a product too large for a float is
    simply past the cap."""
    cap = MAX_BUDGET if max_budget is None else min(max_budget, MAX_BUDGET)
    if not growth > 1:  # NaN too
        return None
    scaled = budget * growth
    if not math.isfinite(scaled) or scaled > cap:
        return None
    grown = math.ceil(scaled)
    return grown if grown <= cap else None


def skip_order(candidates: Sequence[Task], space: TaskSpace) -> list[Task]:
    """:func:`attempt_order` for exact skipping: the target first, then the other candidates
    nearest to the target first (ties: the space's order), so that cheap bounds appear early."""
    target = space.target
    rest = sorted(
        (t for t in candidates if t != target),
        key=lambda t: (space.distance(t, target), space.index(t)),
    )
    return [target, *rest]


@dataclass(frozen=True)
class Bounds:
    """Exact skipping for one iteration (``docs/algorithm.md``, "Exact skipping").

    A candidate ``k`` is **skipped** when a candidate ``j`` before it in the attempt order was
    solved with a cost strictly below ``k``'s lower bound: ``k`` cannot be chosen, whatever it
    would have done. The set of skipped tasks depends only on the attempts' results and the
    order, never on which finished first, so it is the same for any number of workers.

    :param order: the iteration's attempt order.
    :param bound: each task's lower bound (``None``: never skipped).
    """

    order: tuple[Task, ...]
    bound: Mapping[Task, float | None]

    @classmethod
    def of(cls, order: Sequence[Task], space: TaskSpace, cost: CostFunction, budget: int) -> Bounds:
        target = space.target
        return cls(tuple(order), {t: cost.lower_bound(t, target, space, budget) for t in order})

    def skipped(self, task: Task, finished: Mapping[Task, float]) -> bool:
        """Whether ``task`` is skipped, given the costs of the solved attempts finished so far
        (``finished``: task → cost). Once true it stays true as more attempts finish."""
        low = self.bound.get(task)
        if low is None:
            return False
        index = self.order.index(task)
        return any(c < low for t, c in finished.items() if self.order.index(t) < index)

    def skipped_set(self, finished: Mapping[Task, float]) -> tuple[Task, ...]:
        """Every skipped task, in attempt order."""
        return tuple(t for t in self.order if self.skipped(t, finished))


def must_attempt(decision: Decision, skipped: Sequence[Task], space: TaskSpace) -> list[Task]:
    """Skipped tasks that lie between the chosen task and the target: they could still leave
    the candidates by being solved, so they are attempted after all (empty for the ``linear``
    cost with ``beta > 0``, where a skipped task is always outside that box)."""
    if decision.outcome is not Outcome.CHOSEN or decision.chosen is None:
        return []
    return [t for t in skipped if space.between(t, decision.chosen, space.target)]
