"""What the live screen shows besides the grid: each running attempt's evaluation returns
beside its bar, and "starting…" from the moment the command starts, before the run's first
event (issue 24, finding 10)."""

from __future__ import annotations

import io
from dataclasses import replace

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
from acg_core.testing.kit import on_a_terminal, write_config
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


@pytest.mark.slow
def test_a_terminal_shows_starting_before_the_run_has_put_itself_together(tmp_path):
    """With two workers the process pool starts before the run's first event: the screen says
    "starting…" from the start, not blank."""
    config = write_config(tmp_path, "toy", run={"workers": 2})
    seen = on_a_terminal(
        "plan", config, "--out", tmp_path / "run", cwd=tmp_path, until="iteration 1"
    )
    text = "".join(t for _, t in seen)
    assert "acg plan · starting…" in text, text[:500]
    assert text.index("starting…") < text.index("iteration 0")
    first = next(at for at, t in seen if t.strip())
    first_run = next(at for at, t in seen if "iteration 0" in t)
    assert first < first_run
