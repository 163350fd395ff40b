"""The local process pool is concurrent: several engines (a study's seeds, one thread each) run
on one :class:`ProcessExecutor` at once, sharing its ``workers`` slots, each hearing only its own
attempts, each retrying its own attempts once when a worker dies, all stopped by ``abort()``;
and a study on it runs its seeds at once with the results of seed by seed."""

from __future__ import annotations

import json
import os
import threading
import time
import uuid
from pathlib import Path
from typing import Any

import pytest
from acg_toy import ToyLearner

from acg_core.config.loader import parse_config
from acg_core.config.resolve import load_config
from acg_core.events import AttemptFinished, AttemptProgressed, AttemptStarted, Event
from acg_core.execution import ProcessExecutor, SerialExecutor
from acg_core.interfaces import AttemptContext, AttemptOutcome, AttemptSpec, EnvFactory
from acg_core.plugin import Registry, impl
from acg_core.session.run import run_method
from acg_core.session.study import Study
from acg_core.testing.kit import toy_config

from ..study.helpers import store_rows, write_config

pytestmark = pytest.mark.timeout(300)


class WatchedLearner(ToyLearner):
    """The toy learner writing each of its attempts' wall-clock start and end (and its process)
    into ``folder``; with ``die_on``, its first attempt on that task kills its worker process
    (``os._exit``) ``die_after`` seconds in, unless ``marker`` exists (written first)."""

    def __init__(
        self,
        folder: str = "",
        die_on: str = "",
        marker: str = "",
        die_after: float = 0.3,
        **toy: Any,
    ) -> None:
        super().__init__(**toy)
        self.folder, self.die_on, self.marker, self.die_after = folder, die_on, marker, die_after

    def learn(
        self, spec: AttemptSpec, make_env: EnvFactory, context: AttemptContext
    ) -> AttemptOutcome:
        start = time.time()
        if spec.task.label == self.die_on and not Path(self.marker).exists():
            Path(self.marker).write_text(str(os.getpid()))
            time.sleep(self.die_after)
            os._exit(1)
        outcome = super().learn(spec, make_env, context)
        record = {"label": spec.task.label, "start": start, "end": time.time(), "pid": os.getpid()}
        if self.folder:
            (Path(self.folder) / f"{uuid.uuid4().hex}.json").write_text(json.dumps(record))
        return outcome


@impl
def acg_register_learners(register: Registry) -> None:
    register.add("watched", WatchedLearner, description="the toy learner, timed")


@pytest.fixture
def watched_manager(toy_manager):
    import sys

    toy_manager.register(sys.modules[__name__], "watched")
    return toy_manager


def _strip(result: dict[str, Any]) -> dict[str, Any]:
    out = {k: v for k, v in result.items() if k not in ("execution", "environment")}
    out["totals"] = {k: v for k, v in result["totals"].items() if k != "wall_seconds"}
    return out


def _config(folder: Path, budget: int = 1500, n: int = 3, **learner: Any):
    data = toy_config(
        {"x": 0, "y": 0},
        {"x": 2, "y": 2},
        n=n,
        budget=budget,
        learner={"name": "watched", "folder": str(folder), "noise": 0.2, **learner},
    )
    return parse_config(data, path="test.toml")


def _spans(folder: Path) -> list[tuple[float, float]]:
    return [
        (r["start"], r["end"]) for r in (json.loads(p.read_text()) for p in folder.glob("*.json"))
    ]


def _most_at_once(spans: list[tuple[float, float]]) -> int:
    edges = sorted([(s, 1) for s, _ in spans] + [(e, -1) for _, e in spans])  # ends first
    most = now = 0
    for _, step in edges:
        now += step
        most = max(most, now)
    return most


class _Caller(threading.Thread):
    """One engine on the shared executor, in a thread of its own, recording its events."""

    def __init__(self, cfg: Any, folder: Path, method: str, executor: Any, manager: Any) -> None:
        super().__init__(name=f"caller-{folder.name}")
        self.cfg, self.folder, self.method = cfg, folder, method
        self.executor, self.manager = executor, manager
        self.events: list[Event] = []
        self.result: dict[str, Any] | None = None
        self.error: BaseException | None = None

    def run(self) -> None:
        try:
            result = run_method(
                self.cfg,
                self.folder,
                self.method,
                listeners=[self.events.append],
                executor=self.executor,
                manager=self.manager,
            )
            self.result = result.to_json()
        except BaseException as exc:  # the test looks at it (KeyboardInterrupt too)
            self.error = exc


