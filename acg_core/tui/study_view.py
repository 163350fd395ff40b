"""The live view and plain log of ``acg study``: a header over the running run's own view."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import singledispatchmethod
from typing import IO

from rich.console import Console, Group, RenderableType
from rich.table import Table
from rich.text import Text

from acg_core.events import (
    STUDY_EVENTS,
    AttemptFinished,
    Event,
    MethodFinished,
    MethodStarted,
    StudyFinished,
    StudyStarted,
)
from acg_core.formatting import format_seconds
from acg_core.methods import label
from acg_core.tui.run_view import LiveScreen, LiveState, PlainLog, render

__all__ = ["StudyLog", "StudyState", "StudyView", "render_study"]


def _label(method: str) -> str:
    return label(method)


@dataclass
class StudyState:
    """What the study view knows: the study's runs, which one is running (its own
    :class:`LiveState`), and how long the finished ones took."""

    seeds: tuple[int, ...] = ()
    methods: tuple[str, ...] = ()
    tasks: int = 0
    budget: int = 0
    initial_budget: int = 0
    scratch_budget: int = 0
    workers: int = 1
    seed: int | None = None
    method: str | None = None
    index: int = 0
    total: int = 0
    #: (seed, method) → (status, seconds, measured: trained everything itself in this session)
    done: dict[tuple[int, str], tuple[str, float, bool]] = field(default_factory=dict)
    stored: set[tuple[int, str]] = field(default_factory=set)
    trained: int = 0
    status: str = "running"
    now: float | None = None  # fixed clock for tests
    started: float = field(default_factory=time.monotonic)
    run_started: float = 0.0
    run: LiveState = field(default_factory=LiveState)
    #: every running method's (state, index, start), by (seed, method): several at once when a
    #: study's seeds run concurrently (on Ray, or the local pool with workers > 1); ``run`` is
    #: the one in focus
    live: dict[tuple[int, str], tuple[LiveState, int, float]] = field(default_factory=dict)
    #: the most methods seen running at once (seeds at once: on Ray, or locally with workers)
    at_once: int = 1

    def focus(self, seed: int, method: str) -> None:
        """Engine events that follow are ``(seed, method)``'s."""
        if (seed, method) in self.live and (seed, method) != (self.seed, self.method):
            self.seed, self.method = seed, method
            self.run, self.index, self.run_started = self.live[(seed, method)]

    def clock(self) -> float:
        return self.now if self.now is not None else time.monotonic()

    @singledispatchmethod
    def apply(self, event: Event) -> None:
        """Fold one event in: study events here, the running method's into its own state."""
        if isinstance(event, AttemptFinished) and not event.reused:
            self.trained += event.attempt.timesteps
        self.run.now = self.now
        self.run.apply(event)

    @apply.register
    def _(self, event: StudyStarted) -> None:
        self.seeds, self.methods, self.workers = event.seeds, event.methods, event.workers
        self.tasks, self.budget = event.tasks, event.budget
        self.initial_budget, self.scratch_budget = event.initial_budget, event.scratch_budget
        self.stored = set(event.finished)
        self.total = len(event.seeds) * len(event.methods)

    @apply.register
    def _(self, event: MethodStarted) -> None:
        self.seed, self.method = event.seed, event.method
        self.index, self.total = event.index, event.total
        self.run_started = self.clock()
        self.run = LiveState(started=self.clock(), now=self.now)
        self.live[(event.seed, event.method)] = (self.run, self.index, self.run_started)
        self.at_once = max(self.at_once, len(self.live))

    @apply.register
    def _(self, event: MethodFinished) -> None:
        measured = event.reused == 0 and event.trained > 0
        self.done[(event.seed, event.method)] = (event.status, event.seconds, measured)
        self.live.pop((event.seed, event.method), None)
        if self.live:  # another seed's method is still running: show it
            self.focus(*next(iter(self.live)))
        else:
            self.method = None

    @apply.register
    def _(self, event: StudyFinished) -> None:
        self.status = event.status

    def _bound(self, method: str) -> int:
        """The most timesteps a method's run may train (plan: assumed like direct)."""
        if method == "scratch":
            return self.tasks * self.scratch_budget
        return self.initial_budget + max(self.tasks - 1, 0) * self.budget

    def estimate_left(self) -> tuple[float, str] | None:
        """Seconds until the study ends and the basis of the estimate: ``measured`` (the mean
        wall time of the same method's runs finished in this session; Algorithm 1 falls back on
        direct's) or ``budget bound`` (the method's budgets at the timesteps-per-second seen so
        far, an upper bound). ``None`` before anything can be measured."""
        measured: dict[str, list[float]] = {}
        for (_, m), (_, seconds, ok) in self.done.items():
            if ok:
                measured.setdefault(m, []).append(seconds)
        elapsed = self.clock() - self.started
        trained = self.trained + sum(r.timesteps for r in self.run.running.values())
        rate = trained / elapsed if trained > 0 and elapsed > 0 else None
        bases = set()

        def guess(m: str) -> float | None:
            for source in (m, "direct") if m == "plan" else (m,):
                if measured.get(source):
                    bases.add("measured")
                    # runs that ran side by side (seeds at once) each took their wall time
                    # with the others: the study waits for a share of each
                    return sum(measured[source]) / len(measured[source]) / self.at_once
            if rate is None:
                return None
            bases.add("budget bound")
            return self._bound(m) / rate

        left = 0.0
        for seed in self.seeds:
            for m in self.methods:
                unit = (seed, m)
                if unit in self.done or unit in self.stored:
                    continue
                g = guess(m)
                if g is None:
                    return None
                if unit == (self.seed, self.method):
                    run_left = self.run.estimate_left() if self.run.running else None
                    g = max(g - (self.clock() - self.run_started), run_left or 0.0, 0.0)
                left += g
        basis = "budget bound" if "budget bound" in bases else "measured"
        return left, basis

    def cell(self, seed: int, method: str) -> Text:
        unit = (seed, method)
        if unit in self.done:
            status, seconds, _ = self.done[unit]
            style = (
                "green"
                if status == "solved"
                else "yellow"
                if status in ("unsolved", "stuck")
                else "red"
            )
            return Text(f"{status} {format_seconds(seconds)}", style=style)
        if unit in self.stored:
            return Text("stored", style="dim")
        if unit == (self.seed, self.method):
            return Text(f"▶ iteration {self.run.iteration}", style="bold yellow")
        return Text("·", style="dim")


