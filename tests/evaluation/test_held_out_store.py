"""The store's ``held_out`` table (issue 23, item 4): a round trip of
:class:`HeldOutEvaluation` records, made by the first one recorded (a run without
``[evaluation]`` leaves its store as it was), none read from a store without it (the committed
stores open read only, unchanged); evaluations recorded as each finishes, so an interrupted
evaluation keeps what it finished and ``--resume`` runs only the rest."""

from __future__ import annotations

import dataclasses
import hashlib
import shutil
import sqlite3
from pathlib import Path
from typing import Any

import pytest
from acg_toy import ToyLearner

from acg_core.config.components import build_components
from acg_core.config.loader import parse_config
from acg_core.evaluation.run import evaluate_held_out
from acg_core.execution import SerialExecutor
from acg_core.results.held_out import HeldOutEvaluation, held_out_curve
from acg_core.session.run import evaluate_method, open_store, run_method
from acg_core.storage.directory import RunDirectory
from acg_core.storage.store import RunStore
from acg_core.task import Task
from acg_core.testing.kit import config

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = sorted((ROOT / "docs" / "results").rglob("run.sqlite"))


def _evaluation(policy: str = "policies/a.json", x: float = 1.0, **kw: Any) -> HeldOutEvaluation:
    fields: dict[str, Any] = {
        "method": "scratch",
        "timesteps": 500,
        "policy": policy,
        "task": Task.of({"x": x, "y": 0.5}),
        "seed": 11,
        "mean_return": 120.0,
        "eval_timesteps": 100,
        "threshold": 100.0,
        "wall_seconds": 0.25,
    }
    return HeldOutEvaluation(**{**fields, **kw})


def _tables(path: Path) -> set[str]:
    db = sqlite3.connect(path)
    try:
        return {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    finally:
        db.close()


def _store(tmp_path: Path, **evaluation: Any) -> tuple[Any, RunStore]:
    over = {"evaluation": evaluation} if evaluation else {}
    cfg = parse_config(config("toy", **over), path="ev.toml")
    return cfg, open_store(cfg, RunDirectory(tmp_path / "run"))


def test_records_round_trip_by_method_and_key(tmp_path: Path) -> None:
    _, store = _store(tmp_path)
    with store:
        assert store.held_out() == [] and store.held_out_keys() == set()
        first, other = _evaluation(), _evaluation(x=2.0, mean_return=50.0)
        plan = _evaluation(method="plan", timesteps=900)
        for e in (first, other, plan):
            store.record_held_out(e)
        store.record_held_out(dataclasses.replace(first, mean_return=130.0))  # same key
        assert store.held_out("plan") == [plan]
        got = store.held_out("scratch")
        assert sorted(e.task.label for e in got) == ["1-0.5", "2-0.5"]
        assert (
            {e.key for e in store.held_out()}
            == store.held_out_keys()
            == {
                first.key,
                other.key,
                plan.key,
            }
        )
        replaced = next(e for e in got if e.task == first.task)
        assert replaced == dataclasses.replace(first, mean_return=130.0)
    expected = [dataclasses.replace(first, mean_return=130.0), other, plan]
    reread = RunStore.read_only(tmp_path / "run")
    try:
        assert sorted(reread.held_out(), key=lambda e: e.key) == sorted(
            expected, key=lambda e: e.key
        )
        points = held_out_curve(reread.held_out(), "scratch")
        assert [(p.timesteps, p.mastered, p.tasks) for p in points] == [(500, 1, 2)]
    finally:
        reread.close()


def test_a_store_without_evaluations_has_no_table(tmp_path: Path, toy_manager: Any) -> None:
    """A run without [evaluation] (and one with it, before anything is evaluated) leaves no
    held_out table; reading one gives no rows."""
    cfg = parse_config(config("toy"), path="ev.toml")
    run_method(cfg, tmp_path / "run", "scratch", manager=toy_manager, held_out=True)
    assert "held_out" not in _tables(tmp_path / "run" / "run.sqlite")
    assert evaluate_method(cfg, tmp_path / "run", "scratch", manager=toy_manager) is None
    store = RunStore.read_only(tmp_path / "run")
    try:
        assert store.held_out() == [] and store.held_out_keys() == set()
    finally:
        store.close()


@pytest.mark.parametrize("path", COMMITTED[:: max(1, len(COMMITTED) // 6)], ids=str)
def test_committed_stores_open_read_only_unchanged(path: Path) -> None:
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    store = RunStore.read_only(path.parent)
    try:
        assert store.held_out() == [] and store.held_out("plan") == []
    finally:
        store.close()
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before
    assert "held_out" not in _tables(path)


def test_a_committed_store_gains_the_table_on_resume(tmp_path: Path) -> None:
    """A writable open of an old store (``--resume``) adds the table with its first record
    and reads it back; the other tables stay as they were."""
    source = COMMITTED[0]
    copy = tmp_path / "seed"
    shutil.copytree(source.parent, copy)
    store = RunStore.read_only(copy)
    fingerprint, recorded = store.fingerprint, store.config
    store.close()
    store = RunStore(RunDirectory(copy), fingerprint, recorded, resume=True)
    try:
        e = _evaluation(method="plan")
        store.record_held_out(e)
        assert store.held_out() == [e]
    finally:
        store.close()
    assert "held_out" in _tables(copy / "run.sqlite")


class _Interrupting(ToyLearner):
    """The toy learner, interrupted (Ctrl-C) at its ``stop_at``-th evaluation."""

    def __init__(self, stop_at: int) -> None:
        super().__init__()
        self.calls, self.stop_at = 0, stop_at

    def evaluate(self, spec: Any, make_env: Any) -> Any:
        self.calls += 1
        if self.calls == self.stop_at:
            raise KeyboardInterrupt
        return super().evaluate(spec, make_env)


def test_an_interrupted_evaluation_keeps_what_finished_and_resumes(
    tmp_path: Path, toy_manager: Any
) -> None:
    data = config("toy", evaluation={"tasks": "grid", "every": 1000})
    cfg = parse_config(data, path="ev.toml")
    run_method(cfg, tmp_path / "run", "scratch", manager=toy_manager, resume=False)
    comps = build_components(cfg, toy_manager)
    per_policy = len(comps.space)
    interrupted = dataclasses.replace(comps, learner=_Interrupting(stop_at=per_policy + 3))
    store = open_store(cfg, tmp_path / "run", resume=True)
    try:
        with pytest.raises(KeyboardInterrupt):
            evaluate_held_out(interrupted, store, SerialExecutor(), "scratch")
        assert len(store.held_out("scratch")) == per_policy + 2  # each kept as it finished
        done = evaluate_held_out(comps, store, SerialExecutor(), "scratch")
        assert done is not None
        assert done.stored == per_policy + 2
        assert done.ran == len(done.points) * per_policy - done.stored
        assert len(store.held_out("scratch")) == len(done.points) * per_policy
        again = evaluate_held_out(comps, store, SerialExecutor(), "scratch")
        assert again is not None and again.ran == 0 and again.stored == done.stored + done.ran
    finally:
        store.close()
    assert len(done.points) > 2  # checkpoints every 1000 timesteps, and the final policy
