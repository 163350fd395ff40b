"""Zero-shot screening through the command line: ``[search] screen`` in a real config file,
the plain log's line, ``curriculum.json``, a bad value, and kill -9 then ``--resume``."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.testing.kit import acg_process, environment

from .test_cli import fast_toy

runner = CliRunner()


def _screened_toy(tmp_path: Path, value: str = "true", delay: str = "0.0") -> Path:
    cfg = fast_toy(tmp_path, **{"seconds_per_eval = 0.0": f"seconds_per_eval = {delay}"})
    cfg.write_text(cfg.read_text() + f"\n[search]\nscreen = {value}\n")
    return cfg


def test_plan_with_screening_logs_and_records_it(tmp_path):
    cfg = _screened_toy(tmp_path)
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "run"), "--plain"])
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "run" / "curriculum.json").read_text())
    lines = [line for line in res.output.splitlines() if "prior screened" in line]
    assert len(lines) == len(data["iterations"]) >= 2
    first = data["iterations"][0]
    assert f"iteration=1 prior=0-0 tasks={len(first['screening'])} reused=0" in lines[0]
    assert len(first["screening"]) == 24  # every candidate of iteration 1
    best = max(first["screening"], key=lambda r: r["return"])
    assert f"best={best['label']}:{best['return']:.6g}" in lines[0]
    total = sum(len(it["screening"]) for it in data["iterations"])
    assert data["execution"]["screenings"] == total
    assert data["execution"]["screening_eval_timesteps"] == 100 * total


def test_screen_must_be_a_boolean(tmp_path):
    cfg = _screened_toy(tmp_path, value='"yes"')
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "run"), "--plain"])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert lines == [
        f"acg: error: {cfg}: search.screen = 'yes': must be true or false (accepted: true or "
        "false (default false: evaluate the prior on every candidate first))"
    ]
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
def test_kill_9_then_resume_gives_the_same_screening(tmp_path):
    cfg = _screened_toy(tmp_path, delay="0.01")
    fresh = runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "fresh"), "--plain"])
    assert fresh.exit_code == 0, fresh.output
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "acg_core.cli", "plan", str(cfg), "--out", str(out), "--plain"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=environment(),
    )
    assert proc.stdout is not None
    deadline = time.time() + 120
    while time.time() < deadline:
        line = proc.stdout.readline()
        if "prior screened" in line and "iteration=2" in line:
            break
    time.sleep(0.3)  # into iteration 2's attempts
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    resumed = acg_process("plan", cfg, "--out", out, "--resume", "--plain", timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    lines = [line for line in resumed.stdout.splitlines() if "prior screened" in line]
    assert "iteration=1 prior=0-0 tasks=24 reused=24" in lines[0]  # nothing evaluated again
    assert "reused=15" in lines[1]
    a = json.loads((tmp_path / "fresh" / "curriculum.json").read_text())
    b = json.loads((out / "curriculum.json").read_text())
    assert [it["screening"] for it in a["iterations"]] == [
        it["screening"] for it in b["iterations"]
    ]
    steps = [(s["label"], s["timesteps"]) for s in a["curriculum"]]
    assert steps == [(s["label"], s["timesteps"]) for s in b["curriculum"]]
    assert a["totals"]["search_timesteps"] == b["totals"]["search_timesteps"]
    assert a["execution"]["screenings"] == b["execution"]["screenings"]
