"""Zero-shot screening (docs/algorithm.md, "Zero-shot screening"): the prior evaluated on every
candidate before an iteration trains, shown and recorded, never changing Algorithm 1's result."""

from __future__ import annotations

import dataclasses
import json
import sqlite3
from io import StringIO
from pathlib import Path

import pytest
from acg_toy import ToyLearner
from rich.console import Console

from acg_core.config.components import build_components
from acg_core.config.loader import parse_config
from acg_core.events import (
    IterationStarted,
    PriorScreened,
    ScreeningUnavailable,
    TaskScreened,
)
from acg_core.execution import ProcessExecutor, SerialExecutor
from acg_core.interfaces import Evaluation
from acg_core.report import build_report
from acg_core.results import Curriculum, Execution, IterationRecord, ScreenRow
from acg_core.seeding import derive_seed
from acg_core.session.run import run_method
from acg_core.storage.directory import RunDirectory
from acg_core.storage.store import RunStore
from acg_core.task import Task
from acg_core.testing import check_learner
from acg_core.testing.kit import run_toy, toy_config
from acg_core.testing.learner_checks import check_learner_evaluates
from acg_core.tui.run_view import LiveState, PlainLog, render


class Interrupt(Exception):
    pass


def _config(screen: bool, **learner):
    data = toy_config(
        {"x": 0, "y": 0},
        {"x": 2, "y": 2},
        n=5,
        learner={"noise": 0.2, **learner},
    )
    data["search"] = {"screen": screen}
    return data


def _without_screening(result: dict) -> dict:
    """The result minus what screening adds and what depends on the session."""
    out = json.loads(json.dumps(result))
    for it in out["iterations"]:
        it.pop("screening", None)
    out["execution"].pop("screenings", None)
    out["execution"].pop("screening_eval_timesteps", None)
    out["execution"].pop("reused_attempts", None)
    out["totals"].pop("wall_seconds")
    out.pop("environment", None)
    return out


# -- records --------------------------------------------------------------------------------------
def test_records_round_trip_and_omit_screening_when_absent():
    row = ScreenRow(params={"x": 1.0}, label="1", mean_return=42.5)
    record = IterationRecord(
        iteration=1, prior={"x": 0.0}, prior_label="0", budget=10, attempts=(), screening=(row,)
    )
    data = record.to_json()
    assert data["screening"] == [{"params": {"x": 1.0}, "label": "1", "return": 42.5}]
    assert IterationRecord.from_json(data) == record
    plain = dataclasses.replace(record, screening=())
    assert "screening" not in plain.to_json()
    assert IterationRecord.from_json(plain.to_json()) == plain
    execution = Execution(workers=1, reused_attempts=0, screenings=3, screening_eval_timesteps=30)
    assert Execution.from_json(execution.to_json()) == execution
    assert "screenings" not in Execution(workers=1, reused_attempts=0).to_json()


# -- configuration --------------------------------------------------------------------------------
def test_screen_is_a_boolean_outside_the_fingerprint():
    on, off = parse_config(_config(True)), parse_config(_config(False))
    assert on.screen and not off.screen
    assert not parse_config(toy_config({"x": 0}, {"x": 1})).screen  # the default
    assert on.fingerprint() == off.fingerprint()
    with pytest.raises(Exception, match=r"search\.screen = 'yes': must be true or false"):
        parse_config({**_config(True), "search": {"screen": "yes"}}, path="t.toml")


# -- Algorithm 1's result -------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("alpha, exact_skip", [(-1.0, True), (-0.25, True), (-1.0, False)])
def test_screening_never_changes_the_curriculum(tmp_path, toy_manager, alpha, exact_skip):
    results = {}
    for screen in (False, True):
        data = _config(screen, unsolvable=["1-1.5"])
        data["cost"]["alpha"] = alpha
        data["search"]["exact_skip"] = exact_skip
        results[screen] = run_toy(data, tmp_path / str(screen), toy_manager)
    assert len(results[True]["iterations"]) >= 2
    assert _without_screening(results[True]) == _without_screening(results[False])
    assert all("screening" not in it for it in results[False]["iterations"])
    assert "screenings" not in results[False]["execution"]


