"""An interrupted study resumes where it stopped: no finished attempt is redone, and the study
ends as an uninterrupted one does."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest

from acg_core.config.resolve import load_config
from acg_core.errors import StoreError
from acg_core.events import AttemptFinished, AttemptStarted
from acg_core.report import build_report
from acg_core.session.study import RUN_ORDER, Study, parse_methods
from acg_core.storage.store import attempt_key
from acg_core.testing.kit import acg_process, environment

from .helpers import stored_keys, write_config


def _outcomes(record):
    """study.json without wall times (they differ between sessions)."""
    return {
        r["seed"]: {
            m: {k: v for k, v in s.items() if k != "wall_seconds"} for m, s in r["methods"].items()
        }
        for r in record["runs"]
    }


@pytest.mark.slow
def test_listener_interrupt_then_resume_redoes_nothing(tmp_path, toy_manager):
    cfg = load_config(write_config(tmp_path))
    fresh = Study(cfg, 2, tmp_path / "fresh", manager=toy_manager).run().to_json()

    finished, copied = [], []

    def interrupt_after_25(event):
        if isinstance(event, AttemptFinished) and event.reused and "same_as" in event.attempt.info:
            copied.append(event.attempt)  # another method's identical attempt, stored again
        if isinstance(event, AttemptFinished) and not event.reused:
            finished.append(event.attempt)
            if len(finished) == 25:
                raise KeyboardInterrupt

    out = tmp_path / "study"
    with pytest.raises(KeyboardInterrupt):
        Study(cfg, 2, out, manager=toy_manager, listeners=[interrupt_after_25]).run()
    record = json.loads((out / "study.json").read_text())
    assert record["status"] == "incomplete"
    # runs are made method by method (RUN_ORDER), every seed's plan first: the finished ones
    # form a prefix, then the interrupted one, then the pending ones
    order = [(method, run["seed"]) for method in RUN_ORDER for run in record["runs"]]
    states = [
        next(r for r in record["runs"] if r["seed"] == seed)["methods"][method]["status"]
        for method, seed in order
    ]
    cut = states.index("interrupted")
    assert all(s in ("solved", "unsolved", "stuck") for s in states[:cut]), states
    assert all(s == "pending" for s in states[cut + 1 :]), states
    assert order[0] == ("plan", 0) and states[0] == "solved"
    before = stored_keys(out)
    assert copied  # the direct baselines are Algorithm 1's first iterations (same seeds)
    assert len(before) == 25 + len(copied)  # every finished attempt was committed

    # an interrupted study can be reported: what is not finished is excluded and said so
    method, seed = order[cut]
    partial = build_report(out, tmp_path / "partial")
    assert any(f"seed {seed}: {method} has no finished result" in n for n in partial.notes), (
        partial.notes
    )
    row = next(
        r
        for r in json.loads((tmp_path / "partial" / "report.json").read_text())["methods"]
        if r["method"] == method
    )
    assert seed in row["not_finished"]
    assert stored_keys(out) == before  # reporting changed nothing

    with pytest.raises(StoreError, match="--resume"):  # refused without --resume, nothing changed
        Study(cfg, 2, out, manager=toy_manager).run()
    assert stored_keys(out) == before

    started = []

    def keys_started(event):
        if isinstance(event, AttemptStarted):
            started.append(
                attempt_key(
                    event.method, event.iteration, event.task, event.prior, event.budget, event.seed
                )
            )

    resumed = (
        Study(cfg, 2, out, resume=True, manager=toy_manager, listeners=[keys_started])
        .run()
        .to_json()
    )
    assert resumed["status"] == "complete"
    assert not set(started) & set(before)  # no finished attempt redone
    after = stored_keys(out)
    assert {k: after[k] for k in before} == before  # and none rewritten
    assert _outcomes(resumed) == _outcomes(fresh)
    assert resumed["runs"][0]["methods"]["plan"]["wall_seconds"] > 0

    # resuming a finished study runs nothing; more seeds extend it
    started.clear()
    again = (
        Study(cfg, 3, out, resume=True, manager=toy_manager, listeners=[keys_started])
        .run()
        .to_json()
    )
    assert again["seeds"] == [0, 1, 2] and {k: stored_keys(out)[k] for k in after} == after
    assert started and not set(started) & set(after)


def test_resume_refuses_another_configuration(tmp_path, toy_manager):
    cfg = load_config(write_config(tmp_path))
    Study(cfg, 1, tmp_path / "s", manager=toy_manager).run()
    other = load_config(write_config(tmp_path, target={"x": 2.0, "y": 1.0}, name="other.toml"))
    with pytest.raises(StoreError, match="different configuration"):
        Study(other, 1, tmp_path / "s", resume=True, manager=toy_manager).run()


@pytest.mark.slow
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_subprocess_sigint_then_resume(tmp_path, signum, code):
    """A real `acg study` process interrupted with SIGINT (exit 130) or SIGTERM (exit 143)
    stops in order -- study.json written, the interrupted method's wall time kept -- and
    resumes with --resume."""
    cfg = write_config(tmp_path, seconds=0.003)
    out = tmp_path / "study"
    cmd = [
        sys.executable,
        "-m",
        "acg_core.cli",
        "study",
        str(cfg),
        "--seeds",
        "1",
        "--out",
        str(out),
        "--plain",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=environment()
    )
    assert proc.stdout is not None
    seen = 0
    deadline = time.time() + 60
    while time.time() < deadline and seen < 12:
        line = proc.stdout.readline()
        if not line:
            break
        seen += "attempt finished" in line and "reused" not in line
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "continue with --resume" in err and "Traceback" not in err
    record = json.loads((out / "study.json").read_text())
    assert record["status"] == "incomplete"
    cut = [m for r in record["runs"] for m in r["methods"].values() if m["status"] == "interrupted"]
    assert len(cut) == 1 and cut[0]["wall_seconds"] > 0
    before = stored_keys(out)
    assert len(before) >= 12
    done = acg_process(*cmd[3:], "--resume", timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads((out / "study.json").read_text())["status"] == "complete"
    after = stored_keys(out)
    assert {k: after[k] for k in before} == before
    started = sum("attempt started" in line for line in done.stdout.splitlines())
    assert started == len(after) - len(before)  # only the attempts not finished before ran


def test_methods_subset_then_the_rest_equals_a_full_study(tmp_path, toy_manager):
    cfg = load_config(write_config(tmp_path))
    full = Study(cfg, 2, tmp_path / "full", manager=toy_manager).run().to_json()

    out = tmp_path / "parts"
    first = Study(cfg, 2, out, manager=toy_manager, methods=parse_methods("plan, direct"))
    record = first.run().to_json()
    assert record["status"] == "incomplete"
    assert {r["methods"]["scratch"]["status"] for r in record["runs"]} == {"pending"}
    assert not any((out / f"seed-{s}" / "scratch.json").exists() for s in (0, 1))

    rest = Study(cfg, 2, out, manager=toy_manager, resume=True, methods=parse_methods("scratch"))
    record = rest.run().to_json()
    assert record["status"] == "complete"
    assert _outcomes(record) == _outcomes(full)


@pytest.mark.slow
def test_methods_option_refuses_an_unknown_name(tmp_path):
    config = write_config(tmp_path)
    proc = acg_process("study", config, "--methods", "plan,bogus", cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--methods" in lines[0] and "plan,bogus" in lines[0]
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "runs").exists()
