"""Search strategies shipped with acg: ``algorithm1`` (the paper's, exact; the default) and
``frontier`` (one grid step at a time: fewer attempts, not Algorithm 1's result); and two
episode-level curricula, ``uniform`` and ``sequence`` (:mod:`acg_strategies.curricula`).

Both decide the same way — the solved task of minimum cost is chosen, and what is no longer
between it and the target is pruned (:func:`acg_core.decision.decide`) — and differ in what
they attempt in an iteration.
"""

from __future__ import annotations

from collections.abc import Sequence

from acg_core.decision import Decision, attempt_order, decide
from acg_core.interfaces import Attempt, CostFunction, Strategy
from acg_core.plugin import Registry, impl
from acg_core.task import Task, TaskSpace
from acg_core.validate import integer

from .curricula import FixedSequence, Uniform

__all__ = ["Algorithm1", "FixedSequence", "Frontier", "Uniform"]


class _MinimumCost(Strategy):
    """Algorithm 1's decision (steps 4–6): minimum cost, prune outside the box."""

    skippable = True

    def decide(
        self,
        attempts: Sequence[Attempt],
        remaining: Sequence[Task],
        space: TaskSpace,
        cost: CostFunction,
        budget: int,
        *,
        growth: float = 1.0,
        max_budget: int | None = None,
    ) -> Decision:
        return decide(
            attempts, remaining, space, cost, budget, growth=growth, max_budget=max_budget
        )


class Algorithm1(_MinimumCost):
    """The paper's Algorithm 1: every remaining candidate, the target first."""

    exact = True

    def select(self, remaining: Sequence[Task], prior: Task, space: TaskSpace) -> list[Task]:
        return attempt_order(remaining, space.target)

    def __repr__(self) -> str:
        return "Algorithm1()"


class Frontier(_MinimumCost):
    """Only the target and the remaining candidates at most ``steps`` grid steps from the
    prior towards the target (in every dimension, between the prior's value and ``steps``
    values further), the target first.

    :param steps: how many grid values an iteration may move in each dimension (default 1).
    """

    gives_up = (
        "a jump of more than `steps` grid values in one iteration: a task Algorithm 1 "
        "would choose further away is never attempted (the target always is), so the "
        "curriculum can differ and have more steps; an iteration attempts at most "
        "(steps + 1)^p - 1 tasks instead of every candidate"
    )

    def __init__(self, steps: int = 1) -> None:
        self.steps = integer("steps", steps, low=1, accepted="an integer >= 1 (grid values)")

    def select(self, remaining: Sequence[Task], prior: Task, space: TaskSpace) -> list[Task]:
        near = [t for t in remaining if t == space.target or self._near(t, prior, space)]
        return attempt_order(near, space.target)

    def _near(self, task: Task, prior: Task, space: TaskSpace) -> bool:
        target = space.target
        for dim in space.dimensions:
            at, to = dim.values.index(prior[dim.name]), dim.values.index(target[dim.name])
            step = (to > at) - (to < at)
            i = dim.values.index(task[dim.name])
            if (i - at) * step < 0 or abs(i - at) > self.steps or (step == 0 and i != at):
                return False
        return task != prior

    def __repr__(self) -> str:
        return f"Frontier(steps={self.steps})"


@impl
def acg_register_strategies(register: Registry) -> None:
    register.add(
        "algorithm1",
        Algorithm1,
        description="the paper's Algorithm 1: every candidate, the target first (exact)",
    )
    register.add(
        "frontier",
        Frontier,
        description="only tasks one grid step from the prior towards the target",
    )


@impl
def acg_register_curricula(register: Registry) -> None:
    register.add(
        "uniform",
        Uniform,
        description="domain randomisation: each episode's task uniformly from the grid",
    )
    register.add(
        "sequence",
        FixedSequence,
        description="the grid from the initial task outwards, a stage gated by the threshold",
    )
