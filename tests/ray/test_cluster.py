"""Faults on a multi-node Ray cluster (``ray.cluster_utils.Cluster``: a head without CPUs
and two nodes of one CPU each, on this machine): a node lost mid-attempt, a lost driver
resumed from the run directory, and what the cluster cannot do (exit 2)."""

from __future__ import annotations

import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from acg_core.errors import ConfigError
from acg_core.events import AttemptProgressed
from acg_core.execution import SerialExecutor
from acg_core.testing.kit import acg_process, environment, to_toml

from .test_ray_executor import _noisy, _run, _strip

ray = pytest.importorskip("ray")
from ray.cluster_utils import Cluster  # noqa: E402

pytestmark = pytest.mark.timeout(600)


@pytest.fixture(scope="module")
def cluster():
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    workers = [c.add_node(num_cpus=1) for _ in range(2)]
    ray.init(address=c.address, log_to_driver=False)
    try:
        yield c, workers
    finally:
        ray.shutdown()
        c.shutdown()


@pytest.mark.slow
def test_a_node_lost_mid_attempt_gives_the_same_curriculum(tmp_path, toy_manager, cluster):
    from acg_core.execution.ray.executor import RayExecutor

    c, workers = cluster
    data = _noisy()
    data["learner"]["seconds_per_eval"] = 0.03  # the target from 0-0: 15 evaluations, 0.45 s
    reference = _run(data, tmp_path / "serial", toy_manager, SerialExecutor())
    removed = []
    with RayExecutor(cancel_grace=2.0) as executor:
        assert executor.workers == 2

        def remove_the_targets_node(event):
            if removed or not isinstance(event, AttemptProgressed) or event.task.label != "2-2":
                return
            node_id = executor.nodes.get(("plan", 1, "2-2"))
            node = next((n for n in workers if n.node_id == node_id), None)
            if node is not None and event.timesteps <= 500:
                c.remove_node(node, allow_graceful=False)
                removed.append(node)

        result = _run(
            data, tmp_path / "ray", toy_manager, executor, listeners=[remove_the_targets_node]
        )
        assert removed and executor.restarts >= 1
    assert result["status"] == "solved", result.get("error")
    assert _strip(result) == _strip(reference)


def _cli(*args, cwd):
    return acg_process(*args, cwd=cwd, timeout=300)


@pytest.mark.slow
def test_cpus_per_attempt_larger_than_any_node_is_refused(tmp_path, cluster):
    from acg_core.execution.ray.executor import RayExecutor

    with pytest.raises(ConfigError, match=r"cpus_per_attempt = 2: larger than any node"):
        RayExecutor(cpus_per_attempt=2)
    data = _noisy()
    data["run"]["cpus_per_attempt"] = 2
    (tmp_path / "toy.toml").write_text(to_toml(data))
    c, _ = cluster
    done = _cli(
        "plan",
        "toy.toml",
        "--out",
        "run",
        "--executor",
        "ray",
        "--ray-address",
        c.address,
        cwd=tmp_path,
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "acg: error: toy.toml: run.cpus_per_attempt = 2.0: larger than any"
    )
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "run").exists()  # nothing stored


def _stored(directory):
    try:
        with sqlite3.connect(directory / "run.sqlite") as db:
            return db.execute("SELECT COUNT(*) FROM attempts").fetchone()[0]
    except sqlite3.Error:
        return 0


@pytest.mark.slow
def test_a_lost_driver_resumes_from_the_run_directory(tmp_path, toy_manager, cluster):
    data = _noisy()
    data["learner"]["seconds_per_eval"] = 0.02
    reference = _run(data, tmp_path / "serial", toy_manager, SerialExecutor())
    (tmp_path / "toy.toml").write_text(to_toml(data))
    c, _ = cluster
    driver = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "acg_core.cli",
            "plan",
            "toy.toml",
            "--out",
            "run",
            "--plain",
            "--executor",
            "ray",
            "--ray-address",
            c.address,
        ],
        cwd=tmp_path,
        env=environment(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 240
        while _stored(tmp_path / "run") < 6 and driver.poll() is None:
            assert time.monotonic() < deadline, "the driver stored nothing"
            time.sleep(0.05)
        driver.send_signal(signal.SIGKILL)  # the driver is lost: no clean-up at all
    finally:
        driver.wait(timeout=60)
    assert driver.returncode == -signal.SIGKILL
    assert not (tmp_path / "run" / "curriculum.json").exists()
    done = _cli("plan", "toy.toml", "--out", "run", "--resume", "--plain", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    import json

    resumed = json.loads((tmp_path / "run" / "curriculum.json").read_text())
    assert resumed["execution"]["reused_attempts"] >= 6
    assert _strip(resumed) == _strip(reference)
