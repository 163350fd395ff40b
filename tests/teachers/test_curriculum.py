"""``alp-gmm`` as an acg curriculum (plugins/acg_teachers/curriculum.py): the contract suite,
the grid fallback, its options."""

from __future__ import annotations

import collections
import sys

import pytest
from acg_teachers import ALPGMMCurriculum
from acg_teachers.curriculum import FALLBACK, grid_box, snap

from acg_core.errors import OptionError, PluginError
from acg_core.interfaces import Episode
from acg_core.plugin.manager import PluginManager
from acg_core.task import Dimension, TaskSpace
from acg_core.testing import CurriculumContract
from acg_core.testing.curriculum_checks import curriculum_setup, run_episodes

pytest.importorskip("sklearn")


class TestALPGMMContract(CurriculumContract):
    """The reference's defaults: 200 episodes are all bootstrap (fit_rate 250)."""

    def make_curriculum(self):
        return ALPGMMCurriculum()


@pytest.mark.slow
class TestALPGMMFittingContract(CurriculumContract):
    """Refitted every 20 episodes: the mixture chooses most of the 200 tasks."""

    def make_curriculum(self):
        return ALPGMMCurriculum(fit_rate=20, max_k=5)


def test_snap_takes_the_nearest_value_of_every_dimension():
    space = TaskSpace([Dimension("a", (0.3, 0.7, 1.1, 1.5)), Dimension("b", (2.0, 1.0, 0.0))])
    assert grid_box(space) == ([0.3, 0.0], [1.5, 2.0])
    assert snap(space, [0.45, 1.6]).label == "0.3-2"
    assert snap(space, [0.95, 0.4]).label == "1.1-0"
    assert snap(space, [0.3, 0.5]).label == "0.3-1"  # a tie: the first value of the dimension
    assert snap(space, [1.5, 2.0]) in space.tasks


@pytest.mark.slow
def test_on_the_grid_it_learns_where_returns_change():
    """The checks' stream: returns rise on a task with every episode on it, slower far from
    0-0; once fitted, the teacher keeps to tasks whose returns still change."""
    curriculum = ALPGMMCurriculum(fit_rate=20, max_k=5)
    chosen = run_episodes(curriculum, episodes=200, seed=1)
    assert curriculum.summary()["task_mapping"] == FALLBACK
    summary = curriculum.summary()["alp_gmm"]
    assert summary["fits"] == 10 and summary["random_samples"] + summary["gmm_samples"] == 200
    assert summary["random_samples"] == pytest.approx(20 + 0.2 * 180, abs=20)
    # the mixture's choices are not uniform: its 3 favourite tasks take over a third of them
    counts = collections.Counter(chosen[20:])
    assert sum(n for _, n in counts.most_common(3)) > 180 / 3


def test_update_hears_returns_as_a_share_of_the_threshold_or_reward_range():
    setup = curriculum_setup(seed=0)  # threshold 100
    task = setup.tasks[5]
    c = ALPGMMCurriculum()
    c.start(setup)
    for r in (0.0, 50.0, 100.0, 300.0, -20.0, 25.0):  # shares 0, .5, 1, 1, 0, .25
        c.update(Episode(task, r, 10))
    assert c.summary()["alp_gmm"]["last_alp"] == 0.0  # fewer than 6 earlier episodes
    c.update(Episode(task, 75.0, 10))  # share .75 against the latest on the task, .25
    assert c.summary()["alp_gmm"]["last_alp"] == pytest.approx(0.5)
    ranged = ALPGMMCurriculum(reward_range=[-100, 100])
    ranged.start(setup)
    for r in (-100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 100.0):
        ranged.update(Episode(task, r, 10))
    assert ranged.summary()["alp_gmm"]["last_alp"] == pytest.approx(0.5)  # 1.0 - 0.5


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"fit_rate": 0}, "fit_rate"),
        ({"criterion": "x"}, "criterion"),
        ({"reward_range": [3]}, "reward_range"),
        ({"max_k": 1}, "max_k"),
    ],
)
def test_bad_options_are_refused_when_built(options, key):
    with pytest.raises(OptionError) as err:
        ALPGMMCurriculum(**options)
    assert err.value.key == key


def test_it_is_registered_as_alp_gmm():
    assert PluginManager().get("curriculum", "alp-gmm").factory is ALPGMMCurriculum


def test_without_scikit_learn_it_is_refused_naming_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "sklearn.mixture", None)  # import fails
    with pytest.raises(PluginError, match=r"acg\[teachers\]"):
        ALPGMMCurriculum()


def test_on_a_box_it_samples_points_of_the_box_not_a_grid():
    """``continuous``: on a box (``[space] kind = "box"``) the teacher's points are the tasks,
    rounded as the box keeps points, not snapped to a grid."""
    from acg_teachers.curriculum import ON_A_BOX

    from acg_core.testing.curriculum_checks import box_setup

    curriculum = ALPGMMCurriculum()
    chosen = run_episodes(curriculum, episodes=100, seed=2, box=True)
    box = box_setup().space
    assert all(box.contains(t) for t in chosen)
    assert len(set(chosen)) > 90  # uniform bootstrap over a continuum: (almost) all distinct
    assert curriculum.summary()["task_mapping"] == ON_A_BOX