def _both(executor: Any, manager: Any, calls: list[tuple[Any, Path, str]]) -> list[_Caller]:
    callers = [_Caller(cfg, folder, method, executor, manager) for cfg, folder, method in calls]
    for caller in callers:
        caller.start()
    for caller in callers:
        caller.join(240)
    return callers


def test_the_process_pool_is_concurrent_and_the_serial_executor_is_not():
    with ProcessExecutor(2) as executor:
        assert executor.concurrent
    with ProcessExecutor(1) as one:  # --workers 1 with a timeout: seeds one after another
        assert not one.concurrent
    assert not SerialExecutor().concurrent


@pytest.mark.slow
def test_two_callers_share_the_workers_and_hear_only_their_own_attempts(tmp_path, watched_manager):
    spans = tmp_path / "spans"
    spans.mkdir()
    cfgs = [
        _config(spans, budget=1500, seconds_per_eval=0.01),
        _config(spans, budget=1700, seconds_per_eval=0.01),
    ]
    serial = [
        run_method(cfg, tmp_path / f"serial-{i}", "plan", manager=watched_manager).to_json()
        for i, cfg in enumerate(cfgs)
    ]
    for path in spans.glob("*.json"):
        path.unlink()
    with ProcessExecutor(2) as executor:
        callers = _both(
            executor,
            watched_manager,
            [(cfg, tmp_path / f"pool-{i}", "plan") for i, cfg in enumerate(cfgs)],
        )
    for caller in callers:
        assert caller.error is None, caller.error
    assert [_strip(c.result or {}) for c in callers] == [_strip(r) for r in serial]
    assert _most_at_once(_spans(spans)) == 2  # both workers busy at times, never more

    def ident(e: Any) -> tuple[Any, ...]:
        return e.method, e.iteration, e.task.label, e.budget

    for caller in callers:
        mine = {ident(e) for e in caller.events if isinstance(e, AttemptStarted)}
        heard = [ident(e) for e in caller.events if isinstance(e, AttemptProgressed)]
        assert heard and set(heard) <= mine  # its own progress, none of the other's
        # every attempt of its own announced once
        started = [ident(e) for e in caller.events if isinstance(e, AttemptStarted)]
        assert len(started) == len(set(started))


@pytest.mark.slow
def test_a_worker_death_with_two_callers_reruns_each_ones_attempt_once(tmp_path, watched_manager):
    spans = tmp_path / "spans"
    spans.mkdir()
    marker = tmp_path / "died"
    dying = _config(spans, seconds_per_eval=0.01, die_on="2-2", marker=str(marker))
    living = _config(spans, budget=1700, seconds_per_eval=0.01)
    marker.write_text("")  # the reference runs do not die
    reference = [
        run_method(cfg, tmp_path / f"reference-{i}", "scratch", manager=watched_manager)
        for i, cfg in enumerate((dying, living))
    ]
    marker.unlink()
    with ProcessExecutor(2) as executor:
        callers = _both(
            executor,
            watched_manager,
            [(dying, tmp_path / "dying", "scratch"), (living, tmp_path / "living", "scratch")],
        )
        generation = executor.pool.generation
    assert marker.exists()
    assert generation == 1  # one breakage, one new pool, not one per caller
    for caller, ref in zip(callers, reference, strict=True):
        assert caller.error is None, caller.error
        assert caller.result is not None
        assert _strip(caller.result) == _strip(ref.to_json())
        assert not caller.result.get("error")
        started = [e.task.label for e in caller.events if isinstance(e, AttemptStarted)]
        assert len(started) == len(set(started))  # the rerun is not announced again


