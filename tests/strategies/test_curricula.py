"""The shipped curricula (acg_strategies: uniform, sequence) against the contract suite and
their own rules (the core's side of the curriculum kind: tests/session/test_curriculum_method.py;
docs/curricula.md)."""

from __future__ import annotations

from typing import Any

import pytest
from acg_strategies.curricula import FixedSequence, Uniform

from acg_core.errors import OptionError
from acg_core.interfaces import CurriculumSetup, Episode, EpisodeCurriculum
from acg_core.testing import CurriculumContract, check_curriculum
from acg_core.testing.curriculum_checks import curriculum_setup, run_episodes


class TestUniformContract(CurriculumContract):
    def make_curriculum(self) -> EpisodeCurriculum:
        return Uniform()


class TestSequenceContract(CurriculumContract):
    def make_curriculum(self) -> EpisodeCurriculum:
        return FixedSequence(episodes=2)


def test_uniform_covers_the_grid_and_follows_its_seed():
    a = run_episodes(Uniform(), episodes=400, seed=1)
    b = run_episodes(Uniform(), episodes=400, seed=2)
    assert len(set(a)) == 16 and a != b
    assert a == run_episodes(Uniform(), episodes=400, seed=1)


def _feed(seq: FixedSequence, returns: list[float], task: Any = None) -> None:
    for r in returns:
        seq.update(Episode(task or seq.stage, r, 10))


def test_sequence_advances_only_when_the_last_episodes_reach_the_threshold():
    setup = curriculum_setup()
    seq = FixedSequence(tasks=["0-0", "1-1", "3-3"], episodes=3)
    seq.start(setup)
    assert seq.sample().label == "0-0"
    _feed(seq, [100.0, 100.0])  # two episodes: not yet a full window
    assert seq.sample().label == "0-0"
    _feed(seq, [90.0])  # mean of the last 3 = 96.7 < 100
    assert seq.sample().label == "0-0"
    _feed(seq, [100.0])  # 100, 90, 100: still below
    _feed(seq, [100.0])  # 90, 100, 100
    assert seq.sample().label == "0-0"
    _feed(seq, [100.0])  # 100, 100, 100
    assert seq.sample().label == "1-1"
    _feed(seq, [500.0] * 3, task=setup.space.by_label("0-0"))  # another task's episodes: ignored
    assert seq.sample().label == "1-1"
    _feed(seq, [100.0] * 3)
    assert seq.sample().label == "3-3"
    _feed(seq, [100.0] * 10)  # the last stage lasts
    assert seq.sample().label == "3-3"
    assert seq.summary()["stage"] == 2 and seq.summary()["stages"] == 3


def test_sequence_default_goes_outwards_from_the_initial_task_to_the_target():
    setup = curriculum_setup()
    seq = FixedSequence()
    seq.start(setup)
    stages = seq._stages
    assert stages[0] == setup.space.initial and stages[-1] == setup.space.target
    assert len(stages) == 16 and len(set(stages)) == 16
    dist = [setup.space.distance(setup.space.initial, t) for t in stages[:-1]]
    assert dist == sorted(dist)


@pytest.mark.parametrize(
    ("options", "key"),
    [({"tasks": "0-0"}, "tasks"), ({"tasks": []}, "tasks"), ({"episodes": 0}, "episodes")],
)
def test_sequence_options_are_checked(options, key):
    with pytest.raises(OptionError) as err:
        FixedSequence(**options)
    assert err.value.key == key


def test_sequence_labels_are_checked_against_the_space():
    space = curriculum_setup().space
    with pytest.raises(OptionError, match="end with the target"):
        FixedSequence(tasks=["0-0", "1-1"]).check(space)
    with pytest.raises(OptionError, match="end with the target"):
        FixedSequence(tasks=["7-7", "3-3"]).check(space)
    FixedSequence(tasks=["0-0", "3-3"]).check(space)


class _Broken(Uniform):
    """Chooses a task outside the space."""

    def sample(self):  # type: ignore[override]
        from acg_core.task import Task

        return Task.of({"a": 9.0, "b": 1.0})


def test_the_contract_catches_a_curriculum_that_leaves_the_space():
    with pytest.raises(AssertionError, match=r"not one of setup\.tasks"):
        check_curriculum(_Broken())


class _Unseeded(Uniform):
    def start(self, setup: CurriculumSetup) -> None:
        import random

        super().start(setup)
        self._rng = random.Random()


def test_the_contract_catches_a_curriculum_that_ignores_its_seed():
    with pytest.raises(AssertionError, match="seed every random source"):
        check_curriculum(_Unseeded())
