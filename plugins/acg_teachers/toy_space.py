"""teachDeepRL's toy parameter space (``teachDRL/toy_env/toy_env.py``), ported as plain
numpy: the reference's benchmark for teachers (benchmarks/teachers_toy.py,
docs/teachers.md).

The unit box ``[0, 1]^d`` is cut into ``cubes^d`` hypercubes. A "student" gains one point of
competence (up to ``max_per_cube``, 100) in the cube of the task it is given when that cube can
be learnt: the first cube (index 0 in every dimension) always can; any other can when one of its
*previous* neighbours (each index the same or one lower, not the cube itself) has at least 3/4
of the maximum competence. The episode's return is the cube's competence after the episode as a
share of the maximum, in [0, 1]. A cube is **mastered** above 3/4 of the maximum; the score is
the percentage of mastered cubes. So a teacher must find the learnable frontier, which moves
away from the first cube, while a uniform teacher wastes most episodes on locked cubes.

Differences from the reference: a point exactly on a cube's edge goes to the cube above it
(``floor(p * cubes)``; the reference bins against ``np.arange`` edges that carry floating-point
error, so the two can differ on a set of measure zero), and a point outside the box is a
``ValueError`` instead of ``exit(1)``.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

__all__ = ["ToyCubes"]


class ToyCubes:
    """The toy space's student.

    :param cubes: hypercubes per dimension (reference: 10).
    :param dims: dimensions (reference: 2).
    :param max_per_cube: the most competence a cube can hold (reference: 100).
    """

    def __init__(self, cubes: int = 10, dims: int = 2, max_per_cube: int = 100) -> None:
        if cubes < 1 or dims < 1 or max_per_cube < 1:
            raise ValueError("cubes, dims and max_per_cube must be >= 1")
        self.cubes = cubes
        self.dims = dims
        self.max_per_cube = max_per_cube
        self.competence = np.zeros((cubes,) * dims, dtype=int)

    @property
    def unlock(self) -> float:
        """Competence at which a cube unlocks its next neighbours (3/4 of the maximum)."""
        return 3 * self.max_per_cube / 4

    def cube(self, point: Sequence[float] | np.ndarray) -> tuple[int, ...]:
        """The index of the cube ``point`` falls in (extra dimensions are ignored)."""
        p = np.asarray(point, dtype=float).reshape(-1)[: self.dims]
        if p.size < self.dims or np.any(p < 0.0) or np.any(p > 1.0):
            raise ValueError(f"task {p.tolist()} is outside the unit box [0, 1]^{self.dims}")
        idx = np.minimum(np.floor(p * self.cubes).astype(int), self.cubes - 1)
        return tuple(int(i) for i in idx)

    def learnable(self, cube: tuple[int, ...]) -> bool:
        """Whether the student can gain competence in ``cube`` now."""
        if all(i == 0 for i in cube):
            return True
        choices = [(i, max(0, i - 1)) for i in cube]
        for prev in itertools.product(*choices):
            if prev != cube and self.competence[prev] >= self.unlock:
                return True
        return False

    def episode(self, point: Sequence[float] | np.ndarray) -> float:
        """One episode on task ``point``: the student learns if it can; its normalised
        competence in that cube, in [0, 1]."""
        cube = self.cube(point)
        if self.learnable(cube):
            self.competence[cube] = min(self.competence[cube] + 1, self.max_per_cube)
        return float(self.competence[cube]) / self.max_per_cube

    def score(self) -> float:
        """The percentage of mastered cubes (competence above 3/4 of the maximum)."""
        return 100.0 * float(np.count_nonzero(self.competence > self.unlock)) / self.competence.size
