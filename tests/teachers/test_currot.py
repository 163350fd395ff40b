"""CURROT (plugins/acg_teachers/currot.py): the algorithm on synthetic feedback, the curriculum
on acg's contract suite (a grid and a box), its options, and ``acg study`` on a box."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from acg_teachers import CURROT, CURROTCurriculum
from acg_teachers.curriculum import ON_A_BOX
from acg_teachers.currot import EPSILON
from acg_teachers.transport import SuccessBuffer
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.errors import OptionError
from acg_core.interfaces import Episode
from acg_core.plugin.manager import PluginManager
from acg_core.testing import CurriculumContract
from acg_core.testing.curriculum_checks import box_setup, curriculum_setup, run_episodes

from ..study.test_box_study import TOML


class TestCURROTContract(CurriculumContract):
    """The reference's defaults (perf_lb: the checks' threshold, 100)."""

    def make_curriculum(self):
        return CURROTCurriculum()


class TestCURROTMovingContract(CurriculumContract):
    """A lower bar and updates every 10 episodes: the particles move within the checks'
    200 episodes."""

    def make_curriculum(self):
        return CURROTCurriculum(perf_lb=40.0, episodes_per_update=10, initial="initial")


def competence(episodes: int, curriculum: CURROTCurriculum, seed: int = 4) -> list[dict]:
    """Drives ``curriculum`` on the checks' box ``[0, 3]^2`` (initial 0-0, target 3-3): the
    return is 150 within a radius of the initial task that grows with the episodes, else 0;
    the teacher's state every 50 episodes."""
    setup = box_setup(seed)
    curriculum.start(setup)
    states = []
    for i in range(episodes):
        task = curriculum.sample()
        assert setup.box is not None and setup.box.contains(task)
        radius = 0.5 + 3.0 * i / 400
        ret = 150.0 if np.linalg.norm(task.values) <= radius else 0.0
        curriculum.update(Episode(task, ret, 10))
        if (i + 1) % 50 == 0:
            states.append(dict(curriculum.summary()["currot"]))
    return states


