"""What the live screen shows besides the grid: each running attempt's evaluation returns
beside its bar, and "starting…" from the moment the command starts, before the run's first
event (issue 24, finding 10)."""

from __future__ import annotations

import io
import os
import re
import select
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest
from rich.console import Console

from acg_core.events import (
    AttemptFinished,
    AttemptProgressed,
    AttemptStarted,
    IterationStarted,
    RunStarted,
)
from acg_core.interfaces import Attempt
from acg_core.task import Dimension, TaskSpace
from acg_core.testing.kit import write_config
from acg_core.tui import LiveState, PlainLog, render

SPACE = TaskSpace([Dimension.linspace("x", 0, 2, 3), Dimension.linspace("y", 0, 2, 3)])
T = SPACE.by_label


def text_of(renderable, width=140) -> str:
    console = Console(file=io.StringIO(), width=width, color_system=None)
    console.print(renderable)
    return console.file.getvalue()


def test_each_running_attempt_shows_its_last_return_and_the_best():
    state = LiveState(now=0.0)
    state.apply(RunStarted("plan", SPACE, 0, 1000, 2))
    state.apply(IterationStarted("plan", 1, T("0-0"), (T("2-2"), T("1-2")), 1000))
    state.apply(AttemptStarted("plan", 1, T("2-2"), T("0-0"), 1000, 2))
    state.apply(AttemptStarted("plan", 1, T("1-2"), T("0-0"), 1000, 3))
    assert text_of(render(state)).count("return -") == 2  # not evaluated yet
    for t, r in ((0, 812.25), (100, None), (200, 9053.21), (300, 7001.5)):
        state.apply(AttemptProgressed("plan", 1, T("2-2"), t, 1000, r))
    state.apply(AttemptProgressed("plan", 1, T("1-2"), 100, 1000, -3.5))
    lines = text_of(render(state)).splitlines()
    line = next(x for x in lines if x.strip().startswith("2-2"))
    assert "300/1.0k" in line and "return 7001.5 (best 9053.2)" in line
    line = next(x for x in lines if x.strip().startswith("1-2"))
    assert "return -3.5 (best -3.5)" in line


def test_the_plain_log_gives_each_finished_attempt_its_last_return():
    attempt = Attempt(
        method="plan",
        iteration=1,
        task=T("2-2"),
        prior=T("0-0"),
        budget=1000,
        seed=0,
        solved=False,
        timesteps=1000,
        curve=((0, 12.5), (500, 80.25), (1000, 61.0)),
        wall_seconds=3.0,
    )
    line = PlainLog(io.StringIO()).line(AttemptFinished(attempt))
    assert line is not None and "difficult timesteps=1000 return=61 wall=3.00s" in line
    unevaluated = PlainLog(io.StringIO()).line(AttemptFinished(replace(attempt, curve=())))
    assert unevaluated is not None and "return=" not in unevaluated


def test_the_first_frame_says_starting_before_any_event():
    state = LiveState(title="acg plan", now=2.0)
    state.started = 0.0
    assert text_of(render(state)).startswith("acg plan · starting… 0:02")


def _watch(
    args: list[str], cwd: Path, until: str, timeout: float = 120.0
) -> list[tuple[float, str]]:
    """Run ``acg ARGS`` in a pseudo-terminal; the text it showed (escape codes removed) and
    when, until ``until`` appears."""
    import pty
    import subprocess

    started = time.monotonic()
    fd, child_end = pty.openpty()
    env = {**os.environ, "COLUMNS": "120", "LINES": "40", "TERM": "xterm-256color"}
    child = subprocess.Popen(
        [sys.executable, "-m", "acg_core.cli", *args],
        stdin=child_end,
        stdout=child_end,
        stderr=child_end,
        cwd=cwd,
        env=env,
        start_new_session=True,
    )
    os.close(child_end)
    seen: list[tuple[float, str]] = []
    try:
        while time.monotonic() - started < timeout:
            ready, _, _ = select.select([fd], [], [], 0.1)
            if not ready:
                continue
            try:
                data = os.read(fd, 65536)
            except OSError:
                break
            if not data:
                break
            text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", data.decode("utf-8", "replace"))
            seen.append((time.monotonic() - started, text))
            if until in "".join(t for _, t in seen):
                break
    finally:
        child.kill()
        child.wait()
        os.close(fd)
    return seen


@pytest.mark.slow
def test_a_terminal_shows_starting_before_the_run_has_put_itself_together(tmp_path):
    """With two workers the process pool starts before the run's first event: the screen says
    "starting…" from the start, not blank."""
    config = write_config(tmp_path, "toy", run={"workers": 2})
    seen = _watch(["plan", str(config), "--out", str(tmp_path / "run")], tmp_path, "iteration 1")
    text = "".join(t for _, t in seen)
    assert "acg plan · starting…" in text, text[:500]
    assert text.index("starting…") < text.index("iteration 0")
    first = next(at for at, t in seen if t.strip())
    first_run = next(at for at, t in seen if "iteration 0" in t)
    assert first < first_run
