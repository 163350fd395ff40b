"""``batched-ddpg`` through the CLI and the run service: ``acg plan`` end to end (a real
subprocess, the learner found through the ``acg`` entry point of this package, real MuJoCo,
policy files transferred between iterations), ``acg plugins check``, a bad option, and a batch
interrupted mid-way and resumed."""

from __future__ import annotations

import json
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("jax")

from acg_core.config.loader import parse_config
from acg_core.events import AttemptFinished, AttemptStarted
from acg_core.session.run import run_method
from acg_core.testing.kit import config, to_toml

pytestmark = pytest.mark.slow


#: tiny budgets: every evaluation solves (threshold -1e9), so this is about the plumbing
def _config(workers: int, **overrides: dict) -> dict:
    """The kit's ``tiny-batched`` (``batched-ddpg``, 4 lanes, ``evaluate_prior = false``: the
    transfers train up to their first evaluation) with ``[run] workers``."""
    run = {"workers": workers, **overrides.pop("run", {})}
    return config("tiny-batched", run=run, **overrides)


def _acg(*args: str, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    """The installed ``acg`` command (the entry points as ``pip install`` declared them)."""
    exe = shutil.which("acg", path=str(Path(sys.executable).parent)) or "acg"
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=timeout)


def _plan(
    tmp_path: Path, workers: int, name: str, *extra: str
) -> tuple[subprocess.CompletedProcess[str], Path]:
    config = tmp_path / f"{name}.toml"
    config.write_text(to_toml(_config(workers)))
    out = tmp_path / name
    return _acg("plan", str(config), "--out", str(out), "--plain", *extra), out


def _iteration_one(out: Path) -> list[tuple[str, int]]:
    with sqlite3.connect(out / "run.sqlite") as db:
        rows = db.execute("SELECT label, timesteps FROM attempts WHERE iteration = 1").fetchall()
    return sorted(rows)


def test_acg_plan_with_the_batched_learner_serial_and_on_two_workers(tmp_path):
    proc, out = _plan(tmp_path, 1, "serial")
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads((out / "curriculum.json").read_text())
    assert result["status"] == "solved"
    assert [s["label"] for s in result["curriculum"]] == ["0.3-0.3", "0.5-0.5"]
    for step in result["curriculum"]:
        policy = out / step["policy"]
        assert policy.suffix == ".npz"
        with np.load(policy, allow_pickle=False) as data:  # pickle-free
            assert "__header__" in data.files
    # the iteration's three candidates ran as one batch: the target, solved at its first
    # evaluation, and the two beside it, stopped at that same step
    assert _iteration_one(out) == [("0.3-0.5", 100), ("0.5-0.3", 100), ("0.5-0.5", 100)]

    proc2, out2 = _plan(tmp_path, 2, "pool")
    assert proc2.returncode == 0, proc2.stderr[-2000:]
    again = json.loads((out2 / "curriculum.json").read_text())
    assert [(s["label"], s["timesteps"]) for s in again["curriculum"]] == [
        (s["label"], s["timesteps"]) for s in result["curriculum"]
    ]
    assert again["totals"]["path_timesteps"] == result["totals"]["path_timesteps"]
    # two workers: the iteration as two batches at once (batch_attempts = 0: a share each), the
    # target's and the other; the other's members are stopped whenever the target is solved
    rows = dict(_iteration_one(out2))
    assert rows["0.5-0.5"] == 100 and set(rows) <= {"0.3-0.5", "0.5-0.3", "0.5-0.5"}


def _same_run(a: Path, b: Path) -> None:
    ra, rb = (json.loads((d / "curriculum.json").read_text()) for d in (a, b))
    assert ra["status"] == rb["status"] == "solved"
    assert [(s["label"], s["timesteps"]) for s in ra["curriculum"]] == [
        (s["label"], s["timesteps"]) for s in rb["curriculum"]
    ]
    # with two workers the iteration is two batches at once; the one without the target is
    # stopped whenever the target is solved, so only the target's attempt is compared
    assert dict(_iteration_one(a))["0.5-0.5"] == dict(_iteration_one(b))["0.5-0.5"] == 100
    for step in ra["curriculum"]:  # the same weights, written by the driver
        assert (a / step["policy"]).read_bytes() == (b / step["policy"]).read_bytes()


