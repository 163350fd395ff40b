"""``nearest``: choose the solved task nearest the target (ties: the one that took more
timesteps). A greedy alternative to the default ``linear`` cost, and a template for writing a
plugin (see docs/plugins.md)."""

from __future__ import annotations

from acg_core.interfaces import Attempt, CostFunction
from acg_core.plugin import Registry, impl
from acg_core.task import Task, TaskSpace
from acg_core.validate import number

__all__ = ["NearestCost"]


class NearestCost(CostFunction):
    """``cost = dist(M, M_t) / dist(M_0, M_t) - tie_break * T / B``.

    :param tie_break: weight of the budget fraction, small so that it only breaks ties
        (default 1e-3, must be in [0, 0.1]).
    """

    def __init__(self, tie_break: float = 1e-3) -> None:
        self.tie_break = number(
            "tie_break",
            tie_break,
            low=0,
            high=0.1,
            accepted="0 <= tie_break <= 0.1",
            message="must be a number in [0, 0.1]",
        )

    def cost(self, attempt: Attempt, task: Task, target: Task, space: TaskSpace) -> float:
        span = space.distance(space.initial, target) or 1.0
        return (
            space.distance(task, target) / span
            - self.tie_break * attempt.timesteps / attempt.budget
        )


@impl
def acg_register_costs(register: Registry) -> None:
    register.add("nearest", NearestCost, description="greedy: the solved task nearest the target")
