"""What acg prints reads as written (issue 24, finding 11): ``acg --version``; a reader that
closes the pipe early costs nothing; ``acg plugins list`` keeps brackets and whole names at 80
columns; counts agree with their nouns."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from acg_core.events import IterationStarted
from acg_core.formatting import count
from acg_core.task import Task
from acg_core.testing.kit import Project, acg, acg_process, environment, write_config
from acg_core.tui.run_view import LiveState


def test_version_prints_the_installed_version() -> None:
    done = acg("--version")
    assert done.exit_code == 0, done.output
    assert done.output == f"acg {metadata.version('acg')}\n"


def _piped_into_a_closed_reader(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    """``acg ARGS | true``: the reader is gone before acg writes its first line."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "acg_core.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
        env=environment(),
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read()
    proc.wait(timeout=300)
    return subprocess.CompletedProcess(args, proc.returncode, "", err)


@pytest.mark.slow
def test_a_reader_that_closes_early_leaves_the_command_its_own_exit_status(
    tmp_path: Path,
) -> None:
    config = write_config(tmp_path, "toy")
    done = _piped_into_a_closed_reader(["config", "check", str(config)], tmp_path)
    assert (done.returncode, done.stderr) == (0, "")
    # a run piped into `head` goes on to the end: its result is written, its status kept
    done = _piped_into_a_closed_reader(["plan", str(config), "--out", "run", "--plain"], tmp_path)
    assert (done.returncode, done.stderr) == (0, "")
    assert json.loads((tmp_path / "run" / "curriculum.json").read_text())["status"] == "solved"


@pytest.mark.slow
def test_plugins_list_at_80_columns_keeps_brackets_and_whole_names() -> None:
    listed = json.loads(acg_process("plugins", "list", "--json").stdout)["components"]
    done = acg_process("plugins", "list", env={"COLUMNS": "80"})
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert max(len(line.rstrip()) for line in lines) <= 80
    text = " ".join(line.strip() for line in lines)
    assert "[low, high]" in text  # the toy parametriser's description, not rich markup
    assert "acg[batched]" in text  # batched-ddpg's
    rows = [line.split() for line in lines]
    for c in listed:
        assert [c["name"], c["plugin"]] in [row[:2] for row in rows], c  # whole, never cut
        assert c["kind"] in {row[0] for row in rows if len(row) == 1}  # each kind's title
    assert "…" not in "".join(row[0] + row[1] for row in rows if len(row) > 1)


def test_count_agrees_with_its_noun() -> None:
    assert count(1, "candidate") == "1 candidate"
    assert count(0, "candidate") == "0 candidates"
    assert count(2, "attempt") == "2 attempts"
    assert count(1, "curriculum") == "1 curriculum"
    assert count(3, "curriculum") == "3 curricula"


def test_the_live_view_says_one_candidate() -> None:
    state = LiveState()
    state.apply(IterationStarted("plan", 0, None, (Task.of({"x": 0.0}),), 6000))
    assert state.last == "iteration 0: 1 candidate"


@pytest.mark.slow
def test_the_report_says_one_attempt(tmp_path: Path) -> None:
    project = Project(tmp_path, "toy")
    assert project.acg("plan", "CONFIG", "--out", "r", "--plain").exit_code == 0
    done = project.acg("report", "r")
    assert done.exit_code == 0, done.output
    assert "iteration 4 (prior 3-3, budget 3000): 1 attempt, solved 1" in done.output
    assert not re.search(r"\b1 (attempts|candidates|seeds|tasks|files)\b", done.output)


@pytest.mark.slow
def test_the_mjx_example_prints_only_acg_on_stdout() -> None:
    pytest.importorskip("mujoco.mjx", reason="mujoco-mjx not installed (extra acg[mjx])")
    example = Path(__file__).resolve().parents[2] / "examples" / "hard-mjx.toml"
    done = acg_process("config", "check", example)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"{example}: ok\n")  # no "Failed to import warp" first
    assert "warp" not in done.stdout
