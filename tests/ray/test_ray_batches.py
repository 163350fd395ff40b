"""The Ray executor groups an iteration's attempts for a learner that offers ``learn_batch``:
one Ray task per batch, members committed as they finish, a solved target stops its batch,
the same results as the serial executor."""

from __future__ import annotations

import sqlite3

import pytest

from acg_core.events import AttemptFinished, AttemptStarted
from acg_core.execution import SerialExecutor
from acg_core.testing.kit import labels, toy_config

from ..execution import batch_toy
from .test_ray_executor import _run, _strip

ray = pytest.importorskip("ray")

pytestmark = pytest.mark.timeout(600)


@pytest.fixture
def batch_manager(toy_manager):
    toy_manager.register(batch_toy, "batch-toy")
    return toy_manager


@pytest.fixture(autouse=True)
def _by_value():
    # the test double lives in the tests, which Ray's workers cannot import: send it by value
    ray.cloudpickle.register_pickle_by_value(batch_toy)
    yield
    ray.cloudpickle.unregister_pickle_by_value(batch_toy)


def _order(events):
    """Per iteration, the sequence of 'started'/'finished' events."""
    out: dict[int, list[str]] = {}
    for e in events:
        if isinstance(e, AttemptStarted):
            out.setdefault(e.iteration, []).append("s")
        elif isinstance(e, AttemptFinished):
            out.setdefault(e.attempt.iteration, []).append("f")
    return out


@pytest.mark.slow
def test_batches_on_ray_give_the_serial_results_one_task_per_batch(
    tmp_path, batch_manager, ray_executor
):
    data = toy_config(
        {"x": 0, "y": 0},
        {"x": 2, "y": 2},
        n=5,
        learner={"name": "batch-toy", "noise": 0.2, "batch_size": 3},
    )
    serial = _run(data, tmp_path / "serial", batch_manager, SerialExecutor())
    events: list = []
    on_ray = _run(data, tmp_path / "ray", batch_manager, ray_executor, listeners=[events.append])
    assert _strip(on_ray) == _strip(serial)
    assert len(on_ray["iterations"]) >= 2
    first = _order(events)[1]
    # two slots: two batches of three started together, six members before any finished
    assert len(serial["iterations"][0]["attempts"]) > 6
    assert first[:6] == ["s"] * 6 and first[6] == "f"


@pytest.mark.slow
def test_a_solved_target_stops_the_rest_of_its_batch_on_ray(tmp_path, batch_manager, ray_executor):
    # the target (d=1) is solved at 1200 while the others, unsolvable, still run beside it
    data = toy_config(
        {"x": 0},
        {"x": 1},
        n=5,
        budget=3000,
        learner={
            "name": "batch-toy",
            "unsolvable": ["0.25", "0.5", "0.75"],
            "seconds_per_eval": 0.05,
        },
    )
    serial = _run(data, tmp_path / "serial", batch_manager, SerialExecutor())
    on_ray = _run(data, tmp_path / "ray", batch_manager, ray_executor)
    assert labels(on_ray) == labels(serial) == ["0", "1"]
    assert _strip(on_ray) == _strip(serial)
    with sqlite3.connect(tmp_path / "ray" / "run.sqlite") as db:
        rows = db.execute(
            "SELECT label, cancelled, timesteps, policy FROM attempts WHERE speculative = 1"
        ).fetchall()
    assert sorted(label for label, *_ in rows) == ["0.25", "0.5", "0.75"]
    # stopped through their flags (within a poll of the target), not trained to 3000
    assert all(cancelled == 1 and t < 3000 for _, cancelled, t, _ in rows)
    # their policies came back from the worker into the run directory
    assert all(policy and (tmp_path / "ray" / policy).is_file() for *_, policy in rows)
