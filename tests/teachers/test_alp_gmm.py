"""ALP-GMM's algorithm, independent of acg's tasks (plugins/acg_teachers/alp_gmm.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from acg_teachers.alp_gmm import ALPGMM, ALPComputer

from acg_core.errors import OptionError

pytest.importorskip("sklearn")


def _landscape(rng: np.random.Generator):
    """Returns that change from episode to episode (high ALP) only where x < 0.3; a constant
    elsewhere (ALP 0)."""

    def reward(task: np.ndarray) -> float:
        return float(rng.random()) if task[0] < 0.3 else 0.5

    return reward


def _drive(teacher: ALPGMM, reward, episodes: int) -> np.ndarray:
    tasks = []
    for _ in range(episodes):
        task = teacher.sample()
        tasks.append(task)
        teacher.update(task, reward(task))
    return np.array(tasks)


def test_the_bootstrap_is_uniform_over_the_box():
    teacher = ALPGMM([0.0, -2.0], [1.0, 2.0], seed=4, fit_rate=250)
    # a landscape that would pull the mixture to one corner, were it fitted
    tasks = _drive(teacher, _landscape(np.random.default_rng(0)), 249)
    state = teacher.state()
    assert (state.random_samples, state.gmm_samples, state.fits) == (249, 0, 0)
    assert np.all(tasks >= [0.0, -2.0]) and np.all(tasks <= [1.0, 2.0])
    # uniform: each half of each dimension holds about half of the tasks
    assert 0.4 < np.mean(tasks[:, 0] < 0.5) < 0.6
    assert 0.4 < np.mean(tasks[:, 1] < 0.0) < 0.6


@pytest.mark.slow
def test_after_the_fit_sampling_concentrates_where_alp_is_high():
    teacher = ALPGMM([0.0, 0.0], [1.0, 1.0], seed=1, fit_rate=100)
    reward = _landscape(np.random.default_rng(1))
    _drive(teacher, reward, 300)
    state = teacher.state()
    assert state.fits == 3 and state.fitted_at == [100, 200, 300]
    assert 2 <= state.ks[-1] <= 10
    later = _drive(teacher, reward, 300)
    # x < 0.3 is 30 % of the box; uniform draws (20 %) land there 30 % of the time
    share = float(np.mean(later[:, 0] < 0.3))
    assert share > 0.7, share
    # the components with the highest mean ALP sit in the high-ALP strip
    top = int(np.argmax(state.alps))
    assert state.means[top][0] < 0.3


@pytest.mark.slow
def test_the_same_seed_gives_the_same_tasks_and_another_seed_others():
    def run(seed: int) -> np.ndarray:
        teacher = ALPGMM([0.0, 0.0], [1.0, 1.0], seed=seed, fit_rate=50, max_k=4)
        return _drive(teacher, _landscape(np.random.default_rng(7)), 200)

    assert np.array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_alp_is_the_return_change_from_the_nearest_earlier_task():
    alp = ALPComputer(dims=1)
    for i in range(6):  # fewer than 6 earlier episodes: ALP 0, as the reference
        assert alp.compute(np.array([i / 10]), 0.1 * i) == 0.0
    # nearest earlier task of 0.22 is 0.2 (return 0.2)
    assert alp.compute(np.array([0.22]), 0.9) == pytest.approx(0.7)
    # 0.22 again: the nearest is now itself, the most recent (0.9), not 0.2
    assert alp.compute(np.array([0.22]), 0.4) == pytest.approx(0.5)
    assert alp.compute(np.array([0.22]), 0.4) == pytest.approx(0.0)


def test_alp_max_size_keeps_only_the_latest_neighbours():
    alp = ALPComputer(dims=1, max_size=6)
    for _ in range(6):
        alp.compute(np.array([0.0]), 1.0)
    for _ in range(6):
        alp.compute(np.array([1.0]), 0.0)
    assert len(alp) == 6
    # every task at 0.0 has been forgotten: the nearest is a 1.0 with return 0
    assert alp.compute(np.array([0.0]), 1.0) == pytest.approx(1.0)


def test_reward_range_normalises_as_the_reference_controller():
    teacher = ALPGMM([0.0], [1.0], seed=0, reward_range=(-150, 350))
    assert teacher.normalise(100.0) == pytest.approx(0.5)
    assert teacher.normalise(-400.0) == 0.0 and teacher.normalise(1000.0) == 1.0
    assert ALPGMM([0.0], [1.0], seed=0).normalise(7.0) == 7.0


def test_the_state_is_a_json_record():
    teacher = ALPGMM([0.0, 0.0], [2.0, 3.0], seed=2, fit_rate=40)
    _drive(teacher, _landscape(np.random.default_rng(2)), 80)
    record = json.loads(json.dumps(teacher.state().to_json()))
    assert record["episodes"] == 80 and record["fits"] == 2
    assert len(record["weights"]) == len(record["means"]) == record["ks"][-1]
    # means are in the box's units: [x, y, ALP]
    assert all(0.0 <= m[0] <= 2.0 and 0.0 <= m[1] <= 3.0 for m in record["means"])


@pytest.mark.parametrize("criterion", ["bic", "aicc"])
def test_the_other_criteria_fit(criterion):
    teacher = ALPGMM([0.0, 0.0], [1.0, 1.0], seed=0, fit_rate=60, criterion=criterion)
    _drive(teacher, _landscape(np.random.default_rng(0)), 60)
    assert teacher.state().fits == 1


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"criterion": "hqic"}, "criterion"),
        ({"fit_rate": 1}, "fit_rate"),
        ({"min_k": 4, "max_k": 3}, "max_k"),
        ({"random_task_ratio": 1.5}, "random_task_ratio"),
        ({"nb_em_init": 0}, "nb_em_init"),
        ({"reward_range": [1, 0]}, "reward_range"),
        ({"reward_range": "0-1"}, "reward_range"),
        ({"warm_start": "yes"}, "warm_start"),
        ({"alp_max_size": 0}, "alp_max_size"),
    ],
)
def test_bad_options_are_option_errors_naming_the_key(options, key):
    with pytest.raises(OptionError) as err:
        ALPGMM([0.0], [1.0], 0, **options)
    assert err.value.key == key


def test_bad_bounds_are_option_errors():
    with pytest.raises(OptionError):
        ALPGMM([0.0, 0.0], [1.0], 0)
    with pytest.raises(OptionError):
        ALPGMM([1.0], [0.0], 0)