def test_acg_plan_with_the_batched_learner_on_ray(tmp_path):
    pytest.importorskip("ray")
    proc, serial = _plan(tmp_path, 1, "serial")
    assert proc.returncode == 0, proc.stderr[-2000:]
    proc, on_ray = _plan(tmp_path, 2, "ray", "--executor", "ray")
    assert proc.returncode == 0, proc.stderr[-2000:]
    _same_run(on_ray, serial)


def test_acg_plugins_check_batched_ddpg_passes():
    proc = _acg("plugins", "check", "batched-ddpg", "--budget", "200")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "ok   check_learner_batches" in proc.stdout
    assert "ok   check_learner_batch_cancels" in proc.stdout
    assert "all checks passed" in proc.stdout


def test_a_bad_option_is_one_line_and_exit_2(tmp_path):
    config = tmp_path / "bad.toml"
    config.write_text(to_toml(_config(1, learner={"lanes": 0})))
    proc = _acg("config", "check", str(config), timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "lanes" in lines[0] and "bad.toml" in lines[0] and "0" in lines[0]
    assert "Traceback" not in proc.stderr


# -- resume ----------------------------------------------------------------------------------
# Longer poles fall more slowly, so a prior's return grows with the lengths (about 15.4 on
# 0.3-0.3, 16.0 on 0.3-0.5, 16.6 on 0.5-0.3 and 16.7 on 0.5-0.5 with these budgets). With the
# threshold between, iteration 1 is a batch whose members finish at different times: 0.5-0.3
# is solved by the prior at t = 0, the target 0.3-0.3 and 0.3-0.5 train their whole budget.
RESUME = {
    **_config(1),
    "space": {
        "initial": {"length1": 0.5, "length2": 0.5},
        "target": {"length1": 0.3, "length2": 0.3},
        "n": 2,
    },
}
RESUME["run"] = {**RESUME["run"], "threshold": 16.3, "budget": 300}
RESUME["learner"] = {**RESUME["learner"], "evaluate_prior": True}


class Interrupt(Exception):
    pass


def _strip(result):
    out = json.loads(json.dumps(result.to_json()))
    out.pop("environment", None)
    out.pop("execution", None)
    out["totals"].pop("wall_seconds", None)
    return out


def test_a_batch_interrupted_mid_way_keeps_its_finished_members_and_resumes(tmp_path):
    config = parse_config(RESUME, path="resume.toml")
    started_fresh: list[tuple[int, str]] = []
    fresh = run_method(
        config,
        tmp_path / "fresh",
        "plan",
        listeners=[
            lambda e: (
                isinstance(e, AttemptStarted) and started_fresh.append((e.iteration, e.task.label))
            )
        ],
    )
    first = next(i for i in fresh.to_json()["iterations"] if i["iteration"] == 1)
    solved = {a["label"]: a["solved"] for a in first["attempts"]}
    assert solved == {"0.3-0.3": False, "0.3-0.5": False, "0.5-0.3": True}, solved

    finished: list[str] = []

    def stop_after_two_of_iteration_one(event):
        if isinstance(event, AttemptFinished) and event.attempt.iteration == 1:
            finished.append(event.attempt.label)
            if len(finished) == 2:
                raise Interrupt

    with pytest.raises(Interrupt):
        run_method(config, tmp_path / "run", "plan", listeners=[stop_after_two_of_iteration_one])
    assert finished[0] == "0.5-0.3"  # solved by the prior, yielded before the others trained
    with sqlite3.connect(tmp_path / "run" / "run.sqlite") as db:
        stored = {r[0] for r in db.execute("SELECT label FROM attempts WHERE iteration = 1")}
    assert stored == set(finished)  # each committed as it finished

    started: list[tuple[int, str]] = []
    resumed = run_method(
        config,
        tmp_path / "run",
        "plan",
        resume=True,
        listeners=[
            lambda e: isinstance(e, AttemptStarted) and started.append((e.iteration, e.task.label))
        ],
    )
    assert not {(1, label) for label in finished} & set(started)  # finished members not redone
    rest = {(1, label) for label in solved} - {(1, label) for label in finished}
    assert rest <= set(started)  # the rest of the batch ran again
    assert len(started) == len(started_fresh) - 1 - len(finished)  # π₀ reused too
    assert _strip(resumed) == _strip(fresh)
