"""The held-out test set: the tasks every method's policies are evaluated on.

``[evaluation] tasks = "grid"``: the space's grid tasks, in the grid's order (a grid space, or a
box with ``n``). ``tasks = N``: N points drawn uniformly from the box with a numpy ``Generator``
seeded from ``derive_seed(evaluation.seed, "held-out")`` through :meth:`TaskSpace.sample
<acg_core.task.TaskSpace.sample>` (each point rounded as every box point is). The test set
depends on the space and ``evaluation.seed`` only, never on the run seed: every method and
every seed of a study is evaluated on the same tasks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acg_core.config.evaluation import GRID, EvaluationConfig
from acg_core.seeding import derive_seed
from acg_core.task import Task, TaskSpace

__all__ = ["HeldOutSet", "held_out_set"]

#: draws per test task before a sampled test set settles for fewer distinct points (a narrow
#: 1-D box holds only so many rounded points)
_DRAWS_PER_TASK = 20


@dataclass(frozen=True)
class HeldOutSet:
    """The test tasks and how they were made.

    :param tasks: the test tasks, in order (the grid's order, or the order drawn).
    :param sampled: drawn from the box (``tasks = N``) rather than the grid.
    :param seed: ``evaluation.seed`` (the sampling seed; unused for the grid).
    """

    tasks: tuple[Task, ...]
    sampled: bool
    seed: int

    def __len__(self) -> int:
        return len(self.tasks)

    def describe(self, first: int = 4) -> str:
        """One line: how many tasks, where from, and the first ``first`` labels."""
        where = f"sampled from the box (seed {self.seed})" if self.sampled else "the grid"
        shown = ", ".join(t.label for t in self.tasks[:first])
        more = ", …" if len(self.tasks) > first else ""
        return f"{len(self.tasks)} tasks, {where}: {shown}{more}"


def held_out_set(evaluation: EvaluationConfig, space: TaskSpace) -> HeldOutSet:
    """The test set of ``[evaluation]`` on ``space`` (validated by the config's parser: the
    grid needs a grid, N needs a box).

    Points that round to a point already drawn are drawn again, so the set holds N distinct
    tasks unless the box holds fewer rounded points than that (then as many as
    ``20 * N`` draws found).
    """
    if evaluation.tasks == GRID:
        grid = space.grid
        if grid is None:
            raise ValueError("evaluation.tasks = 'grid' needs a space with a grid")
        return HeldOutSet(tuple(grid), False, evaluation.seed)
    want = int(evaluation.tasks)
    rng = np.random.default_rng(derive_seed(evaluation.seed, "held-out"))
    found: dict[Task, None] = {}
    for _ in range(_DRAWS_PER_TASK * want):
        found.setdefault(space.sample(rng, 1)[0], None)
        if len(found) == want:
            break
    return HeldOutSet(tuple(found), True, evaluation.seed)
