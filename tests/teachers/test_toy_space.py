"""teachDeepRL's toy space, ported (plugins/acg_teachers/toy_space.py)."""

from __future__ import annotations

import numpy as np
import pytest
from acg_teachers.toy_space import ToyCubes


def test_the_first_cube_learns_and_is_mastered_above_three_quarters():
    env = ToyCubes()
    returns = [env.episode([0.05, 0.05]) for _ in range(76)]
    assert returns[0] == 0.01 and returns[-1] == 0.76
    assert env.score() == 1.0  # 1 of 100 cubes
    for _ in range(50):
        env.episode([0.01, 0.09])
    assert env.competence[0, 0] == 100  # capped at max_per_cube


def test_a_cube_unlocks_when_a_previous_neighbour_reaches_three_quarters():
    env = ToyCubes()
    assert env.episode([0.15, 0.05]) == 0.0  # cube (1, 0): locked
    for _ in range(74):
        env.episode([0.05, 0.05])
    assert not env.learnable((1, 0))
    env.episode([0.05, 0.05])  # (0, 0) at 75: unlocks, not yet mastered
    assert env.score() == 0.0
    assert env.learnable((1, 0)) and env.learnable((0, 1)) and env.learnable((1, 1))
    assert not env.learnable((2, 0)) and not env.learnable((2, 2))
    assert env.episode([0.15, 0.15]) == 0.01


def test_edges_and_bounds():
    env = ToyCubes()
    assert env.cube([1.0, 1.0]) == (9, 9)  # the upper edge belongs to the last cube
    assert env.cube([0.1, 0.0]) == (1, 0)
    with pytest.raises(ValueError, match="outside the unit box"):
        env.episode([1.2, 0.5])


@pytest.mark.slow
def test_a_stream_gives_the_reference_implementations_competences():
    """20,000 points drawn towards the origin (numpy's default_rng(0)); the reference's own
    ToyEnv (teachDeepRL, teachDRL/toy_env/toy_env.py), fed the same points, ends with 54 %
    mastered and 5,962 competence points in all, and every one of its returns equals the port's
    (checked once against the reference; benchmarks/teachers_toy.py --reference reruns it)."""
    rng = np.random.default_rng(0)
    points = rng.random((20000, 2)) * np.linspace(0.25, 1.0, 20000)[:, None]
    env = ToyCubes(cubes=10, dims=2)
    for p in points:
        env.episode(p)
    assert env.score() == 54.0
    assert int(env.competence.sum()) == 5962
    assert env.competence[3, 7] == 80 and env.competence[7, 0] == 67
