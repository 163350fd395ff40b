"""The live view's text (not its escape codes) and the plain log."""

from __future__ import annotations

import io

from rich.console import Console

from acg_core.events import (
    AttemptFinished,
    AttemptProgressed,
    AttemptStarted,
    IterationFinished,
    IterationStarted,
    RunFinished,
    RunStarted,
    TaskChosen,
    TasksPruned,
)
from acg_core.interfaces import Attempt
from acg_core.task import Dimension, TaskSpace
from acg_core.tui import LiveState, PlainLog, render


def text_of(renderable, width=100) -> str:
    console = Console(file=io.StringIO(), width=width, color_system=None)
    console.print(renderable)
    return console.file.getvalue()


def _attempt(task, solved, timesteps, iteration=1, budget=1000, prior=None):
    return Attempt(
        method="plan",
        iteration=iteration,
        task=task,
        prior=prior,
        budget=budget,
        seed=0,
        solved=solved,
        timesteps=timesteps,
    )


def _events(space: TaskSpace):
    t = space.by_label
    a0 = _attempt(t("0-0"), True, 800, iteration=0)
    return [
        RunStarted("plan", space, 0, 1000, 2),
        IterationStarted("plan", 0, None, (t("0-0"),), 2000),
        AttemptStarted("plan", 0, t("0-0"), None, 2000, 1),
        AttemptFinished(a0),
        IterationFinished("plan", 0, (t("0-0"),), ()),
        IterationStarted("plan", 1, t("0-0"), tuple(x for x in space.tasks if x != t("0-0")), 1000),
        AttemptStarted("plan", 1, t("2-2"), t("0-0"), 1000, 2),
        AttemptFinished(_attempt(t("2-2"), False, 1000)),
        AttemptStarted("plan", 1, t("1-0"), t("0-0"), 1000, 3),
        AttemptFinished(_attempt(t("1-0"), True, 300)),
        AttemptStarted("plan", 1, t("1-1"), t("0-0"), 1000, 4),
        AttemptFinished(_attempt(t("1-1"), True, 900)),
        AttemptStarted("plan", 1, t("0-1"), t("0-0"), 1000, 5),
        AttemptProgressed("plan", 1, t("0-1"), 400, 1000),
    ]


def space2() -> TaskSpace:
    return TaskSpace([Dimension.linspace("x", 0, 2, 3), Dimension.linspace("y", 0, 2, 3)])


def test_grid_shows_each_state():
    space = space2()
    state = LiveState(now=None)
    for e in _events(space):
        state.apply(e)
    state.started = state.clock() - 10
    out = text_of(render(state))
    assert "acg plan · iteration 1 · prior 0-0 · budget 1.0k" in out
    assert "elapsed 0:10" in out and "iteration ends in" in out
    assert "★800" in out  # M_0, on the path
    assert "■■■■" in out  # 2-2 difficult
    assert "300" in out and "900" in out  # solved, with timesteps
    assert "▶ 40%" in out  # 0-1 running
    assert "400/1.0k" in out  # its progress bar
    assert "search timesteps 3.0k" in out and "attempts 4" in out
    # rows are y from top (2) to bottom (0); columns x
    rows = [line.strip() for line in out.splitlines() if line.strip()[:1] in ("0", "1", "2")]
    assert [r[0] for r in rows[1:4]] == ["2", "1", "0"]  # rows[0] is the x header


def test_chosen_and_pruned_cells():
    space = space2()
    state = LiveState()
    for e in _events(space):
        state.apply(e)
    t = space.by_label
    state.apply(AttemptFinished(_attempt(t("0-1"), False, 1000)))
    state.apply(TaskChosen("plan", 1, t("1-1"), -0.4))
    state.apply(TasksPruned("plan", 1, (t("1-0"), t("1-1")), (t("0-2"), t("2-0"))))
    out = text_of(render(state))
    assert out.count("╱╱╱╱") == 3  # 1-0 (solved, removed), 0-2 and 2-0 (not between)
    assert "★900" in out
    assert "path 0-0 → 1-1" in out
    state.apply(RunFinished("plan", "solved", {"totals": {}}))
    assert "solved" in text_of(render(state)).splitlines()[0]


def test_strip_for_one_dimension_and_table_for_three():
    one = TaskSpace([Dimension.linspace("x", 0, 3, 4)])
    state = LiveState()
    state.apply(RunStarted("plan", one, 0, 100, 1))
    out = text_of(render(state))
    assert "x" in out and "◎" in out and out.count("·") >= 3
    three = TaskSpace([Dimension.linspace(n, 0, 1, 2) for n in "abc"])
    state = LiveState()
    state.apply(RunStarted("plan", three, 0, 100, 1))
    out = text_of(render(state))
    assert "0-0-0" in out and "1-1-1" in out and "tasks" in out


def test_plain_log_has_one_line_per_event_and_skips_progress():
    space = space2()
    stream = io.StringIO()
    log = PlainLog(stream)
    events = _events(space)
    for e in events:
        log(e)
    lines = stream.getvalue().splitlines()
    assert len(lines) == len(events) - 1  # the progress event is not logged
    assert "attempt finished" in lines[3] and "task=0-0 solved timesteps=800" in lines[3]
    assert "iteration=1 task=2-2 difficult timesteps=1000" in lines[7]


def test_skipped_cells_and_the_plain_line():
    from acg_core.events import TasksSkipped

    space = space2()
    state = LiveState()
    for e in _events(space):
        state.apply(e)
    t = space.by_label
    event = TasksSkipped("plan", 1, (t("0-2"), t("2-0")))
    state.apply(event)
    out = text_of(render(state))
    assert out.count("skip ") >= 2 and "skipped 2 (could not be chosen)" in out
    log = PlainLog(io.StringIO())
    assert log.line(event).endswith("tasks skipped      iteration=1 skipped=0-2,2-0")


def test_a_box_without_a_grid_lists_the_tasks_attempted():
    """A box without a grid has no cells to draw: the view lists what ran (the target by
    scratch), where it looked up the box's corner tasks before (KeyError)."""
    box = TaskSpace(
        [
            Dimension("x", (0.0, 2.0), low=0.0, high=2.0),
            Dimension("y", (0.0, 2.0), low=0.0, high=2.0),
        ],
        grid=False,
    )
    state = LiveState()
    state.apply(RunStarted("scratch", box, 0, 1000, 1))
    state.apply(IterationStarted("scratch", 0, None, (box.target,), 1000))
    state.apply(AttemptStarted("scratch", 0, box.target, None, 1000, 1))
    out = text_of(render(state))
    assert "tasks" in out and "2-2" in out and "▶" in out
