"""SPDL (plugins/acg_teachers/spdl.py): the KL-constrained updates of the context
distribution on synthetic returns, the acg curriculum (contract, box and grid, options) and one
``acg study`` on a box of the toy family."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from acg_teachers.curriculum import FALLBACK, ON_A_BOX
from acg_teachers.spdl import SelfPaced, SPDLCurriculum, gaussian_kl

from acg_core.errors import OptionError
from acg_core.interfaces import Episode
from acg_core.task import Task
from acg_core.testing import CurriculumContract
from acg_core.testing.curriculum_checks import curriculum_setup, run_episodes

from .box_study import study

pytest.importorskip("scipy")

TARGET = np.array([7.0, 7.0])


class TestSPDLContract(CurriculumContract):
    """Two updates per 200 episodes."""

    def make_curriculum(self):
        return SPDLCurriculum(episodes_per_update=100)


class TestSPDLValuesContract(CurriculumContract):
    """Performance from the learner's value estimates of the episodes' initial observations."""

    def make_curriculum(self):
        return SPDLCurriculum(episodes_per_update=100, performance="values", perf_lb=0.5)


@pytest.mark.slow
class TestSPDLDefaultsContract(CurriculumContract):
    def make_curriculum(self):
        return SPDLCurriculum()


def _teacher(seed: int = 0, **options) -> SelfPaced:
    options.setdefault("episodes_per_update", 10)
    return SelfPaced([0, 0], [8, 8], [1, 1], TARGET, perf_lb=5.0, seed=seed, **options)


def _drive(teacher: SelfPaced, value, episodes: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Run ``episodes``; the distribution (mean, covariance) before each update."""
    seen = []
    for i in range(episodes):
        if i % teacher.episodes_per_update == 0:
            seen.append(teacher.distribution())
        context = teacher.sample()
        assert np.all(context >= 0.0) and np.all(context <= 8.0)
        teacher.update(context, value(context))
    seen.append(teacher.distribution())
    return seen


def test_the_mean_moves_to_the_target_when_performance_allows():
    teacher = _teacher()
    seen = _drive(teacher, lambda c: 10.0, 100)  # every task is solved
    state = teacher.state()
    assert state.perf_lb_reached and state.updates == 10 and state.accepted > 5
    distances = [float(np.linalg.norm(mean - TARGET)) for mean, _ in seen]
    assert distances[0] == pytest.approx(np.sqrt(72))
    assert distances[-1] < 1.0
    assert all(b <= a + 1e-6 for a, b in itertools.pairwise(distances))


def test_the_mean_stays_where_performance_does_not_allow():
    teacher = _teacher()
    seen = _drive(teacher, lambda c: 0.0, 100)  # nothing is solved
    assert not teacher.state().perf_lb_reached
    assert np.allclose(seen[-1][0], [1.0, 1.0], atol=0.3)
    # solved only near the initial task: the mean stops short of the target
    near = _teacher()
    seen = _drive(near, lambda c: 10.0 if np.linalg.norm(c - [1, 1]) < 3 else 0.0, 200)
    assert near.state().perf_lb_reached
    assert 2.0 < np.linalg.norm(seen[-1][0] - TARGET) < np.linalg.norm(seen[0][0] - TARGET)


def test_every_update_keeps_to_the_kl_bound():
    teacher = _teacher(max_kl=0.1)
    seen = _drive(teacher, lambda c: 10.0 if c[0] < 5 else 2.0, 150)
    kls = [gaussian_kl(m0, s0, m1, s1) for (m0, s0), (m1, s1) in itertools.pairwise(seen)]
    assert max(kls) <= 0.1 * 1.001 and max(kls) > 0.05  # bound, and used


def test_gaussian_kl_from_the_cholesky_weights_is_the_closed_form():
    teacher = _teacher()
    g = teacher._g
    a = np.array([0.1, 0.2, np.log(0.3), np.log(0.5), 0.1])
    b = np.array([0.5, 0.4, np.log(0.2), np.log(0.1), -0.05])
    (m0, c0), (m1, c1) = g.unpack(a), g.unpack(b)
    assert g.kl(a, b) == pytest.approx(gaussian_kl(m0, c0 @ c0.T, m1, c1 @ c1.T))
    assert g.kl(a, a) == pytest.approx(0.0, abs=1e-12)


def test_the_reference_optimiser_agrees():
    teacher = _teacher(method="trust-constr")
    seen = _drive(teacher, lambda c: 10.0, 40)
    assert np.linalg.norm(seen[-1][0] - TARGET) < np.linalg.norm(seen[0][0] - TARGET) - 1.0


def test_the_same_seed_gives_the_same_contexts_and_another_seed_others():
    def run(seed: int) -> np.ndarray:
        teacher = _teacher(seed)
        _drive(teacher, lambda c: 10.0 if c[0] < 3 else 0.0, 30)
        return np.array([teacher.sample() for _ in range(5)])

    assert np.array_equal(run(3), run(3)) and not np.array_equal(run(3), run(4))


def test_on_a_grid_every_task_is_a_grid_task_and_perf_lb_is_the_threshold():
    setup = curriculum_setup(seed=0)
    c = SPDLCurriculum(episodes_per_update=50)
    chosen = run_episodes(c, episodes=100)
    assert set(chosen) <= set(setup.tasks)
    summary = c.summary()
    assert summary["task_mapping"] == FALLBACK and summary["spdl"]["updates"] == 2
    assert c._teacher is not None and c._teacher.perf_lb == setup.threshold


