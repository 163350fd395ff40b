"""The live view's ETA counts only the attempts that can still run: exact skipping's ruled-out
candidates are left out, and the others are weighted by their chance of being attempted
(issue 24, finding 10; acg_core/tui/eta.py)."""

from __future__ import annotations

import dataclasses
import io
import statistics

import pytest
from rich.console import Console

from acg_core.decision import Bounds
from acg_core.events import (
    AttemptFinished,
    AttemptProgressed,
    AttemptStarted,
    Event,
    IterationFinished,
    IterationStarted,
    RunStarted,
    SkipOutlook,
    TasksSkipped,
)
from acg_core.interfaces import Attempt
from acg_core.task import Dimension, TaskSpace
from acg_core.testing.kit import isolated_manager, run_toy, toy_config
from acg_core.tui import LiveState, render


def text_of(renderable, width=140) -> str:
    console = Console(file=io.StringIO(), width=width, color_system=None)
    console.print(renderable)
    return console.file.getvalue()


SPACE = TaskSpace([Dimension.linspace("x", 0, 2, 3), Dimension.linspace("y", 0, 2, 3)])
T = SPACE.by_label
#: skip order: the target, then nearest to it first
ORDER = tuple(T(x) for x in ("2-2", "1-2", "2-1", "1-1", "0-2", "2-0", "1-0", "0-1"))
#: lower bounds as the linear cost gives them: farther from the target, higher
BOUNDS = Bounds(
    ORDER,
    {
        T("2-2"): -1.0,
        T("1-2"): -0.8,
        T("2-1"): -0.8,
        T("1-1"): -0.6,
        T("0-2"): -0.4,
        T("2-0"): -0.4,
        T("1-0"): -0.2,
        T("0-1"): -0.2,
    },
)


def _attempt(task, solved, timesteps, *, iteration=1, budget=1000, wall=0.0) -> Attempt:
    return Attempt(
        method="plan",
        iteration=iteration,
        task=task,
        prior=None if iteration == 0 else T("0-0"),
        budget=budget,
        seed=0,
        solved=solved,
        timesteps=timesteps,
        wall_seconds=wall,
    )


def _state(workers: int) -> LiveState:
    """Iteration 0 trained 1,000 timesteps in 10 s (100 a second); iteration 1 starts, B = 1,000."""
    state = LiveState(now=0.0)
    for event in (
        RunStarted("plan", SPACE, 0, 1000, workers),
        IterationStarted("plan", 0, None, (T("0-0"),), 1000),
        AttemptStarted("plan", 0, T("0-0"), None, 1000, 1),
        AttemptFinished(_attempt(T("0-0"), True, 1000, iteration=0, wall=10.0)),
        IterationFinished("plan", 0, (T("0-0"),), ()),
        IterationStarted("plan", 1, T("0-0"), ORDER, 1000),
        SkipOutlook("plan", 1, BOUNDS),
    ):
        state.apply(event)
    return state


def test_eta_leaves_out_the_candidates_exact_skipping_ruled_out():
    state = _state(workers=1)
    state.now = 10.0
    state.apply(AttemptStarted("plan", 1, T("2-2"), T("0-0"), 1000, 2))
    state.now = 20.0
    state.apply(AttemptFinished(_attempt(T("2-2"), False, 1000, wall=10.0)))
    state.apply(AttemptStarted("plan", 1, T("1-2"), T("0-0"), 1000, 3))
    state.now = 25.0
    state.apply(AttemptFinished(_attempt(T("1-2"), True, 500, wall=5.0)))
    # 1-2 solved at cost -0.7: every candidate whose bound is above it is ruled out, 2-1 is not
    state.apply(SkipOutlook("plan", 1, BOUNDS, ((T("1-2"), -0.7),)))
    state.apply(AttemptStarted("plan", 1, T("2-1"), T("0-0"), 1000, 4))
    state.now = 27.0
    state.apply(AttemptProgressed("plan", 1, T("2-1"), 200, 1000))
    eta = state.eta()
    assert eta is not None
    # what is left: 800 timesteps of 2-1 at 100 a second; counting the five ruled-out
    # candidates at their whole budget would say 58 s
    assert eta.likely == eta.at_most == 8.0
    assert (eta.likely_attempts, eta.most_attempts) == (1, 1)
    out = text_of(render(state))
    assert "iteration ends in ~0:08" in out and "at most" not in out
    assert out.count("skip") >= 5  # the ruled-out cells say so before the iteration ends


def test_eta_before_anything_is_solved_counts_on_the_skipping_to_come():
    state = _state(workers=2)
    state.now = 10.0
    state.apply(AttemptStarted("plan", 1, T("2-2"), T("0-0"), 1000, 2))
    state.apply(AttemptStarted("plan", 1, T("1-2"), T("0-0"), 1000, 3))
    state.now = 13.0
    state.apply(AttemptProgressed("plan", 1, T("2-2"), 300, 1000))
    state.apply(AttemptProgressed("plan", 1, T("1-2"), 300, 1000))
    # nothing finished yet: a transfer is solved with chance 1/2; 2-1 ties with 1-2 and runs for
    # certain, 1-1 runs unless 1-2 or 2-1 is solved (1/4), 0-2 and 2-0 unless one of those
    # three is (1/8), 1-0 and 0-1 unless one of five is (1/32)
    chances = state.chances()
    assert chances[T("2-1")] == 1.0 and chances[T("1-1")] == 0.25
    assert chances[T("0-2")] == chances[T("2-0")] == 0.125
    assert chances[T("1-0")] == chances[T("0-1")] == 1 / 32
    eta = state.eta()
    assert eta is not None
    # two lanes of 7 s; 2-1's 10 s on one, the others' expected 5.6 s on the other; at most:
    # the six candidates not started at 10 s each, 3 per lane
    assert (eta.likely, eta.likely_attempts) == (17.0, 4)
    assert (eta.at_most, eta.most_attempts) == (37.0, 8)
    assert "iteration ends in ~0:17 (at most 0:37)" in text_of(render(state))