def test_every_candidate_is_screened_with_its_attempts_seed(tmp_path, toy_manager):
    events = []
    result = run_toy(_config(True), tmp_path / "r", toy_manager, listeners=[events.append])
    started = {e.iteration: e.candidates for e in events if isinstance(e, IterationStarted)}
    learner = ToyLearner(noise=0.2)
    for it in result["iterations"]:
        prior = Task.of(it["prior"])
        rows = {r["label"]: r["return"] for r in it["screening"]}
        assert set(rows) == {t.label for t in started[it["iteration"]]}  # every candidate
        for task in started[it["iteration"]]:
            seed = derive_seed(0, it["iteration"], task.label)  # the attempt's seed
            assert rows[task.label] == learner.zero_shot_return(task, prior, 100.0, seed)
    evaluations = sum(len(it["screening"]) for it in result["iterations"])
    assert result["execution"]["screenings"] == evaluations
    assert result["execution"]["screening_eval_timesteps"] == 100 * evaluations  # eval_every
    assert result["totals"]["eval_timesteps"] == 0  # screening is not counted in the totals


@pytest.mark.slow
def test_two_workers_screen_the_same(tmp_path, toy_manager):
    one = run_toy(_config(True), tmp_path / "one", toy_manager)
    two = run_toy(_config(True), tmp_path / "two", toy_manager, workers=2)
    assert [it["screening"] for it in one["iterations"]] == [
        it["screening"] for it in two["iterations"]
    ]


def test_process_executor_evaluates_like_the_serial_one(tmp_path, toy_manager):
    """The executor path itself: jobs spread over workers, each committed as it finishes."""
    cfg = parse_config(_config(True))
    run_toy(_config(True), tmp_path / "r", toy_manager)
    store = RunStore(RunDirectory(tmp_path / "r"), cfg.fingerprint(), cfg.to_dict(), resume=True)
    stored = store.screenings("plan")
    store.close()
    from acg_core.execution.screening import ScreeningJob
    from acg_core.interfaces import AttemptSpec
    from acg_core.results.screening import screening_key

    c = build_components(cfg, toy_manager)
    prior_file = next((tmp_path / "r" / "policies" / "initial").iterdir())
    jobs = []
    for s in stored[:6]:
        spec = AttemptSpec(s.task, 1500, s.seed, 100.0, "unused", str(prior_file), s.prior)
        key = screening_key(s.iteration, s.task, s.prior, s.seed)
        jobs.append(ScreeningJob("plan", s.iteration, spec, c.learner, c.env_factory(s.task), key))
    jobs = [j for j in jobs if j.iteration == 1]
    assert jobs
    emitted: list = []
    serial = SerialExecutor().evaluate(jobs, emitted.append)
    with ProcessExecutor(2) as ex:
        parallel = ex.evaluate(jobs, emitted.append)
    assert [s.mean_return for s in serial] == [s.mean_return for s in parallel]
    assert len(emitted) == 2 * len(jobs) and all(isinstance(e, TaskScreened) for e in emitted)


# -- resume ---------------------------------------------------------------------------------------
def test_resume_redoes_no_finished_screening(tmp_path, toy_manager):
    fresh = run_toy(_config(True), tmp_path / "fresh", toy_manager)
    done = []

    def interrupt_in_iteration_two(event):
        if isinstance(event, TaskScreened) and event.screening.iteration == 2:
            done.append(event.screening.label)
            if len(done) == 3:
                raise Interrupt

    with pytest.raises(Interrupt):
        run_toy(
            _config(True), tmp_path / "run", toy_manager, listeners=[interrupt_in_iteration_two]
        )
    with sqlite3.connect(tmp_path / "run" / "run.sqlite") as db:
        committed = db.execute("SELECT COUNT(*) FROM screenings WHERE iteration = 2").fetchone()
    assert committed[0] == 3  # each committed as it finished

    events = []
    resumed = run_toy(
        _config(True), tmp_path / "run", toy_manager, resume=True, listeners=[events.append]
    )
    rerun_in_two = [
        e.screening.label
        for e in events
        if isinstance(e, TaskScreened) and not e.reused and e.screening.iteration == 2
    ]
    assert not set(rerun_in_two) & set(done)
    assert all(
        e.reused for e in events if isinstance(e, TaskScreened) and e.screening.iteration == 1
    )
    lines = [e.describe() for e in events if isinstance(e, PriorScreened)]
    assert "reused=3" in lines[1]
    assert [it["screening"] for it in resumed["iterations"]] == [
        it["screening"] for it in fresh["iterations"]
    ]
    assert _without_screening(resumed) == _without_screening(fresh)
    assert resumed["execution"]["screenings"] == fresh["execution"]["screenings"]


