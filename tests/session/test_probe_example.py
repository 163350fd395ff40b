"""examples/probe_transfer.py (how examples/hard.toml was chosen) keeps working: on the toy
family, whose transfer cost grows with the distance, it learns the initial task, probes the
given tasks from that prior or via another task, and rejects a bad task label with exit 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from acg_core.testing.kit import acg_process

ROOT = Path(__file__).parents[2]
SCRIPT = ROOT / "examples" / "probe_transfer.py"
TOY = ROOT / "examples" / "toy.toml"


def _probe(*args: str) -> tuple[int, list[dict], str]:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), str(TOY), *args], capture_output=True, text=True, timeout=120
    )
    return proc.returncode, [json.loads(line) for line in proc.stdout.splitlines()], proc.stderr


def test_probe_from_the_initial_task(tmp_path):
    rc, lines, _ = _probe("--seed", "3", "--out", str(tmp_path), "1-1", "2-2")
    assert rc == 0
    assert [(row["task"], row["prior"]) for row in lines] == [
        ("0-0", "scratch"),
        ("1-1", "0-0"),
        ("2-2", "0-0"),
    ]
    first, near, far = lines
    assert first["budget"] == 6000 and near["budget"] == far["budget"] == 3000
    assert near["solved"] and near["timesteps"] < far["timesteps"]
    assert list(tmp_path.iterdir())  # the policies were written where asked


def test_probe_via_an_intermediate_task():
    rc, lines, _ = _probe("--via", "1-1", "2-2")
    assert rc == 0
    assert [(row["task"], row["prior"]) for row in lines] == [
        ("0-0", "scratch"),
        ("1-1", "0-0"),
        ("2-2", "1-1"),
    ]
    _, direct, _ = _probe("2-2")
    # one unit from 1-1 is cheaper than two units from 0-0 (T = 200 + 1000 d^2 in toy.toml)
    assert lines[2]["timesteps"] < direct[1]["timesteps"]


def test_bad_task_label_is_exit_2():
    for label in ("4", "a-b", "40-4"):
        rc, lines, err = _probe(label)
        assert rc == 2 and lines == [], label
        assert err.count("\n") == 1 and "Traceback" not in err and label.split("-")[0] in err


@pytest.mark.slow
def test_continue_a_stored_direct_attempt_past_its_budget(tmp_path):
    """--continue re-runs a run's attempt from π₀ with a larger budget: the same seed and
    prior, so the curve repeats up to the old budget and the toy's T = 200 + 1000 d² shows
    where it would have been solved (4-4 from 0-0: d² = 32 -> 32,200, seen at the next
    evaluation, every 100 timesteps)."""
    run = tmp_path / "run"
    done = acg_process("plan", TOY, "--out", run, timeout=120)
    assert done.returncode == 0, done.stderr
    rc, lines, _ = _probe("4-4", "--continue", str(run), "--budget", "40000")
    assert rc == 0 and len(lines) == 1
    line = lines[0]
    assert line["stored"] == {"method": "plan", "budget": 3000, "solved": False, "timesteps": 3000}
    assert line["same_curve_to_budget"] is True
    assert line["solved"] and line["timesteps"] == 32300
    rc, _, err = _probe("4-4", "--continue", str(tmp_path / "missing"), "--budget", "40000")
    assert rc == 2 and "not a readable acg run store" in err