def test_values_mode_hears_the_value_estimates_of_the_initial_observations():
    """``performance = "values"``: at each update the teacher hears, for each of the update's
    episodes, the value function's estimate of its initial observation (read then, in one
    batch), not its return."""
    calls: list[int] = []

    def values(observations):
        obs = np.asarray(observations)
        calls.append(len(obs))
        return list(100.0 + obs.sum(axis=1))

    c = SPDLCurriculum(episodes_per_update=10, performance="values", perf_lb=99.0)
    assert c.needs_values
    heard: list[float] = []
    run_episodes(c, episodes=30, box=True, values=values)
    teacher = c._teacher
    assert teacher is not None and calls == [10, 10, 10]
    original = teacher.update
    teacher.update = lambda context, value: (heard.append(value), original(context, value))
    run_episodes_more = [
        Episode(Task.of([("a", 1.0), ("b", 1.0)]), 5000.0, 3, np.array([0.25, 0.5]))
    ] * 10
    for e in run_episodes_more:
        c.update(e)
    assert heard == [100.75] * 10  # the value of [0.25, 0.5], not the return 5000
    assert c.summary()["spdl"]["updates"] == 4
    assert not SPDLCurriculum().needs_values


def test_on_a_box_the_summary_says_so():
    c = SPDLCurriculum(episodes_per_update=50, perf_lb=20.0)
    run_episodes(c, episodes=50, box=True)
    assert c.summary()["task_mapping"] == ON_A_BOX


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"perf_lb": "high"}, "perf_lb"),
        ({"initial_std": 0.0}, "initial_std"),
        ({"target_std": 1.5}, "target_std"),
        ({"max_kl": 0}, "max_kl"),
        ({"std_lower_bound": -1}, "std_lower_bound"),
        ({"kl_threshold": -1}, "kl_threshold"),
        ({"episodes_per_update": 1}, "episodes_per_update"),
        ({"method": "nelder-mead"}, "method"),
        ({"performance": "advantages"}, "performance"),
        ({"performance": "values"}, "perf_lb"),  # the threshold is a return, not a value
    ],
)
def test_bad_options_are_option_errors_naming_the_key(options, key):
    with pytest.raises(OptionError) as err:
        SPDLCurriculum(**options)
    assert err.value.key == key


def test_a_box_study_runs_spdl(tmp_path: Path):
    """Needs ``register.add("spdl", SPDLCurriculum, ...)`` in the teachers plugin."""
    res, curriculum = study(tmp_path, "spdl", episodes_per_update=20)
    assert res.exit_code == 0, res.output
    assert curriculum["task_mapping"] == ON_A_BOX
    state = curriculum["spdl"]
    points = curriculum["samples"]["points"]
    # the last point sampled may be of an episode the budget cut short: never heard
    assert len(points) - 1 <= state["episodes"] <= len(points) and state["episodes"] > 20
    assert state["updates"] == state["episodes"] // 20 == len(state["means"])
    assert all(0.0 <= x <= 3.0 and 0.0 <= y <= 2.0 for x, y in points)


def test_a_bad_option_in_a_study_is_one_line_with_exit_2(tmp_path: Path):
    res, _ = study(tmp_path, "spdl", episodes_per_update=20, method="bfgs")
    assert res.exit_code == 2, res.output
    assert "curricula.spdl.method" in res.output and "Traceback" not in res.output


@pytest.mark.slow
def test_values_mode_in_a_study_with_sb3_value_estimates(tmp_path: Path):
    """``performance = "values"`` through ``acg study``: SB3 PPO hands its ``V(s)`` (the
    observation carries the task: ``context_in_observation``) and SPDL updates from it."""
    import json

    from typer.testing import CliRunner

    from acg_core.cli import app
    from acg_core.testing.kit import to_toml

    data = {
        "run": {"seed": 0, "budget": 400, "initial_budget": 400, "threshold": -150.0},
        "space": {
            "kind": "box",
            "initial": {"l": 0.8},
            "target": {"l": 1.2},
            "low": {"l": 0.8},
            "high": {"l": 1.2},
        },
        "parametriser": {
            "name": "gymnasium",
            "env_id": "Pendulum-v1",
            "context_in_observation": True,
        },
        "simulator": {"name": "gymnasium"},
        "learner": {
            "name": "ppo",
            "eval_every": 400,
            "eval_episodes": 1,
            "n_steps": 200,
            "batch_size": 50,
        },
        "study": {"methods": ["spdl"], "curriculum_budget": 1200},
        "curricula": {
            "spdl": {"performance": "values", "perf_lb": -500.0, "episodes_per_update": 2}
        },
    }
    config = tmp_path / "values.toml"
    config.write_text(to_toml(data))
    out = tmp_path / "out"
    args = ["study", str(config), "--seeds", "1", "--out", str(out), "--plain"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    record = json.loads((out / "study.json").read_text())
    assert record["runs"][0]["methods"]["spdl"]["status"] in ("solved", "unsolved")
    import sqlite3

    with sqlite3.connect(out / "seed-0" / "run.sqlite") as db:
        ((info,),) = db.execute("SELECT info FROM attempts WHERE method = 'spdl'").fetchall()
    state = json.loads(info)["curriculum"]["spdl"]
    assert state["episodes"] == 6 and state["updates"] == 3