# -- a learner without the capability -------------------------------------------------------------
class _NoEvaluate(ToyLearner):
    @property
    def evaluates(self) -> bool:
        return False


def test_a_learner_without_evaluate_runs_unscreened_with_a_note(tmp_path, toy_manager):
    cfg = parse_config(_config(True), path="t.toml")
    components = dataclasses.replace(build_components(cfg, toy_manager), learner=_NoEvaluate())
    out = StringIO()
    result = run_method(
        cfg, tmp_path / "r", "plan", components=components, listeners=[PlainLog(out)]
    )
    assert isinstance(result, Curriculum) and result.status == "solved"
    notes = [line for line in out.getvalue().splitlines() if "screening off" in line]
    assert len(notes) == 1 and "does not offer evaluate()" in notes[0]
    assert "prior screened" not in out.getvalue()
    assert all(not it.screening for it in result.iterations)
    assert result.execution is not None and result.execution.screenings is None


def test_learner_default_does_not_offer_evaluate():
    from acg_core.interfaces import Learner

    class Bare(Learner):
        def learn(self, spec, make_env, context):  # pragma: no cover - never called
            raise AssertionError

    assert not Bare().evaluates and ToyLearner().evaluates
    with pytest.raises(NotImplementedError):
        Bare().evaluate(None, None)  # type: ignore[arg-type]


# -- the contract check can fail ------------------------------------------------------------------
class _Drifting(ToyLearner):
    """evaluate() is not the attempt's own t = 0 evaluation."""

    def learn(self, spec, make_env, context):
        out = super().learn(spec, make_env, context)
        return dataclasses.replace(out, curve=((0, 1.0), *out.curve))

    def evaluate(self, spec, make_env):
        return Evaluation(mean_return=2.0, eval_timesteps=10)


class _Unseeded(ToyLearner):
    calls = 0

    def evaluate(self, spec, make_env):
        _Unseeded.calls += 1
        return Evaluation(mean_return=float(_Unseeded.calls), eval_timesteps=10)


class _Silent(ToyLearner):
    def evaluate(self, spec, make_env):
        return Evaluation(mean_return=1.0, eval_timesteps=0)


class _Writer(ToyLearner):
    def evaluate(self, spec, make_env):
        Path(spec.policy_path + ".x").write_text("")
        return super().evaluate(spec, make_env)


@pytest.mark.parametrize(
    "learner, message",
    [
        (_Drifting(), "must be that evaluation"),
        (_Unseeded(), "seed the evaluation"),
        (_Silent(), r"steps it took \(> 0\)"),
        (_Writer(), "wrote a file"),
    ],
)
def test_the_evaluate_check_catches_broken_learners(tmp_path, learner, message):
    from acg_toy import ToyParametriser, ToySimulator

    from acg_core.interfaces import EnvFactory

    task = Task.of({"x": 1.0})
    factory = EnvFactory(ToySimulator(), task, ToyParametriser().physics(task))
    with pytest.raises(AssertionError, match=message):
        check_learner_evaluates(learner, factory, tmp_path, 500, 0.0)
    check_learner(ToyLearner(), factory, tmp_path / "ok", budget=500)  # the real one passes


