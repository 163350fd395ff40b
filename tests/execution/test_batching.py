"""The batch interface: executors group an iteration's attempts for a learner that offers
``learn_batch``, and every per-attempt behaviour holds per member."""

from __future__ import annotations

import json
import sqlite3

import pytest
from acg_toy import ToyParametriser, ToySimulator

from acg_core.events import AttemptFinished, AttemptStarted
from acg_core.interfaces import EnvFactory
from acg_core.task import Task
from acg_core.testing import LearnerContract
from acg_core.testing.kit import labels, run_toy, toy_config
from acg_core.testing.learner_checks import check_learner_batches

from . import batch_toy
from .batch_toy import BatchToyLearner


class Interrupt(Exception):
    pass


@pytest.fixture
def batch_manager(toy_manager):
    toy_manager.register(batch_toy, "batch-toy")
    return toy_manager


def _strip(result):
    out = json.loads(json.dumps(result))
    out.pop("environment", None)
    out["totals"].pop("wall_seconds", None)
    out.pop("execution", None)
    return out


def _config(**learner):
    return toy_config(
        {"x": 0, "y": 0},
        {"x": 2, "y": 2},
        n=5,
        learner={"name": "batch-toy", "noise": 0.2, **learner},
    )


class TestBatchToyLearner(LearnerContract):
    def make_learner(self):
        return BatchToyLearner(eval_every=50)

    def make_env_factory(self):
        task = Task.of({"x": 1.0, "y": 1.0})
        return EnvFactory(ToySimulator(), task, ToyParametriser().physics(task))


def test_the_batch_check_fails_a_learner_whose_members_depend_on_the_batch(tmp_path):
    class Leaky(BatchToyLearner):
        def learn_batch(self, specs, make_envs, contexts):
            for i, out in super().learn_batch(specs, make_envs, contexts):
                yield (
                    i,
                    out.__class__(
                        **{
                            **out.__dict__,
                            "curve": (
                                *out.curve[:-1],
                                (out.curve[-1][0], out.curve[-1][1] + len(specs) - 1),
                            ),
                        }
                    ),
                )

    task = Task.of({"x": 1.0, "y": 1.0})
    env = EnvFactory(ToySimulator(), task, ToyParametriser().physics(task))
    with pytest.raises(AssertionError, match="depend only on its spec"):
        check_learner_batches(Leaky(eval_every=50), env, tmp_path, 500, 0.0)


def test_batched_runs_give_the_curriculum_of_one_attempt_at_a_time(tmp_path, batch_manager):
    plain = run_toy(_config(name="toy"), tmp_path / "plain", batch_manager)
    batch_toy.CALLS.clear()
    batched = run_toy(_config(), tmp_path / "batched", batch_manager)
    assert _strip(batched)["curriculum"] == _strip(plain)["curriculum"]
    assert labels(batched) == labels(plain)
    assert max(batch_toy.CALLS) > 1  # whole iterations went to learn_batch
    for a, b in zip(batched["iterations"], plain["iterations"], strict=True):
        assert a["chosen_label"] == b["chosen_label"]


def test_batch_size_splits_an_iteration(tmp_path, batch_manager):
    batch_toy.CALLS.clear()
    run_toy(_config(batch_size=3), tmp_path, batch_manager)
    assert max(batch_toy.CALLS) == 3


@pytest.mark.slow
def test_batches_on_two_workers_give_the_same_curriculum(tmp_path, batch_manager):
    one = run_toy(_config(batch_size=4), tmp_path / "one", batch_manager)
    two = run_toy(_config(batch_size=4), tmp_path / "two", batch_manager, workers=2)
    assert _strip(two)["curriculum"] == _strip(one)["curriculum"]
    assert [i["chosen_label"] for i in two["iterations"]] == [
        i["chosen_label"] for i in one["iterations"]
    ]


def test_events_per_member_and_a_solved_target_stops_its_batch(tmp_path, batch_manager):
    # the target (d=1) is solved at 1200 while the others, unsolvable, still run beside it
    cfg = toy_config(
        {"x": 0},
        {"x": 1},
        n=5,
        budget=3000,
        learner={"name": "batch-toy", "unsolvable": ["0.25", "0.5", "0.75"]},
    )
    events = []
    result = run_toy(cfg, tmp_path, batch_manager, listeners=[events.append])
    assert labels(result) == ["0", "1"]
    started = [e.task.label for e in events if isinstance(e, AttemptStarted) and e.iteration == 1]
    finished = [
        e.attempt for e in events if isinstance(e, AttemptFinished) and e.attempt.iteration == 1
    ]
    assert sorted(started) == sorted(a.label for a in finished) == ["0.25", "0.5", "0.75", "1"]
    assert finished[0].label == "1" and finished[0].solved
    others = [a for a in finished if a.label != "1"]
    assert all(a.cancelled and a.timesteps <= 1300 for a in others)  # masked at once
    assert 0 < result["execution"]["speculative_timesteps"] <= 3 * 1300


def test_a_batch_interrupted_mid_way_keeps_its_finished_members(tmp_path, batch_manager):
    every = []
    fresh = run_toy(
        _config(),
        tmp_path / "fresh",
        batch_manager,
        listeners=[lambda e: isinstance(e, AttemptStarted) and every.append(e)],
    )
    finished = []

    def stop_after_three_of_iteration_one(event):
        if isinstance(event, AttemptFinished) and event.attempt.iteration == 1:
            finished.append(event.attempt.label)
            if len(finished) == 3:
                raise Interrupt

    with pytest.raises(Interrupt):
        run_toy(
            _config(),
            tmp_path / "run",
            batch_manager,
            listeners=[stop_after_three_of_iteration_one],
        )
    with sqlite3.connect(tmp_path / "run" / "run.sqlite") as db:
        assert db.execute("SELECT COUNT(*) FROM attempts").fetchone()[0] == 1 + 3
    started = []
    resumed = run_toy(
        _config(),
        tmp_path / "run",
        batch_manager,
        resume=True,
        listeners=[
            lambda e: isinstance(e, AttemptStarted) and started.append((e.iteration, e.task.label))
        ],
    )
    assert resumed["execution"]["reused_attempts"] == 4
    assert not {(1, label) for label in finished} & set(started)  # finished members not redone
    assert len(started) == len(every) - 4
    assert _strip(resumed) == _strip(fresh)


@pytest.mark.slow
def test_a_batch_whose_worker_dies_reruns_its_unfinished_members_once(tmp_path, batch_manager):
    fresh = run_toy(_config(batch_size=4), tmp_path / "fresh", batch_manager, workers=2)
    marker = tmp_path / "worker-died"
    started: list[tuple[int, str]] = []
    finished: list[tuple[int, str]] = []

    def record(event):
        if isinstance(event, AttemptStarted):
            started.append((event.iteration, event.task.label))
        elif isinstance(event, AttemptFinished):
            finished.append((event.attempt.iteration, event.attempt.label))

    died = run_toy(
        _config(batch_size=4, die_after=2, die_marker=str(marker)),
        tmp_path / "died",
        batch_manager,
        workers=2,
        listeners=[record],
    )
    assert marker.exists()  # a worker died in the middle of a batch
    assert _strip(died)["curriculum"] == _strip(fresh)["curriculum"]
    assert len(finished) == len(set(finished))  # no member finished twice
    assert len(started) == len(set(started))  # the rerun is not announced again
    assert not any(a.get("error") for i in died["iterations"] for a in i["attempts"])
