"""The live view and plain log of ``acg study``: a header over the running run's own view."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import IO, Any

from rich.console import Console, Group, RenderableType
from rich.table import Table
from rich.text import Text

from ..events import (
    AttemptFinished,
    Event,
)

from .run_view import LiveScreen, LiveState, PlainLog, format_seconds, render

__all__ = ["StudyState", "render_study", "StudyView", "StudyLog"]


# -- acg study ---------------------------------------------------------------------------------
_METHOD_NAMES = {"scratch": "scratch", "direct": "direct transfer", "plan": "Algorithm 1"}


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

    def clock(self) -> float:
        return self.now if self.now is not None else time.monotonic()

    def apply(self, event: Event) -> None:
        from ..study import MethodFinished, MethodStarted, StudyFinished, StudyStarted

        e: Any = event
        if isinstance(event, StudyStarted):
            self.seeds, self.methods, self.workers = e.seeds, e.methods, e.workers
            self.tasks, self.budget = e.tasks, e.budget
            self.initial_budget, self.scratch_budget = e.initial_budget, e.scratch_budget
            self.stored = set(e.finished)
            self.total = len(e.seeds) * len(e.methods)
        elif isinstance(event, MethodStarted):
            self.seed, self.method, self.index, self.total = e.seed, e.method, e.index, e.total
            self.run_started = self.clock()
            self.run = LiveState(started=self.clock(), now=self.now)
        elif isinstance(event, MethodFinished):
            self.done[(e.seed, e.method)] = (e.status, e.seconds, e.reused == 0 and e.trained > 0)
            self.method = None
        elif isinstance(event, StudyFinished):
            self.status = e.status
        else:
            if isinstance(event, AttemptFinished) and not event.reused:
                self.trained += event.attempt.timesteps
            self.run.now = self.now
            self.run.apply(event)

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
        trained = self.trained + sum(t for t, _ in self.run.running.values())
        rate = trained / elapsed if trained > 0 and elapsed > 0 else None
        bases = set()

        def guess(m: str) -> float | None:
            for source in (m, "direct") if m == "plan" else (m,):
                if measured.get(source):
                    bases.add("measured")
                    return sum(measured[source]) / len(measured[source])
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
            style = "green" if status == "solved" else "yellow" if status in ("unsolved", "stuck") else "red"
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
        where = (f" · seed {state.seed} ({k}/{len(state.seeds)}) · {_METHOD_NAMES.get(state.method, state.method)}"
                 f" · iteration {state.run.iteration} · run {state.index}/{state.total}")
    header = Text.assemble(("acg study", "bold"), where, f" · elapsed {format_seconds(elapsed)}", left)
    seeds = Table(box=None, pad_edge=False)
    seeds.add_column("seed", justify="right")
    for m in state.methods:
        seeds.add_column(_METHOD_NAMES.get(m, m))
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


class StudyLog(PlainLog):
    """One plain line per event, each engine line prefixed with the seed and method."""

    def __init__(self, stream: IO[str] | None = None) -> None:
        super().__init__(stream)
        self.state = StudyState()

    def line(self, event: Event) -> str | None:
        from ..study import MethodFinished, MethodStarted, StudyFinished, StudyStarted

        self.state.apply(event)
        e: Any = event
        if isinstance(event, StudyStarted):
            body = (f"seeds={','.join(map(str, e.seeds))} methods={','.join(e.methods)} "
                    f"runs={len(e.seeds) * len(e.methods)} stored={len(e.finished)} workers={e.workers}")
        elif isinstance(event, MethodStarted):
            body = f"seed={e.seed} method={e.method} run={e.index}/{e.total}"
        elif isinstance(event, MethodFinished):
            est = self.state.estimate_left()
            left = f" study_left~{format_seconds(est[0])} ({est[1]})" if est else ""
            body = (f"seed={e.seed} method={e.method} status={e.status} wall={e.seconds:.2f}s "
                    f"trained={e.trained} reused={e.reused}{left}")
        elif isinstance(event, StudyFinished):
            body = f"status={e.status} wall={e.seconds:.2f}s"
        else:
            text = super().line(event)
            if text is None:
                return None
            stamp, _, rest = text.partition("] ")
            body = rest[len(f"{event.kind:<18} "):]
            if body.startswith("method="):
                body = body.split(" ", 1)[1] if " " in body else ""
            where = f"seed={self.state.seed} method={self.state.method}"
            return f"{stamp}] {event.kind:<18} {where} {body}".rstrip()
        return f"[{time.monotonic() - self.started:8.2f}s] {event.kind:<18} {body}"
