"""The CLI end to end: typer's CliRunner and a real subprocess; bad input gets exit 2 and one
line naming file, key, value and what is accepted."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acg_core.cli import app
from acg_core.testing.kit import environment

ROOT = Path(__file__).parents[2]
TOY = ROOT / "examples" / "toy.toml"
runner = CliRunner()


def fast_toy(tmp_path: Path, **edits: str) -> Path:
    """examples/toy.toml without the live-view delay, with textual replacements."""
    text = TOY.read_text().replace("seconds_per_eval = 0.004", "seconds_per_eval = 0.0")
    for old, new in edits.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "toy.toml"
    path.write_text(text)
    return path


@pytest.mark.slow
def test_plan_writes_curriculum_and_prints_summary(tmp_path):
    cfg = fast_toy(tmp_path)
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "run"), "--plain"])
    assert res.exit_code == 0, res.output
    assert "status: solved" in res.output
    assert "iteration started" in res.output and "task chosen" in res.output  # plain event lines
    data = json.loads((tmp_path / "run" / "curriculum.json").read_text())
    assert data["status"] == "solved"
    assert data["curriculum"][0]["label"] == "0-0" and data["curriculum"][-1]["label"] == "4-4"
    assert "curriculum: " + " → ".join(s["label"] for s in data["curriculum"]) in res.output
    rep = runner.invoke(app, ["report", str(tmp_path / "run")])
    assert rep.exit_code == 0 and "plan: solved" in rep.output


def test_seed_and_workers_options(tmp_path):
    cfg = fast_toy(
        tmp_path, **{"transfer_per_unit = 1000": "transfer_per_unit = 1000\nnoise = 0.2"}
    )
    out = {}
    for w in (1, 2):
        res = runner.invoke(
            app,
            [
                "plan",
                str(cfg),
                "--out",
                str(tmp_path / f"w{w}"),
                "--seed",
                "3",
                "--workers",
                str(w),
                "--plain",
            ],
        )
        assert res.exit_code == 0, res.output
        out[w] = json.loads((tmp_path / f"w{w}" / "curriculum.json").read_text())
    assert out[1]["config"]["seed"] == 3
    assert out[1]["curriculum"] == [dict(s, policy=s["policy"]) for s in out[2]["curriculum"]]
    assert out[1]["iterations"] == out[2]["iterations"]


def test_baselines_and_config_check(tmp_path):
    cfg = fast_toy(tmp_path)
    for kind in ("scratch", "direct"):
        res = runner.invoke(
            app, ["baseline", kind, str(cfg), "--out", str(tmp_path / "b"), "--plain"]
        )
        assert res.exit_code == 0, res.output
        assert json.loads((tmp_path / "b" / f"{kind}.json").read_text())["method"] == kind
    res = runner.invoke(app, ["config", "check", str(cfg)])
    assert res.exit_code == 0 and "25 tasks" in res.output and "learner: toy" in res.output


def test_plugins_list_and_check():
    res = runner.invoke(app, ["plugins", "list", "--json"])
    assert res.exit_code == 0
    data = json.loads(res.output)
    names = {(c["kind"], c["name"]) for c in data["components"]}
    assert {("learner", "toy"), ("cost", "linear"), ("parametriser", "toy")} <= names
    assert all(
        c["distribution"] == "acg" for c in data["components"] if c["name"] in ("toy", "linear")
    )
    res = runner.invoke(app, ["plugins", "check", "toy"])
    assert res.exit_code == 0, res.output
    for kind in ("parametriser", "simulator", "learner"):
        assert f"{kind} 'toy'" in res.output
    assert "FAIL" not in res.output and "all checks passed" in res.output
    res = runner.invoke(app, ["plugins", "check", "linear"])
    assert res.exit_code == 0 and "ok   check_cost_finite" in res.output
    res = runner.invoke(app, ["plugins", "check", "nope"])
    assert res.exit_code == 2 and "no component named 'nope'" in res.output


BAD = [
    # (description, how to make the config, expected pieces of the one-line message)
    ("missing file", None, ["no-such.toml", "no such file"]),
    ("toml syntax", "[run\nbudget = 1", ["not valid TOML"]),
    (
        "unknown plugin",
        ('[learner]\nname = "toy"', '[learner]\nname = "tooy"'),
        ["learner.name = 'tooy'", "unknown learner", "(available: ", "toy)"],
    ),
    ("unknown key", ("seed = 0", "seed = 0\nbugdet = 5"), ["run.bugdet", "unknown key", "budget"]),
    (
        "wrong type",
        ("budget = 3000 ", 'budget = "3000" '),
        ["run.budget = '3000'", "must be an integer"],
    ),
    ("n < 2", ("n = 5 ", "n = 1 "), ["space.n = 1", "must be >= 2"]),
    (
        "initial equals target",
        ("target = { x = 4.0, y = 4.0 }", "target = { x = 0.0, y = 4.0 }"),
        ["space.target.x = 0.0", "equals space.initial.x"],
    ),
    (
        "target outside range",
        ("target = { x = 4.0, y = 4.0 }", "target = { x = 40.0, y = 4.0 }"),
        ["space.target.x = 40.0", "outside the parameter's valid range", "0 to 10"],
    ),
    ("non-positive budget", ("budget = 3000 ", "budget = 0 "), ["run.budget = 0", "must be >= 1"]),
    (
        "unknown plugin option",
        ("eval_every = 100", "eval_every = 100\nevil_every = 3"),
        ["learner.evil_every = 3", "unknown option"],
    ),
    (
        "bad plugin option value",
        ("eval_every = 100", "eval_every = -100"),
        ["learner.eval_every = -100", "integer >= 1"],
    ),
    (
        "unknown dimension",
        (
            "initial = { x = 0.0, y = 0.0 }\ntarget = { x = 4.0, y = 4.0 }",
            "initial = { x = 0.0, q = 0.0 }\ntarget = { x = 4.0, q = 4.0 }",
        ),
        ["space.initial.q", "not a parameter of parametriser 'toy'", "accepted: x, y, z, w"],
    ),
    (
        "dimension missing from target",
        ("target = { x = 4.0, y = 4.0 }", "target = { x = 4.0 }"),
        ["space.target.y", "needs both ends"],
    ),
    ("unknown table", ("[space]", "[spaces]\n[space]"), ["spaces", "unknown table"]),
    ("threshold missing", ("threshold = 100.0 ", ""), ["run.threshold", "is required"]),
    ("max_budget below budget", ("seed = 0", "seed = 0\nmax_budget = 10"), ["run.max_budget = 10"]),
    (
        "bad distance",
        ("n = 5 ", 'n = 5\ndistance = "manhattan" '),
        ["space.distance = 'manhattan'", "euclidean"],
    ),
    (
        "space too large",
        ("n = 5 ", "n = 1000 "),
        ["space.n = 1000", "1000000 tasks", "at most 10000"],
    ),
    (
        "n of a dimension given by values",
        ("n = 5 ", "n = { x = 3 }\nvalues = { x = [0.0, 2.0, 4.0] }"),
        ["space.n.x = 3", "given by space.values"],
    ),
    (
        "values not monotone",
        ("n = 5 ", "values = { x = [0.0, 3.0, 1.0, 4.0] }"),
        ["space.values.x", "monotonically"],
    ),
    (
        "values not starting at initial",
        ("n = 5 ", "values = { x = [1.0, 2.0, 4.0] }"),
        ["space.values.x", "must start with space.initial.x"],
    ),
    (
        "unknown option lists accepted",
        ('[cost]\nname = "linear"', '[cost]\nname = "linear"\ngamma = 2'),
        ["cost.gamma = 2", "unknown option", "accepted: alpha, beta"],
    ),
    (
        "plugin option of the wrong type",
        ("eval_every = 100", "eval_every = 100\nunsolvable = 3"),
        ["learner.unsolvable = 3", "list of task labels"],
    ),
]


@pytest.mark.parametrize("what,edit,pieces", BAD, ids=[b[0] for b in BAD])
def test_bad_config_exits_2_with_one_line(tmp_path, what, edit, pieces):
    if edit is None:
        path = tmp_path / "no-such.toml"
    elif isinstance(edit, str):
        path = tmp_path / "bad.toml"
        path.write_text(edit)
    else:
        path = fast_toy(tmp_path, **{edit[0]: edit[1]})
    for argv in (
        ["plan", str(path), "--out", str(tmp_path / "out"), "--plain"],
        ["config", "check", str(path)],
    ):
        res = runner.invoke(app, argv)
        assert res.exit_code == 2, (what, res.output)
        lines = [line for line in res.output.splitlines() if line.strip()]
        assert len(lines) == 1, res.output
        assert lines[0].startswith("acg: error: ") and str(path) in lines[0]
        for piece in pieces:
            assert piece in lines[0], (piece, lines[0])
        assert "Traceback" not in res.output
    assert not (tmp_path / "out" / "run.sqlite").exists()


def test_bad_command_line_values_and_directories(tmp_path):
    cfg = fast_toy(tmp_path)
    res = runner.invoke(app, ["plan", str(cfg), "--workers", "0", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "--workers = 0" in res.output
    blocker = tmp_path / "file"
    blocker.write_text("")
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(blocker / "sub"), "--plain"])
    assert (
        res.exit_code == 2 and "not writable" in res.output and str(blocker / "sub") in res.output
    )
    assert (
        runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "r"), "--plain"]).exit_code
        == 0
    )
    stored = (tmp_path / "r" / "run.sqlite").read_bytes()
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "r"), "--plain"])
    assert res.exit_code == 2 and "--resume" in res.output
    other = fast_toy(tmp_path, **{"budget = 3000 ": "budget = 2900 "})
    res = runner.invoke(
        app, ["plan", str(other), "--out", str(tmp_path / "r"), "--resume", "--plain"]
    )
    assert res.exit_code == 2 and "different configuration" in res.output
    assert (tmp_path / "r" / "run.sqlite").read_bytes() == stored
    res = runner.invoke(app, ["report", str(tmp_path / "nothing")])
    assert res.exit_code == 2 and "not a run directory" in res.output


def test_failed_run_is_not_rerun_without_resume(tmp_path):
    """A run that failed at M_0 stored only a result; re-running it still needs --resume."""
    cfg = fast_toy(tmp_path, **{"initial_budget = 6000": "initial_budget = 500"})
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "f"), "--plain"])
    assert res.exit_code == 1 and "status: failed" in res.output
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "f"), "--plain"])
    assert res.exit_code == 2 and "--resume" in res.output


@pytest.mark.parametrize("example", sorted(p.name for p in (ROOT / "examples").glob("*.toml")))
def test_every_shipped_example_passes_config_check(example):
    res = runner.invoke(app, ["config", "check", str(ROOT / "examples" / example)])
    assert res.exit_code == 0, res.output
    assert f"{example}: ok" in res.output


def test_simulator_that_cannot_simulate_the_family_is_refused(tmp_path):
    cfg = fast_toy(tmp_path, **{'[simulator]\nname = "toy"': '[simulator]\nname = "mujoco"'})
    for argv in (
        ["config", "check", str(cfg)],
        ["plan", str(cfg), "--out", str(tmp_path / "o"), "--plain"],
    ):
        res = runner.invoke(app, argv)
        assert res.exit_code == 2, res.output
        lines = [line for line in res.output.splitlines() if line.strip()]
        assert len(lines) == 1 and "simulator.name = 'mujoco'" in lines[0]
        assert "cannot build an environment for task 0-0 from parametriser 'toy'" in lines[0]
    assert not (tmp_path / "o").exists()


def test_stuck_run_exits_1(tmp_path):
    cfg = fast_toy(tmp_path, **{"budget = 3000 ": "budget = 1000 "})
    res = runner.invoke(app, ["plan", str(cfg), "--out", str(tmp_path / "s"), "--plain"])
    assert res.exit_code == 1 and "status: stuck" in res.output


def _acg(*args: str, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "acg_core.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=environment(),
        **kw,
    )


@pytest.mark.slow
@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_subprocess_interrupt_then_resume(tmp_path, signum, code):
    """A real `acg plan` process interrupted mid-run (Ctrl-C, or SIGTERM as `kill` and
    schedulers send) resumes without redoing work."""
    cfg = fast_toy(tmp_path, **{"seconds_per_eval = 0.0": "seconds_per_eval = 0.01"})
    out = tmp_path / "run"
    proc = _acg("plan", str(cfg), "--out", str(out), "--plain")
    seen = []
    deadline = time.time() + 60
    assert proc.stdout is not None
    while time.time() < deadline:
        line = proc.stdout.readline()
        seen.append(line)
        if sum("attempt finished" in s for s in seen) >= 5:
            break
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "continue with --resume" in err and "Traceback" not in err
    resumed = _acg("plan", str(cfg), "--out", str(out), "--resume", "--plain")
    stdout, err = resumed.communicate(timeout=120)
    assert resumed.returncode == 0, err
    data = json.loads((out / "curriculum.json").read_text())
    assert data["status"] == "solved" and data["execution"]["reused_attempts"] >= 5
    assert stdout.count("reused") == data["execution"]["reused_attempts"]


@pytest.mark.slow
def test_console_script_runs_the_dry_run_example(tmp_path):
    """The README's dry run, through the installed `acg` script."""
    env = dict(os.environ)
    proc = subprocess.run(
        ["acg", "plan", str(TOY), "--out", str(tmp_path / "toy")],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    assert "wrote" in proc.stdout and (tmp_path / "toy" / "curriculum.json").exists()