def test_each_attempt_finished_unsolved_makes_the_skipping_less_likely():
    state = _state(workers=1)
    state.now = 10.0
    for task in ("2-2", "1-2", "2-1"):
        state.apply(AttemptStarted("plan", 1, T(task), T("0-0"), 1000, 2))
        state.now += 10.0
        state.apply(AttemptFinished(_attempt(T(task), False, 1000, wall=10.0)))
    state.apply(AttemptStarted("plan", 1, T("1-1"), T("0-0"), 1000, 5))
    state.now += 1.0
    state.apply(AttemptProgressed("plan", 1, T("1-1"), 100, 1000))
    # two transfers unsolved besides the target's (which says little of the others): chance
    # 1/4; only the running 1-1 can still rule out 0-2 and 2-0, and those three 1-0 and 0-1
    chances = state.chances()
    assert chances[T("0-2")] == chances[T("2-0")] == 0.75
    assert chances[T("1-0")] == chances[T("0-1")] == 0.75**3
    eta = state.eta()
    assert eta is not None
    # 9 s of 1-1, then 10 s for each of the expected 2.34 attempts; at most all four: 49 s
    assert eta.likely == pytest.approx(9.0 + 10.0 * (0.75 + 0.75 + 2 * 0.75**3))
    assert (eta.likely_attempts, eta.at_most, eta.most_attempts) == (3, 49.0, 5)


# -- the engine's outlook, and the ETA against the truth on a toy run ---------------------------
@pytest.fixture(scope="module")
def toy_events(tmp_path_factory) -> list[Event]:
    """The events of a toy run of examples/toy.toml's family with alpha = -0.25, where exact
    skipping leaves attempts out."""
    events: list[Event] = []
    data = toy_config(
        {"x": 0.0, "y": 0.0},
        {"x": 4.0, "y": 4.0},
        n=5,
        budget=3000,
        run={"initial_budget": 6000},
        cost={"alpha": -0.25},
    )
    folder = tmp_path_factory.mktemp("skipping")
    run_toy(data, folder / "run", isolated_manager(), listeners=[events.append])
    return events


@pytest.mark.slow
def test_the_engine_says_what_is_ruled_out_before_the_iteration_ends(toy_events):
    ruled_out: set = set()
    skipped_seen = 0
    for event in toy_events:
        if isinstance(event, IterationStarted):
            ruled_out = set()
        elif isinstance(event, SkipOutlook):
            assert ruled_out <= set(event.ruled_out)  # once ruled out, always
            ruled_out = set(event.ruled_out)
        elif isinstance(event, AttemptStarted):
            assert event.task not in ruled_out  # the engine never starts one
        elif isinstance(event, TasksSkipped):
            assert set(event.tasks) == ruled_out  # the outlook knew them all already
            skipped_seen += len(event.tasks)
    assert skipped_seen > 0


def _replayed(events: list[Event], rate: float) -> list[tuple[float, Event]]:
    """The events on a clock where one attempt trains ``rate`` timesteps a second (serial)."""
    now, at, out = 0.0, 0, []
    for event in events:
        if isinstance(event, AttemptStarted):
            at = 0
        elif isinstance(event, AttemptProgressed):
            now += (event.timesteps - at) / rate
            at = event.timesteps
        elif isinstance(event, AttemptFinished) and not event.reused:
            a = event.attempt
            now += max(0, a.timesteps - at) / rate
            at = 0
            event = AttemptFinished(dataclasses.replace(a, wall_seconds=a.timesteps / rate))
        out.append((now, event))
    return out


@pytest.mark.slow
def test_on_a_skipping_toy_run_the_eta_is_near_the_truth_and_at_most_never_below(toy_events):
    """At every progress report of iterations 1 on (a clock of 1,000 timesteps a second): the
    ``at most`` figure is never below the time the iteration still took, and the ``likely``
    one is within 2x of it half of the time or more (the toy's iteration 1 is a hard case: 20
    difficult attempts in a row before one is solved, which no estimate sees coming)."""
    timeline = _replayed(toy_events, rate=1000.0)
    ends = {e.iteration: t for t, e in timeline if isinstance(e, IterationFinished) and e.iteration}
    state, likely, most = LiveState(now=0.0), [], []
    for now, event in timeline:
        state.now = now
        state.apply(event)
        left = ends.get(state.iteration, now) - now
        if isinstance(event, AttemptProgressed) and left > 0.5:
            eta = state.eta()
            assert eta is not None
            likely.append(eta.likely / left)
            most.append(eta.at_most / left)
    assert len(likely) > 100
    assert min(most) >= 1.0 - 1e-9
    assert 0.8 <= statistics.median(likely) <= 1.25
    assert sum(0.5 <= r <= 2.0 for r in likely) >= len(likely) / 2