def render_study(state: StudyState) -> RenderableType:
    """The study screen: a header (seed, method, iteration, time left), one row per seed, and
    the running method's own screen (:func:`render`)."""
    if not state.seeds:
        return Text("starting…")
    elapsed = state.clock() - state.started
    estimate = state.estimate_left()
    if state.status != "running":
        left = f" · {state.status}"
    elif estimate is None:
        left = " · study time left: estimating"
    else:
        left = f" · study ends in ~{format_seconds(estimate[0])} ({estimate[1]})"
    where = ""
    if state.method is not None and state.seed is not None:
        k = state.seeds.index(state.seed) + 1 if state.seed in state.seeds else 0
        where = (
            f" · seed {state.seed} ({k}/{len(state.seeds)}) · {_label(state.method)}"
            f" · iteration {state.run.iteration} · run {state.index}/{state.total}"
        )
    header = Text.assemble(
        ("acg study", "bold"), where, f" · elapsed {format_seconds(elapsed)}", left
    )
    seeds = Table(box=None, pad_edge=False)
    seeds.add_column("seed", justify="right")
    for m in state.methods:
        seeds.add_column(_label(m))
    for seed in state.seeds:
        seeds.add_row(str(seed), *[state.cell(seed, m) for m in state.methods])
    parts: list[RenderableType] = [header, seeds]
    if state.method is not None:
        parts.append(render(state.run))
    return Group(*parts)


class StudyView(LiveScreen):
    """A listener that keeps the study's ``rich`` live screen up to date."""

    def __init__(self, console: Console | None = None) -> None:
        super().__init__(StudyState(), render_study, console)

    def focus(self, seed: int, method: str) -> None:
        self.state.focus(seed, method)


class StudyLog(PlainLog):
    """One plain line per event, each engine line prefixed with the seed and method."""

    def __init__(self, stream: IO[str] | None = None) -> None:
        super().__init__(stream)
        self.state = StudyState()

    def focus(self, seed: int, method: str) -> None:
        self.state.focus(seed, method)

    def line(self, event: Event) -> str | None:
        self.state.apply(event)
        if event.quiet:
            return None
        body = event.describe()
        if isinstance(event, MethodFinished):
            est = self.state.estimate_left()
            if est:
                body += f" study_left~{format_seconds(est[0])} ({est[1]})"
        elif not isinstance(event, STUDY_EVENTS):
            body = f"seed={self.state.seed} method={self.state.method} {body}"
        return f"{self.stamp()} {event.kind:<18} {body}".rstrip()
