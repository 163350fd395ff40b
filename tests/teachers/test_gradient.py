"""GRADIENT (plugins/acg_teachers/gradient.py): the geodesic between two empirical measures,
stages passed by the solve rule, the acg curriculum (contract, box and grid, options) and one
``acg study`` on a box of the toy family."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from acg_teachers.curriculum import FALLBACK, ON_A_BOX
from acg_teachers.gradient import Gradient, GradientCurriculum, interpolate

from acg_core.errors import OptionError
from acg_core.interfaces import Episode
from acg_core.testing import CurriculumContract
from acg_core.testing.curriculum_checks import box_setup, curriculum_setup, run_episodes

from .box_study import study

pytest.importorskip("scipy")


class TestGradientContract(CurriculumContract):
    def make_curriculum(self):
        return GradientCurriculum()


class TestGradientUniformContract(CurriculumContract):
    def make_curriculum(self):
        return GradientCurriculum(initial="uniform", target_std=0.05, num_stage=3)


def test_interpolation_is_the_optimal_displacement():
    source = np.array([[0.0, 0.0], [1.0, 0.0]])
    target = np.array([[1.0, 1.0], [0.0, 1.0]])  # crossed: the assignment straightens it
    start, mid, end = interpolate(source, target, [0.0, 0.5, 1.0])
    assert np.allclose(start, source)
    assert np.allclose(mid, [[0.0, 0.5], [1.0, 0.5]])
    assert np.allclose(end, [[0.0, 1.0], [1.0, 1.0]])


def _teacher(**options) -> Gradient:
    rng = np.random.default_rng(0)
    source = rng.normal(0.2, 0.05, size=(100, 2))
    target = np.full((100, 2), 0.8)
    return Gradient(source, target, [0, 0], [1, 1], threshold=10.0, seed=1, **options)


def test_stages_advance_only_when_returns_reach_the_threshold_and_end_at_the_target():
    teacher = _teacher(num_stage=4, episodes=5)
    for _ in range(50):  # below the threshold: the initial distribution throughout
        teacher.update(9.9, 10)
    assert teacher.stage == 0 and np.mean([teacher.sample() for _ in range(50)]) < 0.35
    for stage in range(1, 5):
        for _ in range(4):
            teacher.update(10.0, 10)
        assert teacher.stage == stage - 1  # 4 episodes are not 5
        teacher.update(10.0, 10)
        assert teacher.stage == stage
        # each stage's distribution is the geodesic's point k / 4: its mean moves linearly
        mean = np.mean(teacher.stages[stage], axis=0)
        start, end = np.mean(teacher.stages[0], axis=0), [0.8, 0.8]
        assert np.allclose(mean, start + stage / 4 * (end - start), atol=1e-9)
    for _ in range(20):  # the target lasts
        teacher.update(100.0, 10)
    state = teacher.state()
    assert state.stage == 4 and state.alpha == 1.0
    assert state.advanced_after_episodes == [55, 60, 65, 70]
    assert state.advanced_by == ["threshold"] * 4
    assert np.allclose([teacher.sample() for _ in range(10)], 0.8)


def test_a_stage_is_passed_after_its_step_cap():
    teacher = _teacher(num_stage=2, stage_max_steps=100)
    for _ in range(10):
        teacher.update(0.0, 10)
    assert teacher.state().advanced_by == ["max_steps"]
    never = _teacher(num_stage=2, stage_max_steps=None)
    for _ in range(100):
        never.update(0.0, 10)
    assert never.stage == 0


def test_on_a_box_it_samples_the_stage_points_and_reaches_the_target():
    setup = box_setup(seed=2)  # [0, 3]^2, initial 0-0, target 3-3, threshold 100
    c = GradientCurriculum(num_stage=3, episodes=2)
    c.start(setup)
    first = [c.sample() for _ in range(30)]
    assert all(setup.box.contains(t) for t in first)
    assert np.mean([t.values for t in first]) < 0.6  # near the initial task 0-0
    for _ in range(6):
        c.update(Episode(first[0], 100.0, 10))
    summary = c.summary()
    assert summary["task_mapping"] == ON_A_BOX
    assert summary["gradient"]["stage"] == 3 and summary["gradient"]["advanced_after_episodes"] == [
        2,
        4,
        6,
    ]
    assert {c.sample().label for _ in range(10)} == {setup.space.target.label}


def test_on_a_grid_every_task_is_a_grid_task():
    setup = curriculum_setup(seed=0)
    c = GradientCurriculum(initial="uniform")
    chosen = run_episodes(c, episodes=100)
    assert set(chosen) <= set(setup.tasks) and len(set(chosen)) > 4
    assert c.summary()["task_mapping"] == FALLBACK


def test_the_same_seed_gives_the_same_tasks_and_another_seed_others():
    def run(seed: int) -> list:
        return run_episodes(GradientCurriculum(), episodes=60, seed=seed, box=True)

    assert run(3) == run(3) and run(3) != run(4)


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"num_stage": 0}, "num_stage"),
        ({"episodes": 0}, "episodes"),
        ({"stage_max_steps": -1}, "stage_max_steps"),
        ({"initial": "gaussian"}, "initial"),
        ({"initial_std": -0.1}, "initial_std"),
        ({"target_std": 2.0}, "target_std"),
        ({"samples": "many"}, "samples"),
    ],
)
def test_bad_options_are_option_errors_naming_the_key(options, key):
    with pytest.raises(OptionError) as err:
        GradientCurriculum(**options)
    assert err.value.key == key


def test_a_box_study_runs_gradient(tmp_path: Path):
    """Needs ``register.add("gradient", GradientCurriculum, ...)`` in the teachers plugin."""
    res, curriculum = study(tmp_path, "gradient", num_stage=4, episodes=3)
    assert res.exit_code == 0, res.output
    assert curriculum["task_mapping"] == ON_A_BOX
    state = curriculum["gradient"]
    points = curriculum["samples"]["points"]
    # the last point sampled may be of an episode the budget cut short: never heard
    assert len(points) - 1 <= state["episodes"] <= len(points) and state["num_stage"] == 4
    assert state["episodes"] > 10
    assert all(0.0 <= x <= 3.0 and 0.0 <= y <= 2.0 for x, y in points)
    assert len(state["advanced_after_episodes"]) == state["stage"]


def test_a_bad_option_in_a_study_is_one_line_with_exit_2(tmp_path: Path):
    res, _ = study(tmp_path, "gradient", num_stage=0, episodes=3)
    assert res.exit_code == 2, res.output
    assert "curricula.gradient.num_stage" in res.output and "Traceback" not in res.output
