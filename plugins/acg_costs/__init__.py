"""Cost functions shipped with acg: ``linear`` (the paper's cost, docs/algorithm.md step 4)."""

from __future__ import annotations

from acg_core.interfaces import Attempt, CostFunction
from acg_core.plugin import Registry, impl
from acg_core.task import Task, TaskSpace
from acg_core.validate import number

__all__ = ["LinearCost", "acg_register_costs"]


class LinearCost(CostFunction):
    """``cost = alpha * (T / B) + beta * dist(M, M_t) / dist(M_0, M_t)``.

    ``T`` is the attempt's timesteps to solve, ``B`` its budget, ``dist`` the task space's
    distance. The paper writes ``alpha * T + beta * dist`` and minimises it, while its text says
    a task solved in very few timesteps "does not teach much" and the chosen task should be
    close to the target. So the default reads the paper's intent: ``alpha < 0`` prefers tasks that
    used more of the budget, ``beta > 0`` prefers tasks near the target. Both terms are
    normalised to [0, 1] so that the weights are comparable.

    :param alpha: weight of the budget fraction used (default ``-1.0``).
    :param beta: weight of the normalised distance to the target (default ``1.0``).
    """

    def __init__(self, alpha: float = -1.0, beta: float = 1.0) -> None:
        accepted = "a finite number (default alpha = -1, beta = 1)"
        self.alpha = number("alpha", alpha, accepted=accepted)
        self.beta = number("beta", beta, accepted=accepted)

    def cost(self, attempt: Attempt, task: Task, target: Task, space: TaskSpace) -> float:
        span = space.distance(space.initial, target) or 1.0
        used = attempt.timesteps / attempt.budget if attempt.budget else 0.0
        return self.alpha * used + self.beta * space.distance(task, target) / span

    def lower_bound(self, task: Task, target: Task, space: TaskSpace, budget: int) -> float | None:
        """``beta * d / d0 + min(alpha, 0)``: the budget term is at least ``min(alpha, 0)``
        (``T = B`` when ``alpha < 0``, ``T = 0`` otherwise). Exact skipping's proof that a
        skipped task lies outside the box between the chosen task and the target needs
        ``beta > 0`` (``docs/algorithm.md``); with ``beta <= 0`` no bound is given."""
        if self.beta <= 0:
            return None
        span = space.distance(space.initial, target) or 1.0
        return self.beta * space.distance(task, target) / span + min(self.alpha, 0.0)

    def __repr__(self) -> str:
        return f"LinearCost(alpha={self.alpha}, beta={self.beta})"


@impl
def acg_register_costs(register: Registry) -> None:
    register.add(
        "linear",
        LinearCost,
        description="alpha*T/B + beta*dist(M,M_t)/dist(M_0,M_t) (paper's cost, alpha<0)",
    )
