"""Each method's policies over its training and their evaluation on the held-out test set
(issue 23, item 4), from real small runs of the toy learner on the toy family: the timesteps of
every point as HELDOUT.md specifies them (read here from the methods' own result files), and
one ``acg study`` through the CLI whose store holds every method's evaluations, which
``--resume`` does not add to."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path
from typing import Any

import pytest

from acg_core.config.loader import parse_config
from acg_core.evaluation.policies import PolicyPoint, policy_points
from acg_core.session.run import evaluate_method, run_method
from acg_core.storage.directory import RunDirectory
from acg_core.storage.store import RunStore
from acg_core.task import Task
from acg_core.testing.kit import Project, config

EVERY = 1000
BOX = {
    "kind": "box",
    "initial": {"x": 0.0, "y": 0.0},
    "target": {"x": 2.0, "y": 2.0},
    "high": {"x": 3.0},
    "n": 3,
}
METHODS = ["plan", "direct", "scratch", "uniform"]


def _data(**over: Any) -> dict[str, Any]:
    data = config(
        "toy",
        evaluation={"tasks": 4, "every": EVERY},
        study={"methods": METHODS},
        curricula={"uniform": {}},
        **over,
    )
    data["space"] = dict(BOX)
    return data


def _result(run: Path, method: str) -> dict[str, Any]:
    name = "curriculum" if method == "plan" else method
    return dict(json.loads((run / f"{name}.json").read_text()))


def _target_row(result: dict[str, Any]) -> dict[str, Any]:
    return next(r for r in result["tasks"] if r["params"] == result["target"])


def expected(run: Path, method: str) -> list[tuple[int, str]]:
    """The (timesteps, policy) points of HELDOUT.md, from the method's result file."""
    result = _result(run, method)
    if method == "plan":
        path = result["curriculum"]
        spent = path[0]["timesteps"]
        points = [(spent, path[0]["policy"])]
        stages = iter(path[1:])
        for it in result["iterations"]:
            spent += sum(a["timesteps"] for a in it["attempts"])
            if it["chosen_label"] is not None:
                points.append((spent, next(stages)["policy"]))
        return points
    if method == "direct":
        first = next(r for r in result["tasks"] if r["params"] == result["initial"])
        target = _target_row(result)
        t0 = first["timesteps"]
        return [(t0, first["policy"]), (t0 + target["timesteps"], target["policy"])]
    target = _target_row(result)
    final = target["timesteps"]
    stem = target["policy"].removesuffix(".toy.json")
    saved = [(t, f"{stem}.ckpt-{t}.toy.json") for t in range(EVERY, final, EVERY)]
    return [*saved, (final, target["policy"])]