def test_the_particles_follow_a_growing_competence_to_the_target():
    states = competence(600, CURROTCurriculum(initial="initial"))
    distances = [s["target_distance"] for s in states]
    assert distances[0] > 3.5  # around 0-0: the target 3-3 is 4.2 away
    # every update moves them at most sqrt(epsilon) of the width (3): 0.27
    steps = np.diff(distances)
    assert np.all(steps <= 2.5 * 3 * np.sqrt(EPSILON) + 1e-9)
    assert distances[-1] < 0.2 < 1.0 < distances[len(distances) // 2]
    assert sum(steps < 0) >= len(steps) - 2  # closer, almost every 50 episodes
    last = states[-1]
    assert last["updates"] == 30 and last["skipped"] == 0 and last["threshold_reached"]
    assert last["particle_mean"] == pytest.approx([3.0, 3.0], abs=0.1)


def test_returns_below_perf_lb_leave_the_particles_where_they_are():
    c = CURROTCurriculum()
    c.start(box_setup(1))
    teacher = c._teacher
    assert teacher is not None and teacher.perf_lb == 100.0  # the setup's threshold
    before = teacher.particles.copy()
    for _ in range(200):
        task = c.sample()
        c.update(Episode(task, 99.0, 10))
    state = c.summary()["currot"]
    assert state["updates"] == 0 and state["skipped"] == 10 and not state["threshold_reached"]
    assert np.array_equal(teacher.particles, before)


def stream(teacher: CURROT, episodes: int = 120) -> list[list[float]]:
    out = []
    for i in range(episodes):
        x = teacher.sample()
        out.append([float(v) for v in x])
        teacher.update(x, 150.0 if np.sum(x) < 1.0 + i / 40 else 0.0)
    return out


def make(seed: int) -> CURROT:
    rng = np.random.default_rng(0)
    return CURROT(
        [0, 0], [2, 2], rng.uniform(0, 0.5, (30, 2)), np.full((5, 2), 2.0), 100.0, 0.01, seed,
        episodes_per_update=10,
    )  # fmt: skip


def test_the_same_seed_gives_the_same_tasks():
    a, b, c = stream(make(7)), stream(make(7)), stream(make(8))
    assert a == b and a != c
    assert make(7).state() == make(7).state()


def test_perf_lb_target_and_initial_come_from_the_setup_or_the_options():
    setup = box_setup(2)  # [0, 3]^2, initial 0-0, target 3-3, threshold 100
    c = CURROTCurriculum(perf_lb=30.0, target_std=0.0, initial="initial", initial_std=0.1)
    c.start(setup)
    t = c._teacher
    assert t is not None and t.perf_lb == 30.0
    assert np.all(t.targets == 1.0)  # the target task itself (on the unit box)
    assert t.particles.shape == (100, 2) and np.all(t.particles >= 0.0)
    # clipped into the box: half of them on the initial task, 0
    assert np.mean(t.particles) == pytest.approx(0.1 / np.sqrt(2 * np.pi), abs=0.01)
    d = CURROTCurriculum()
    d.start(setup)
    assert d._teacher is not None
    # clipped: half on the target task, 1; the std of max(X, 0) for X ~ N(0, s) is 0.584 s
    assert np.std(d._teacher.targets) == pytest.approx(0.584 * 0.00125, rel=0.1)
    assert np.mean(d._teacher.particles) == pytest.approx(0.5, abs=0.06)  # uniform


def test_the_success_buffer_keeps_the_better_half_then_only_successes():
    buf = SuccessBuffer(delta=10.0, size=6, epsilon=0.01, dim=1)
    tasks = np.linspace(0, 1, 4)[:, None]
    failed = buf.update(tasks, np.array([1.0, 2.0, 3.0, 4.0]), tasks)
    assert not np.any(failed) and list(buf.returns) == [1, 2, 3, 4]
    failed = buf.update(tasks, np.array([0.0, 20.0, 30.0, 2.5]), tasks)
    assert list(failed) == [True, False, False, True]  # below the median, 3
    assert list(buf.returns) == [3.0, 4.0, 20.0, 30.0]  # dropped as many as it added
    buf.update(tasks, np.array([40.0, 50.0, 60.0, 70.0]), tasks)
    assert buf.delta_reached  # its median (4 then 20) exceeded delta
    failed = buf.update(tasks, np.array([5.0, 80.0, 1.0, 90.0]), tasks)
    assert list(failed) == [True, False, True, False]
    assert np.all(buf.returns >= 10.0) and len(buf.returns) == 6


def test_on_a_box_it_samples_points_and_on_a_grid_grid_tasks():
    c = CURROTCurriculum()
    chosen = run_episodes(c, episodes=60, seed=2, box=True)
    assert len(set(chosen)) > 50 and c.summary()["task_mapping"] == ON_A_BOX
    g = CURROTCurriculum()
    assert set(run_episodes(g, episodes=60, seed=2)) <= set(curriculum_setup().tasks)


@pytest.mark.parametrize(
    ("options", "key"),
    [
        ({"epsilon": 0}, "epsilon"),
        ({"epsilon": 2}, "epsilon"),
        ({"n_samples": 1}, "n_samples"),
        ({"episodes_per_update": 100}, "episodes_per_update"),
        ({"wait_until_threshold": "yes"}, "wait_until_threshold"),
        ({"initial": "middle"}, "initial"),
        ({"target_std": -0.1}, "target_std"),
        ({"initial_std": [0.1, "a"]}, "initial_std"),
        ({"perf_lb": "high"}, "perf_lb"),
    ],
)
def test_bad_options_are_refused_naming_the_key(options, key):
    with pytest.raises(OptionError) as err:
        CURROTCurriculum(**options)
    assert err.value.key == key


def test_a_std_per_dimension_must_fit_the_space():
    with pytest.raises(OptionError) as err:
        CURROTCurriculum(target_std=[0.1, 0.1, 0.1]).check(curriculum_setup().space)
    assert err.value.key == "target_std"
    CURROTCurriculum(target_std=[0.1, 0.0]).check(curriculum_setup().space)


def test_it_is_registered_as_currot_beside_alp_gmm():
    manager = PluginManager()
    assert manager.get("curriculum", "currot").factory is CURROTCurriculum
    assert manager.get("curriculum", "alp-gmm") is not None


STUDY = """
methods = ["currot"]

[curricula.currot]
episodes_per_update = 10
perf_lb = 5.0
"""


def box_config(folder: Path, study: str = STUDY) -> Path:
    path = folder / "box.toml"
    text = TOML.format(extra_space="", extra_study=study)
    path.write_text(text.replace("[curricula.uniform]\n", ""))  # not a method here
    return path


@pytest.mark.slow
def test_a_study_on_a_box_runs_currot(tmp_path: Path):
    out = tmp_path / "out"
    args = ["study", str(box_config(tmp_path)), "--seeds", "1", "--out", str(out), "--plain"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    record = json.loads((out / "study.json").read_text())
    assert record["methods"] == ["scratch", "currot"]
    assert record["runs"][0]["methods"]["currot"]["status"] in ("solved", "unsolved")
    folder = out / record["runs"][0]["directory"]
    with sqlite3.connect(folder / "run.sqlite") as db:
        ((info,),) = db.execute("SELECT info FROM attempts WHERE method = 'currot'").fetchall()
    curriculum = json.loads(info)["curriculum"]
    assert curriculum["task_mapping"] == ON_A_BOX
    state, points = curriculum["currot"], curriculum["samples"]["points"]
    # every sampled point was played; the last may not have finished inside the budget
    assert len(points) - 1 <= state["episodes"] <= len(points) and len(points) > 20
    assert state["updates"] + state["skipped"] == state["episodes"] // 10
    assert state["updates"] > 0 and state["threshold_reached"]
    assert all(0.0 <= x <= 3.0 and 0.0 <= y <= 2.0 for x, y in points)
    assert len({tuple(p) for p in points}) > 20


def test_a_bad_option_in_a_study_is_one_line_with_exit_2(tmp_path: Path):
    cfg = box_config(tmp_path, STUDY.replace("episodes_per_update = 10", "epsilon = 0"))
    res = CliRunner().invoke(app, ["study", str(cfg), "--seeds", "1", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2, res.output
    assert "curricula.currot.epsilon" in res.output and "Traceback" not in res.output
