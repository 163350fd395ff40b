"""The Ray executor on a real local Ray instance: same results as the other executors, no
shared filesystem, target-first cancellation, progress, attempt_timeout, a killed worker."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import tempfile
from dataclasses import replace
from pathlib import Path

import pytest
from acg_toy.learner import ToyLearner

from acg_core.config.components import build_components
from acg_core.config.loader import parse_config
from acg_core.events import AttemptProgressed
from acg_core.execution import ProcessExecutor, SerialExecutor
from acg_core.session.run import run_method
from acg_core.testing.kit import labels, toy_config

pytestmark = pytest.mark.timeout(600)


def _strip(result):
    """Everything but what depends on wall time or on the executor."""
    out = {k: v for k, v in result.items() if k not in ("execution", "environment")}
    out["totals"] = {k: v for k, v in result["totals"].items() if k != "wall_seconds"}
    return out


def _noisy():
    cfg = toy_config({"x": 0, "y": 0}, {"x": 2, "y": 2}, n=5, learner={"noise": 0.2})
    cfg["learner"]["seconds_per_eval"] = 0.001
    return cfg


def _run(data, directory, manager, executor, method="plan", listeners=(), components=None):
    cfg = parse_config(data, path="test.toml")
    result = run_method(
        cfg,
        directory,
        method,
        executor=executor,
        manager=manager,
        listeners=listeners,
        components=components,
    )
    return result.to_json()


def _policy_files(directory: Path) -> dict[str, bytes]:
    root = directory / "policies"
    return {str(p.relative_to(root)): p.read_bytes() for p in root.rglob("*") if p.is_file()}


@pytest.mark.slow
def test_same_results_as_serial_and_the_process_pool(tmp_path, toy_manager, ray_executor):
    data = _noisy()
    with ProcessExecutor(2) as pool:
        runs = {
            name: {
                method: _run(data, tmp_path / name, toy_manager, executor, method)
                for method in ("scratch", "direct", "plan")
            }
            for name, executor in (("serial", SerialExecutor()), ("pool", pool))
        }
    runs["ray"] = {
        method: _run(data, tmp_path / "ray", toy_manager, ray_executor, method)
        for method in ("scratch", "direct", "plan")
    }
    assert len(runs["ray"]["plan"]["iterations"]) >= 2
    for method in ("scratch", "direct", "plan"):
        assert _strip(runs["ray"][method]) == _strip(runs["serial"][method]), method
        assert _strip(runs["pool"][method]) == _strip(runs["serial"][method]), method
    assert runs["ray"]["plan"]["execution"]["workers"] == 2
    # the curriculum's policies were written by the driver, where the serial run wrote them
    for step in runs["ray"]["plan"]["curriculum"]:
        ours = (tmp_path / "ray" / step["policy"]).read_bytes()
        assert ours == (tmp_path / "serial" / step["policy"]).read_bytes()


def _spy_learner(driver_cwd: str, driver_tmp: str) -> ToyLearner:
    """A toy learner that fails its attempt when it can see the driver's files: its working
    directory or temporary directory is the driver's, its paths are outside its own temporary
    directory, or the (relative) run directory is visible from where it runs."""

    class Spy(ToyLearner):
        def learn(self, spec, make_env, context):
            mine = Path(tempfile.gettempdir()).resolve()
            problems = [
                os.getcwd() == driver_cwd and "shares the driver's working directory",
                str(mine) == driver_tmp and "shares the driver's temporary directory",
                Path("run").exists() and "sees the driver's run directory",
                not Path(spec.policy_path).resolve().is_relative_to(mine)
                and f"writes outside its temporary directory: {spec.policy_path}",
                spec.prior_policy is not None
                and not Path(spec.prior_policy).resolve().is_relative_to(mine)
                and f"reads outside its temporary directory: {spec.prior_policy}",
            ]
            found = [p for p in problems if p]
            if found:
                raise AssertionError("; ".join(found))
            return super().learn(spec, make_env, context)

    return Spy(noise=0.2, seconds_per_eval=0.001)


@pytest.mark.slow
def test_workers_share_no_filesystem_with_the_driver(
    tmp_path, toy_manager, ray_executor, ray_cluster, monkeypatch
):
    data = _noisy()
    reference = _run(data, tmp_path / "serial", toy_manager, SerialExecutor())
    driver = tmp_path / "driver"
    driver.mkdir()
    monkeypatch.chdir(driver)  # the run directory is the relative path "run" from here
    cfg = parse_config(data, path="test.toml")
    components = build_components(cfg, toy_manager)
    spy = replace(components, learner=_spy_learner(str(driver), str(Path(tempfile.gettempdir()))))
    # the spy does notice a shared filesystem: serially it fails the run
    failed = _run(data, "serial-spy", toy_manager, SerialExecutor(), components=spy)
    assert failed["status"] == "failed" and "driver's" in failed["error"]
    result = _run(data, "run", toy_manager, ray_executor, components=spy)
    assert result["status"] == "solved", result.get("error")
    assert _strip(result) == _strip(reference)
    ours, theirs = _policy_files(driver / "run"), _policy_files(tmp_path / "serial")
    assert {name: ours.get(name) for name in theirs} == theirs  # (and speculative ones)
    assert not list(ray_cluster.glob("acg-attempt-*"))  # the workers cleaned up after themselves


def _race():
    """The target (d = 1: 1200 timesteps) is solved while the others, unsolvable, still run."""
    return toy_config(
        {"x": 0},
        {"x": 1},
        n=5,
        budget=3000,
        learner={"unsolvable": ["0.25", "0.5", "0.75"], "seconds_per_eval": 0.02},
    )


def _speculative_rows(directory: Path):
    with sqlite3.connect(directory / "run.sqlite") as db:
        return db.execute(
            "SELECT label, cancelled, timesteps FROM attempts WHERE speculative = 1"
        ).fetchall()


@pytest.mark.slow
def test_target_first_cancels_running_attempts(tmp_path, toy_manager, ray_executor):
    serial = _run(_race(), tmp_path / "one", toy_manager, SerialExecutor())
    ray = _run(_race(), tmp_path / "ray", toy_manager, ray_executor)
    assert labels(ray) == labels(serial) == ["0", "1"]
    assert _strip(ray) == _strip(serial)
    assert serial["execution"]["speculative_timesteps"] == 0
    assert 0 < ray["execution"]["speculative_timesteps"] < 3000
    rows = _speculative_rows(tmp_path / "ray")
    assert rows and all(cancelled == 1 and t < 3000 for _, cancelled, t in rows)


class _Deaf:
    """A context that never says stop."""

    def __init__(self, context):
        self.context = context

    def report(self, timesteps, mean_return=None):
        self.context.report(timesteps, mean_return)

    def cancelled(self):
        return False


def _deaf_learner(**options) -> ToyLearner:
    """A toy learner that ignores ``context.cancelled()``: only ``ray.cancel`` stops it."""

    class Deaf(ToyLearner):
        def learn(self, spec, make_env, context):
            return super().learn(spec, make_env, _Deaf(context))

    return Deaf(**options)


@pytest.mark.slow
def test_an_attempt_that_ignores_the_stop_is_killed_after_the_grace(
    tmp_path, toy_manager, ray_executor
):
    data = _race()
    data["learner"]["seconds_per_eval"] = 0.05  # 3000 timesteps would take 1.5 s ...
    data["run"]["budget"] = 6000  # ... 3 s here; the grace is 2 s after the target's 0.6 s
    cfg = parse_config(data, path="test.toml")
    components = build_components(cfg, toy_manager)
    options = {k: v for k, v in data["learner"].items() if k != "name"}
    deaf = replace(components, learner=_deaf_learner(**options))
    result = _run(data, tmp_path / "ray", toy_manager, ray_executor, components=deaf)
    assert labels(result) == ["0", "1"]
    rows = _speculative_rows(tmp_path / "ray")
    # killed (no policy, timesteps as last reported), not trained to the end of the budget
    assert rows and all(cancelled == 1 and t < 6000 for _, cancelled, t in rows)
    assert result["execution"]["speculative_timesteps"] == sum(t for *_, t in rows)


@pytest.mark.slow
def test_progress_arrives_from_the_workers(tmp_path, toy_manager, ray_executor):
    data = _noisy()

    def progress(into):
        def listen(event):
            if isinstance(event, AttemptProgressed) and event.mean_return is not None:
                into.append((event.task.label, event.timesteps, round(event.mean_return, 6)))

        return listen

    local: list = []
    remote: list = []
    _run(data, tmp_path / "serial", toy_manager, SerialExecutor(), "direct", [progress(local)])
    _run(data, tmp_path / "ray", toy_manager, ray_executor, "direct", [progress(remote)])
    assert local and sorted(remote) == sorted(local)  # every evaluation, as in this process


@pytest.mark.slow
def test_attempt_timeout_stops_the_attempt_and_names_the_task(tmp_path, toy_manager, ray_cluster):
    from acg_core.execution.ray.executor import RayExecutor

    data = _race()
    data["learner"]["seconds_per_eval"] = 0.05  # M_0 from scratch: 10 evaluations, 0.5 s
    cfg = parse_config(data, path="test.toml")
    deaf = replace(
        build_components(cfg, toy_manager),
        learner=_deaf_learner(seconds_per_eval=0.05, unsolvable=["0.25"]),
    )
    for name, executor, components in (
        ("serial", SerialExecutor(attempt_timeout=0.2), None),
        ("ray", RayExecutor(attempt_timeout=0.2, cancel_grace=1.0), None),
        ("ray-deaf", RayExecutor(attempt_timeout=0.2, cancel_grace=1.0), deaf),
    ):
        with executor:
            result = _run(data, tmp_path / name, toy_manager, executor, components=components)
        assert result["status"] == "failed", name
        assert result["error"].startswith("attempt on 0 (iteration 0) raised: TimeoutError"), name
        assert "run.attempt_timeout = 0.2 s" in result["error"], name


@pytest.mark.slow
def test_a_killed_worker_is_retried_with_the_same_seed(tmp_path, toy_manager, ray_executor):
    data = _noisy()
    data["learner"]["seconds_per_eval"] = 0.03  # the target from 0-0: 15 evaluations, 0.45 s
    reference = _run(data, tmp_path / "serial", toy_manager, SerialExecutor())
    killed: list[int] = []

    def kill_the_target(event):
        """Kill the worker training the target in iteration 1, early in its attempt."""
        if killed or not isinstance(event, AttemptProgressed) or event.iteration != 1:
            return
        pid = ray_executor.pids.get(("plan", 1, "2-2"))
        if event.task.label == "2-2" and pid is not None and event.timesteps <= 500:
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    result = _run(data, tmp_path / "ray", toy_manager, ray_executor, listeners=[kill_the_target])
    assert killed and ray_executor.restarts >= 1
    assert result["status"] == "solved", result.get("error")
    assert _strip(result) == _strip(reference)
    stored = json.loads((tmp_path / "ray" / "curriculum.json").read_text())
    assert [s["label"] for s in stored["curriculum"]] == labels(reference)
