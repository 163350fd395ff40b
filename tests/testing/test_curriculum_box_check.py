"""The curriculum contract on a box (``check_curriculum_on_a_box``): a continuous curriculum
samples many points inside ``setup.box``, seeded; one that keeps to a few points, leaves the
box or ignores the seed fails; one that is not continuous is not asked."""

from __future__ import annotations

import random
from collections.abc import Mapping
from typing import Any

import pytest

from acg_core.interfaces import CurriculumSetup, Episode, EpisodeCurriculum
from acg_core.task import Task
from acg_core.testing.curriculum_checks import box_setup, check_curriculum_on_a_box, run_episodes


class _Box(EpisodeCurriculum):
    """Uniform on the box; ``corners``: only the initial and the target task; ``outside``:
    points beyond the box; ``unseeded``: a generator the seed never reaches."""

    continuous = True

    def __init__(self, mode: str = "uniform") -> None:
        self.mode = mode

    def start(self, setup: CurriculumSetup) -> None:
        assert setup.box is not None
        self.box = setup.box
        self.rng = random.Random(None if self.mode == "unseeded" else setup.seed)

    def sample(self) -> Task:
        if self.mode == "corners":
            return self.rng.choice([self.box.initial, self.box.target])
        if self.mode == "outside":
            return Task.of({n: 4.0 + self.rng.random() for n in self.box.names})
        return self.box.point(
            [self.rng.uniform(lo, hi) for lo, hi in zip(self.box.low, self.box.high, strict=True)]
        )

    def update(self, episode: Episode) -> None:
        pass

    def summary(self) -> Mapping[str, Any]:
        return {}


def test_a_uniform_box_curriculum_passes():
    check_curriculum_on_a_box(_Box())
    chosen = run_episodes(_Box(), box=True)
    assert all(box_setup().space.contains(t) for t in chosen) and len(set(chosen)) > 100


@pytest.mark.parametrize(
    ("mode", "message"),
    [
        ("corners", "only 2 distinct points"),
        ("outside", "not inside setup.box"),
        ("unseeded", "two runs with seed 3 chose differently"),
    ],
)
def test_a_curriculum_that_does_not_sample_the_box_fails(mode, message):
    with pytest.raises(AssertionError, match=message):
        check_curriculum_on_a_box(_Box(mode))


def test_a_grid_curriculum_is_not_asked():
    grid_only = _Box("corners")
    grid_only.continuous = False
    check_curriculum_on_a_box(grid_only)