@pytest.mark.slow
def test_abort_from_another_thread_stops_a_run_which_then_resumes(tmp_path, watched_manager):
    spans = tmp_path / "spans"
    spans.mkdir()
    cfg = _config(spans, n=2, seconds_per_eval=0.3)  # 4 tasks of 10 to 15 evaluations each
    with ProcessExecutor(2) as executor:
        caller = _Caller(cfg, tmp_path / "run", "scratch", executor, watched_manager)
        caller.start()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not any(
            isinstance(e, AttemptProgressed) for e in caller.events
        ):
            time.sleep(0.05)
        aborted = time.monotonic()
        executor.abort()
        caller.join(30)
        assert not caller.is_alive()
        assert time.monotonic() - aborted < 3
    assert isinstance(caller.error, KeyboardInterrupt)
    with ProcessExecutor(2) as executor:
        resumed, fresh = (
            run_method(cfg, tmp_path / d, "scratch", resume=r, executor=executor, manager=m)
            for d, r, m in (("run", True, watched_manager), ("fresh", False, watched_manager))
        )
    assert _strip(resumed.to_json()) == _strip(fresh.to_json())


def _study_record(study_dir: Path) -> dict[str, Any]:
    record = json.loads((study_dir / "study.json").read_text())
    for run in record["runs"]:
        run.pop("wall_seconds")
        for method in run["methods"].values():
            method.pop("wall_seconds", None)
    record.get("totals", {}).pop("wall_seconds", None)
    return {k: v for k, v in record.items() if k not in ("updated", "wall_seconds", "environment")}


def _seed_results(study_dir: Path, seeds: tuple[int, ...]) -> dict[Any, Any]:
    out = {}
    for seed in seeds:
        folder = study_dir / f"seed-{seed}"
        for name in ("scratch.json", "direct.json", "curriculum.json"):
            result = _strip(json.loads((folder / name).read_text()))
            for row in result.get("tasks", ()):
                row["policy"] = (folder / row["policy"]).read_bytes() if row["policy"] else None
            out[(seed, name)] = result
    return out


def _stored_spans(run_dir: Path) -> list[tuple[float, float]]:
    rows = store_rows(run_dir, "SELECT finished_at, wall_seconds FROM attempts")
    return [(end - seconds, end) for end, seconds in rows]


@pytest.mark.slow
def test_a_local_study_runs_its_seeds_at_once_with_the_results_of_seed_by_seed(
    tmp_path, toy_manager
):
    cfg = load_config(write_config(tmp_path, seconds=0.01))
    seeds = (0, 1)
    Study(cfg, 2, tmp_path / "one", manager=toy_manager).run(SerialExecutor())
    with ProcessExecutor(2) as executor:
        record = Study(cfg, 2, tmp_path / "two", manager=toy_manager).run(executor)
    assert record.status == "complete"
    assert _seed_results(tmp_path / "two", seeds) == _seed_results(tmp_path / "one", seeds)
    assert _study_record(tmp_path / "two") == _study_record(tmp_path / "one")
    first, second = (_stored_spans(tmp_path / "two" / f"seed-{s}") for s in seeds)
    overlapping = [(a, b) for a in first for b in second if a[0] < b[1] and b[0] < a[1]]
    assert overlapping  # attempts of both seeds ran at the same time


def test_a_study_of_seeds_at_once_records_its_elapsed_wall_time_not_the_seeds_sum(
    tmp_path, toy_manager
):
    """study.json's ``totals.wall_seconds`` is how long the study took (it was the sum of the
    seeds' wall times: with two seeds side by side about twice the elapsed time), and a
    resume that runs nothing adds nothing."""
    cfg = load_config(write_config(tmp_path, seconds=0.01))
    started = time.perf_counter()
    with ProcessExecutor(2) as executor:
        record = Study(cfg, 2, tmp_path / "s", manager=toy_manager).run(executor)
    elapsed = time.perf_counter() - started
    seeds = sum(run.wall_seconds for run in record.runs)
    assert record.wall_seconds <= elapsed
    assert record.wall_seconds < 0.8 * seeds  # the seeds ran side by side
    stored = json.loads((tmp_path / "s" / "study.json").read_text())
    assert stored["totals"]["wall_seconds"] == record.wall_seconds
    again = Study(cfg, 2, tmp_path / "s", manager=toy_manager, resume=True).run(SerialExecutor())
    assert again.wall_seconds == record.wall_seconds


class _InterruptSeed:
    """A study listener that interrupts (as Ctrl-C would) at seed ``seed``'s ``after``-th
    finished attempt, in that seed's own thread."""

    def __init__(self, seed: int, after: int) -> None:
        self.seed, self.after, self.now, self.count = seed, after, -1, 0

    def focus(self, seed: int, method: str) -> None:
        self.now = seed

    def __call__(self, event: Event) -> None:
        if isinstance(event, AttemptFinished) and self.now == self.seed:
            self.count += 1
            if self.count == self.after:
                raise KeyboardInterrupt


