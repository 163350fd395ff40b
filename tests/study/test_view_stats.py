"""The study's live view (its text), its plain log, and the report's statistics."""

from __future__ import annotations

import io

import numpy as np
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
from acg_core.report.stats import band, mean_ci, on_grid, t_quantile
from acg_core.session.study import MethodFinished, MethodStarted, StudyFinished, StudyStarted
from acg_core.task import Dimension, TaskSpace
from acg_core.tui import StudyLog, StudyState, render_study


def text_of(renderable, width=120) -> str:
    console = Console(file=io.StringIO(), width=width, color_system=None)
    console.print(renderable)
    return console.file.getvalue()


def _space() -> TaskSpace:
    return TaskSpace([Dimension.linspace("x", 0, 2, 3), Dimension.linspace("y", 0, 2, 3)])


def _events():
    space = _space()
    t = space.by_label
    done = Attempt(
        method="direct",
        iteration=1,
        task=t("1-0"),
        prior=t("0-0"),
        budget=1000,
        seed=0,
        solved=True,
        timesteps=400,
    )
    return [
        StudyStarted((0, 1), ("scratch", "direct", "plan"), (), 9, 1000, 2000, 2000, 1),
        MethodStarted(0, "scratch", 1, 6),
        MethodFinished(0, "scratch", "solved", 10.0, 18000, 0),
        MethodStarted(0, "direct", 2, 6),
        RunStarted("direct", space, 0, 1000, 1),
        IterationStarted(
            "direct", 1, t("0-0"), tuple(x for x in space.tasks if x != t("0-0")), 1000
        ),
        AttemptStarted("direct", 1, t("1-0"), t("0-0"), 1000, 3),
        AttemptFinished(done),
        AttemptStarted("direct", 1, t("2-2"), t("0-0"), 1000, 4),
        AttemptProgressed("direct", 1, t("2-2"), 500, 1000),
    ]


def test_study_header_shows_seed_method_iteration_and_time_left():
    state = StudyState(now=100.0, started=100.0)
    for e in _events()[:4]:
        state.apply(e)
    state.now = 104.0
    for e in _events()[4:]:
        state.apply(e)
    state.now = 112.0
    out = text_of(render_study(state))
    assert (
        "acg study · seed 0 (1/2) · direct transfer · iteration 1 · run 2/6 · elapsed 0:12" in out
    )
    assert "study ends in ~" in out and "(budget bound)" in out  # direct not measured yet
    assert "solved 0:10" in out and "▶ iteration 1" in out  # seed 0's row
    assert "acg direct · iteration 1 · prior 0-0" in out  # the run's own screen below
    left, basis = state.estimate_left()
    assert basis == "budget bound" and left > 10.0  # seed 1's scratch alone is measured at 10 s


def test_estimate_uses_measured_methods():
    state = StudyState(now=0.0, started=0.0)
    state.apply(StudyStarted((0, 1), ("scratch", "direct", "plan"), (), 9, 1000, 2000, 2000, 1))
    for i, (m, secs) in enumerate((("scratch", 10.0), ("direct", 4.0), ("plan", 6.0))):
        state.apply(MethodStarted(0, m, i + 1, 6))
        state.apply(MethodFinished(0, m, "solved", secs, 1000, 0))
    assert state.estimate_left() == (pytest.approx(20.0), "measured")
    state.apply(MethodStarted(1, "scratch", 4, 6))
    state.now = 3.0
    assert state.estimate_left()[0] == pytest.approx(17.0)  # 7 s of scratch left, then 4 + 6
    state.apply(StudyFinished("complete", 3.0))
    assert "complete" in text_of(render_study(state))


def test_the_estimate_shares_the_wall_time_of_runs_that_ran_side_by_side():
    """Seeds at once: two scratch runs of 10 s each ran together, so the two left take about
    10 s, not 20 (the estimate summed their wall times as if one ran after the other)."""
    state = StudyState(now=0.0, started=0.0)
    state.apply(StudyStarted((0, 1, 2, 3), ("scratch",), (), 9, 1000, 2000, 2000, 2))
    state.apply(MethodStarted(0, "scratch", 1, 4))
    state.apply(MethodStarted(1, "scratch", 2, 4))
    state.now = 10.0
    state.apply(MethodFinished(0, "scratch", "solved", 10.0, 1000, 0))
    state.apply(MethodFinished(1, "scratch", "solved", 10.0, 1000, 0))
    assert state.estimate_left() == (pytest.approx(10.0), "measured")


def test_plain_study_log_names_method_and_seed():
    stream = io.StringIO()
    log = StudyLog(stream)
    for e in _events():
        log(e)
    lines = stream.getvalue().splitlines()
    assert lines[0].split("] ", 1)[1].startswith("study started") and "seeds=0,1" in lines[0]
    finished = [line for line in lines if "attempt finished" in line]
    assert (
        finished and "seed=0 method=direct iteration=1 task=1-0 solved timesteps=400" in finished[0]
    )
    assert any(
        "method finished" in line and "seed=0 method=scratch status=solved" in line
        for line in lines
    )
    assert not any("attempt progressed" in line for line in lines)


def test_t_quantiles_and_intervals():
    assert t_quantile(0.95, 1) == pytest.approx(12.7062, abs=1e-4)
    assert t_quantile(0.95, 4) == pytest.approx(2.7764, abs=1e-4)
    assert t_quantile(0.95, 9) == pytest.approx(2.2622, abs=1e-4)
    assert t_quantile(0.95, 200) == pytest.approx(1.9719, abs=1e-4)
    mean, low, high = mean_ci([1.0, 2.0, 3.0])
    assert (
        mean == 2.0
        and high - mean == pytest.approx(4.3027 / 3**0.5, abs=1e-4)
        and mean - low == high - mean
    )
    assert mean_ci([5.0]) == (5.0, None, None) and mean_ci([]) == (None, None, None)


def test_curves_on_a_common_grid():
    grid = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(
        on_grid([1.0, 3.0], [0.0, 10.0], grid), [np.nan, 0.0, 5.0, 10.0, 10.0]
    )
    curves = np.array([[np.nan, 0.0, 2.0], [np.nan, 2.0, 4.0]])
    mean, _, high, n = band(curves)
    assert list(n) == [0, 2, 2] and np.isnan(mean[0]) and mean[1] == 1.0 and mean[2] == 3.0
    assert high[1] - mean[1] == pytest.approx(12.7062 * np.sqrt(2) / np.sqrt(2), abs=1e-3)


def test_study_view_drives_a_live_screen():
    from acg_core.tui import StudyView

    console = Console(file=io.StringIO(), width=120, color_system=None, force_terminal=True)
    with StudyView(console) as view:
        for e in _events():
            view(e)
        assert "direct transfer · iteration 1" in text_of(view._render())