def test_an_evaluation_that_raises_is_shown_not_fatal(tmp_path, toy_manager):
    class Broken(ToyLearner):
        def evaluate(self, spec, make_env):
            raise RuntimeError("no screen today")

    cfg = parse_config(_config(True), path="t.toml")
    components = dataclasses.replace(build_components(cfg, toy_manager), learner=Broken())
    out = StringIO()
    result = run_method(
        cfg, tmp_path / "r", "plan", components=components, listeners=[PlainLog(out)]
    )
    assert isinstance(result, Curriculum) and result.status == "solved"
    assert "failed=" in out.getvalue() and all(not it.screening for it in result.iterations)


# -- the live view, the report, old stores ---------------------------------------------------------
def test_live_view_draws_the_prior_returns(tmp_path, toy_manager):
    state = LiveState(now=0.0)

    def stop_after_screening(event):
        state.apply(event)
        if isinstance(event, PriorScreened) and event.iteration == 2:
            raise Interrupt

    with pytest.raises(Interrupt):
        run_toy(_config(True), tmp_path / "r", toy_manager, listeners=[stop_after_screening])
    console = Console(file=StringIO(), width=120, color_system=None)
    console.print(render(state))
    text = console.file.getvalue()
    assert "zero-shot: the prior" in text
    shown = {s.label: s.mean_return for s in state.screening.values()}
    assert len(shown) >= 3 and all(s.iteration == 2 for s in state.screening.values())
    best = max(shown.values())
    assert f"{best:.0f}" in text
    assert "screened on" in text  # the last-event line


@pytest.mark.slow
def test_report_draws_one_screening_map_per_iteration(tmp_path, toy_manager):
    result = run_toy(_config(True), tmp_path / "on", toy_manager)
    report = build_report(tmp_path / "on")
    names = sorted(p.name for p in report.files if p.name.startswith("screening_"))
    assert names == [f"screening_seed0_{it['iteration']}.png" for it in result["iterations"]]
    run_toy(_config(False), tmp_path / "off", toy_manager)
    assert not [p for p in build_report(tmp_path / "off").files if "screening" in p.name]


def test_a_store_older_than_screening_reads_none(tmp_path):
    cfg = parse_config(_config(True))
    store = RunStore(RunDirectory(tmp_path / "r"), cfg.fingerprint(), cfg.to_dict())
    store.close()
    with sqlite3.connect(tmp_path / "r" / "run.sqlite") as db:
        db.execute("DROP TABLE screenings")
    assert RunStore.read_only(tmp_path / "r").screenings() == []


def test_events_say_and_keep_what_they_should():
    from acg_core.results.screening import Screening

    task, prior = Task.of({"x": 1.0}), Task.of({"x": 0.0})
    ok = Screening("plan", 1, task, prior, 5, 120.0, 40, threshold=100.0)
    low = Screening("plan", 1, Task.of({"x": 2.0}), prior, 6, 3.0, 40, threshold=100.0)
    line = PriorScreened("plan", 1, prior, (ok, low), reused=1, wall_seconds=0.5).describe()
    assert "at_threshold=1" in line and "best=1:120" in line and "eval_timesteps=80" in line

    class Sink:
        def __init__(self):
            self.kept = []

        def record_screening(self, screening):
            self.kept.append(screening)

    sink = Sink()
    TaskScreened(ok).persist(sink)  # type: ignore[arg-type]
    TaskScreened(ok, reused=True).persist(sink)  # type: ignore[arg-type]
    assert sink.kept == [ok]
    assert "does not offer" in ScreeningUnavailable("plan", "mine").describe()


def test_toy_zero_shot_return_stays_below_the_threshold():
    learner = ToyLearner(noise=0.5)
    prior = Task.of({"x": 0.0})
    for x in (0.0, 0.5, 1.0, 3.0):
        assert 0 <= learner.zero_shot_return(Task.of({"x": x}), prior, 100.0, seed=3) < 100.0
    assert learner.zero_shot_return(Task.of({"x": 1.0}), None, 100.0) == 0.0