@pytest.mark.slow
def test_an_interrupted_local_study_stops_every_seed_and_resumes(tmp_path, toy_manager):
    cfg = load_config(write_config(tmp_path, seconds=0.01))
    seeds = (0, 1)
    Study(cfg, 2, tmp_path / "one", manager=toy_manager).run(SerialExecutor())
    interrupt = _InterruptSeed(1, after=3)
    with ProcessExecutor(2) as executor:
        study = Study(cfg, 2, tmp_path / "two", manager=toy_manager, listeners=[interrupt])
        with pytest.raises(KeyboardInterrupt):
            study.run(executor)
    stored = json.loads((tmp_path / "two" / "study.json").read_text())
    assert stored["status"] == "incomplete"
    for run in stored["runs"]:  # both seeds were running: both stopped
        assert "interrupted" in {m["status"] for m in run["methods"].values()}, run["seed"]
    with ProcessExecutor(2) as executor:
        record = Study(cfg, 2, tmp_path / "two", manager=toy_manager, resume=True).run(executor)
    assert record.status == "complete"
    assert _seed_results(tmp_path / "two", seeds) == _seed_results(tmp_path / "one", seeds)


@pytest.mark.slow
def test_ctrl_c_of_acg_study_with_two_workers_exits_130_and_resumes(tmp_path):
    import signal
    import subprocess
    import sys

    from acg_core.testing.kit import environment

    cfg = write_config(tmp_path, seconds=0.01)
    out = tmp_path / "study"
    acg = [sys.executable, "-c", "from acg_core.cli.app import main; main()"]
    args = [*acg, "study", str(cfg), "--seeds", "2"]
    args += ["--workers", "2", "--plain", "--out", str(out)]
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=environment(), cwd=root
    )
    assert proc.stdout is not None
    seeds_heard: set[str] = set()
    deadline = time.monotonic() + 120
    while len(seeds_heard) < 2:  # attempts of both seeds finished: they run at once
        line = proc.stdout.readline()
        assert line and time.monotonic() < deadline, "the study ended before it was interrupted"
        assert " method finished " not in line, "seed by seed: one method ended first"
        if "attempt finished" in line:
            seeds_heard |= {w for w in line.split() if w.startswith("seed=")}
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    assert json.loads((out / "study.json").read_text())["status"] == "incomplete"
    done = subprocess.run(
        [*args, "--resume"],
        capture_output=True,
        text=True,
        env=environment(),
        cwd=root,
        timeout=240,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "study.json").read_text())["status"] == "complete"


@pytest.mark.slow
def test_a_hung_attempt_of_one_caller_is_killed_and_the_other_caller_is_unharmed(
    tmp_path, watched_manager, monkeypatch
):
    from acg_core.execution import pool

    from . import hanging

    watched_manager.register(hanging, "hanging")
    monkeypatch.setattr(pool, "GRACE_SECONDS", 1.0)
    marker = tmp_path / "hung-marker"
    hung = parse_config(
        toy_config(
            {"x": 0, "y": 0},
            {"x": 2, "y": 2},
            learner={"name": "hanging", "on": "1-1", "marker": str(marker)},
        ),
        path="hung.toml",
    )
    spans = tmp_path / "spans"
    spans.mkdir()
    living = _config(spans, budget=1700, seconds_per_eval=0.02)
    reference = run_method(living, tmp_path / "reference", "scratch", manager=watched_manager)
    with ProcessExecutor(2, attempt_timeout=1.0) as executor:
        callers = _both(
            executor,
            watched_manager,
            [(hung, tmp_path / "hung", "plan"), (living, tmp_path / "living", "scratch")],
        )
        generation = executor.pool.generation
    assert marker.exists()
    assert generation == 1  # the killed worker's pool, replaced once
    for caller in callers:
        assert caller.error is None, caller.error
    failed, unharmed = (c.result or {} for c in callers)
    assert failed["status"] == "failed"
    assert "run.attempt_timeout = 1 s" in failed["error"], failed["error"]
    assert _strip(unharmed) == _strip(reference.to_json())