def _points(run: Path, method: str) -> tuple[PolicyPoint, ...]:
    store = RunStore.read_only(run)
    try:
        return policy_points(store, method, Task.of(BOX["target"]))
    finally:
        store.close()


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Every method of one toy run, with checkpoints every 1000 timesteps."""
    from acg_core.testing.kit import isolated_manager

    manager = isolated_manager("acg_toy", "acg_costs", "acg_strategies")
    run = tmp_path_factory.mktemp("held-out") / "run"
    cfg = parse_config(_data(), path="ev.toml")
    for method in METHODS:
        run_method(cfg, run, method, manager=manager, resume=True)
    return run


@pytest.mark.parametrize("method", METHODS)
def test_policies_over_training_are_as_specified(toy_run: Path, method: str) -> None:
    points = _points(toy_run, method)
    assert [(p.timesteps, p.policy) for p in points] == expected(toy_run, method)
    assert all(p.policy in {f.path for f in p.files} for p in points)  # checksums at hand


def test_each_methods_points_end_where_it_ended(toy_run: Path) -> None:
    """plan (solved): at its search timesteps; direct (unsolved here): π₀'s and its
    attempt's budget, everything it spent; scratch and uniform: their attempt's timesteps,
    after checkpoints at each multiple of every."""
    plan, direct = _result(toy_run, "plan"), _result(toy_run, "direct")
    assert plan["status"] == "solved" and direct["status"] == "unsolved"
    assert _points(toy_run, "plan")[-1].timesteps == plan["totals"]["search_timesteps"]
    t0 = direct["tasks"][0]["timesteps"]
    assert [p.timesteps for p in _points(toy_run, "direct")] == [t0, t0 + 3000]
    for method in ("scratch", "uniform"):
        ts = [p.timesteps for p in _points(toy_run, method)]
        assert ts[:-1] == list(range(EVERY, ts[-1], EVERY)) and len(ts) >= 3
        assert ts[-1] == _target_row(_result(toy_run, method))["timesteps"]


def test_the_scratch_baseline_on_every_task_gives_its_target_attempt(
    tmp_path: Path, toy_manager: Any
) -> None:
    cfg = parse_config(_data(run={"scratch_tasks": "target"}), path="ev.toml")
    run_method(cfg, tmp_path / "target", "scratch", manager=toy_manager)
    cfg_all = parse_config(_data(), path="ev.toml")
    run_method(cfg_all, tmp_path / "all", "scratch", manager=toy_manager)
    only, every = _points(tmp_path / "target", "scratch"), _points(tmp_path / "all", "scratch")
    assert [(p.timesteps, p.policy) for p in only] == [(p.timesteps, p.policy) for p in every]
    assert len(_result(tmp_path / "all", "scratch")["tasks"]) == 9


def test_a_plan_that_fails_at_the_initial_task_is_its_initial_policy(
    tmp_path: Path, toy_manager: Any
) -> None:
    cfg = parse_config(_data(run={"initial_budget": 500}), path="ev.toml")
    result = run_method(cfg, tmp_path / "run", "plan", manager=toy_manager)
    assert result.status == "failed"
    points = _points(tmp_path / "run", "plan")
    assert [p.timesteps for p in points] == [500]
    done = evaluate_method(cfg, tmp_path / "run", "plan", manager=toy_manager)
    assert done is not None and done.ran == 4 and done.tasks == 4


def test_evaluations_are_each_policy_on_each_test_task(tmp_path: Path, toy_manager: Any) -> None:
    """One evaluation per (policy, test task), seeded from the run seed and the task, at the
    run's threshold, with the point's timesteps; run again, nothing is added."""
    cfg = parse_config(_data(), path="ev.toml")
    run = tmp_path / "run"
    run_method(cfg, run, "scratch", manager=toy_manager, held_out=True)
    store = RunStore.read_only(run)
    try:
        rows = store.held_out("scratch")
        points = policy_points(store, "scratch", Task.of(BOX["target"]))
    finally:
        store.close()
    assert len(rows) == 4 * len(points)
    assert {(e.timesteps, e.policy) for e in rows} == {(p.timesteps, p.policy) for p in points}
    assert len({e.task for e in rows}) == 4 and {e.threshold for e in rows} == {100.0}
    by_task = {e.task: e.seed for e in rows}
    assert all(e.seed == by_task[e.task] for e in rows) and len(set(by_task.values())) == 4
    again = evaluate_method(cfg, run, "scratch", manager=toy_manager)
    assert again is not None and again.ran == 0 and again.stored == len(rows)
    assert RunDirectory(run).store.exists()


def _held_out_rows(study: Path) -> dict[str, list[tuple[Any, ...]]]:
    out = {}
    for seed_dir in sorted(study.glob("seed-*")):
        db = sqlite3.connect(seed_dir / "run.sqlite")
        try:
            out[seed_dir.name] = db.execute(
                "SELECT method, timesteps, policy, label, finished_at FROM held_out ORDER BY key"
            ).fetchall()
        finally:
            db.close()
    return out


@pytest.mark.slow
def test_a_study_through_the_cli_evaluates_every_method(tmp_path: Path) -> None:
    project = Project(
        tmp_path,
        "toy",
        space=BOX,
        evaluation={"tasks": 4, "every": EVERY},
        study={"methods": METHODS},
        curricula={"uniform": {}},
    )
    assert project.data["space"] == BOX
    done = project.acg("study", "CONFIG", "--seeds", "2", "--out", "st", "--plain")
    assert done.exit_code == 0, done.output
    rows = _held_out_rows(project.path("st"))
    assert sorted(rows) == ["seed-0", "seed-1"]
    for seed, found in rows.items():
        run = project.path("st", seed)
        assert {r[0] for r in found} == set(METHODS)
        for method in METHODS:
            mine = [r for r in found if r[0] == method]
            points = sorted({(t, p) for _, t, p, _, _ in mine})
            assert points == expected(run, method), (seed, method)
            assert len(mine) == 4 * len(points)
            assert len({r[3] for r in mine}) == 4
    labels = {seed: {r[3] for r in found} for seed, found in rows.items()}
    assert labels["seed-0"] == labels["seed-1"]  # the same test set for every seed
    said = [line for line in done.output.splitlines() if "held-out evaluated" in line]
    assert len(said) == 2 * len(METHODS), done.output  # one line per seed and method
    assert all("evaluated=" in line and "reused=0" in line for line in said)
    assert {line.split("method=")[1].split()[0] for line in said} == set(METHODS)
    again = project.acg("study", "CONFIG", "--seeds", "2", "--out", "st", "--plain", "--resume")
    assert again.exit_code == 0, again.output
    assert _held_out_rows(project.path("st")) == rows
    said = [line for line in again.output.splitlines() if "held-out evaluated" in line]
    assert len(said) == 2 * len(METHODS) and all(" evaluated=0 " in line for line in said)


def test_a_study_made_without_the_table_is_evaluated_on_resume(tmp_path: Path) -> None:
    """[evaluation] added to a finished study (it is not part of the fingerprint): --resume
    runs no method again and evaluates their stored final policies."""
    first = Project(tmp_path / "a", "toy", space=BOX, study={"methods": ["scratch", "direct"]})
    done = first.acg("study", "CONFIG", "--seeds", "1", "--out", "st", "--plain")
    assert done.exit_code == 0, done.output
    store = first.path("st", "seed-0", "run.sqlite")
    db = sqlite3.connect(store)
    try:
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master")}
        attempts = db.execute("SELECT COUNT(*) FROM attempts").fetchone()[0]
    finally:
        db.close()
    assert "held_out" not in tables
    later = Project(
        tmp_path / "a",
        "toy",
        space=BOX,
        study={"methods": ["scratch", "direct"]},
        evaluation={"tasks": "grid"},
    )
    again = later.acg("study", "CONFIG", "--seeds", "1", "--out", "st", "--plain", "--resume")
    assert again.exit_code == 0, again.output
    rows = _held_out_rows(first.path("st"))["seed-0"]
    run = first.path("st", "seed-0")
    final = _target_row(_result(run, "scratch"))
    assert sorted({(t, p) for m, t, p, _, _ in rows if m == "scratch"}) == [
        (final["timesteps"], final["policy"])
    ]
    assert sorted({(t, p) for m, t, p, _, _ in rows if m == "direct"}) == expected(run, "direct")
    assert len(rows) == 9 * 3  # 3 policies, each on the 9 grid tasks
    db = sqlite3.connect(store)
    try:
        assert db.execute("SELECT COUNT(*) FROM attempts").fetchone()[0] == attempts
    finally:
        db.close()


@pytest.mark.slow
def test_the_report_of_a_run_directory_says_its_test_set(tmp_path: Path) -> None:
    """``acg report`` on an ``acg plan`` directory prints the held-out lines (it printed only
    the run's summary) beside the two figures."""
    project = Project(tmp_path, "toy", space=BOX, evaluation={"tasks": 4})
    done = project.acg("plan", "CONFIG", "--out", "run", "--plain")
    assert done.exit_code == 0, done.output
    assert "held-out evaluated" in done.output
    shown = project.acg("report", "run")
    assert shown.exit_code == 0, shown.output
    assert "held-out test set: 4 tasks sampled" in shown.output
    assert "curriculum (Algorithm 1): IQM" in shown.output
    assert "held_out_curve.png" in shown.output and "held_out_map.png" in shown.output
