"""The live view of ``acg plan`` and the plain event log.

:class:`LiveState` folds the engine's events into what the screen shows; :func:`render` is a
pure function of it (tested on its text); :class:`LiveView` drives ``rich.live.Live`` with it.
:class:`PlainLog` prints one line per event instead, for ``--plain`` and non-terminals.

Cells of the task grid: ``·`` pending, ``▶ 40%`` running, timesteps on a grey that darkens with
the fraction of the budget used (solved), ``■■`` on black (difficult), ``╱╱╱`` (pruned or
removed), ``★`` (chosen: on the curriculum's path), ``◎`` the target.

``acg study`` wraps the same screen in a study header (:class:`StudyState`,
:func:`render_study`, :class:`StudyView`) and prefixes plain lines with the seed and method
(:class:`StudyLog`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import IO, Any

from rich.console import Console, Group, RenderableType
from rich.live import Live
from rich.progress_bar import ProgressBar
from rich.table import Table
from rich.text import Text

from .events import (
    AttemptFinished,
    AttemptProgressed,
    AttemptsDiscarded,
    AttemptStarted,
    Event,
    IterationFinished,
    IterationStarted,
    RunFinished,
    RunStarted,
    TaskChosen,
    TasksPruned,
)
from .task import Task, TaskSpace, format_value

__all__ = ["LiveState", "render", "LiveView", "PlainLog", "format_steps", "format_seconds",
           "StudyState", "render_study", "StudyView", "StudyLog"]


def format_steps(n: float | None) -> str:
    """``950``, ``12.3k``, ``1.20M``."""
    if n is None:
        return "-"
    n = float(n)
    if n < 1000:
        return f"{n:.0f}"
    if n < 1_000_000:
        return f"{n / 1000:.1f}k"
    return f"{n / 1e6:.2f}M"


def format_seconds(s: float) -> str:
    s = max(0, int(round(s)))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


@dataclass
class Cell:
    status: str = "pending"  # pending | running | solved | difficult | pruned | error
    timesteps: int | None = None
    budget: int | None = None
    progress: int = 0
    chosen_at: int | None = None


@dataclass
class LiveState:
    """What the live view knows, folded from events."""

    method: str = ""
    space: TaskSpace | None = None
    iteration: int = 0
    prior: Task | None = None
    budget: int = 0
    workers: int = 1
    started: float = field(default_factory=time.monotonic)
    cells: dict[Task, Cell] = field(default_factory=dict)
    running: dict[Task, tuple[int, int]] = field(default_factory=dict)
    path: list[Task] = field(default_factory=list)
    search_timesteps: int = 0
    attempts: int = 0
    reused: int = 0
    status: str = "running"
    last: str = ""
    now: float | None = None  # fixed clock for tests

    def clock(self) -> float:
        return self.now if self.now is not None else time.monotonic()

    def apply(self, event: Event) -> None:
        if isinstance(event, RunStarted):
            self.method, self.space, self.workers = event.method, event.space, event.workers
            self.cells = {t: Cell() for t in event.space.tasks}
        elif isinstance(event, IterationStarted):
            self.iteration, self.prior, self.budget = event.iteration, event.prior, event.budget
            for t in event.candidates:
                self.cells[t] = Cell(budget=event.budget, chosen_at=self.cells.get(t, Cell()).chosen_at)
            self.last = f"iteration {event.iteration}: {len(event.candidates)} candidates"
        elif isinstance(event, AttemptStarted):
            self.running[event.task] = (0, event.budget)
            self.cells.setdefault(event.task, Cell()).status = "running"
        elif isinstance(event, AttemptProgressed):
            if event.task in self.running:
                self.running[event.task] = (event.timesteps, event.budget)
        elif isinstance(event, AttemptFinished):
            a = event.attempt
            self.running.pop(a.task, None)
            cell = self.cells.setdefault(a.task, Cell())
            cell.timesteps, cell.budget = a.timesteps, a.budget
            cell.status = ("error" if a.error else "solved" if a.solved
                           else "pending" if a.cancelled else "difficult")
            self.attempts += 1
            self.reused += int(event.reused)
            self.search_timesteps += a.timesteps
            self.last = (f"{a.label} {'solved' if a.solved else 'not solved'} in "
                         f"{format_steps(a.timesteps)}" + (" (reused)" if event.reused else ""))
        elif isinstance(event, AttemptsDiscarded):
            for a in event.attempts:
                self.search_timesteps -= a.timesteps
                self.cells[a.task].status = "pending"
        elif isinstance(event, TaskChosen):
            self.path.append(event.task)
            self.cells[event.task].chosen_at = event.iteration
            self.last = f"iteration {event.iteration}: chose {event.task.label}"
        elif isinstance(event, TasksPruned):
            for t in (*event.solved, *event.not_between):
                if self.cells[t].chosen_at is None:
                    self.cells[t].status = "pruned"
        elif isinstance(event, IterationFinished):
            if event.iteration == 0 and event.solved and not self.path:
                self.path.append(event.solved[0])
                self.cells[event.solved[0]].chosen_at = 0
        elif isinstance(event, RunFinished):
            self.status = event.status
            self.last = f"run {event.status}"

    def estimate_left(self) -> float | None:
        """Seconds until this iteration ends at the latest: the timesteps still allowed to the
        running and pending attempts, at the throughput seen so far."""
        elapsed = self.clock() - self.started
        done = self.search_timesteps + sum(t for t, _ in self.running.values())
        if done <= 0 or elapsed <= 0:
            return None
        rate = done / elapsed
        pending = sum(1 for c in self.cells.values() if c.status == "pending" and c.budget)
        left = pending * self.budget + sum(b - t for t, b in self.running.values())
        return left / rate


_STYLE = {
    "pending": "dim",
    "running": "bold yellow",
    "difficult": "white on black",
    "pruned": "grey50",
    "error": "bold white on red",
}


def _cell_text(task: Task, cell: Cell, state: LiveState) -> Text:
    target = state.space.target if state.space else None
    if cell.status == "running":
        t, b = state.running.get(task, (0, cell.budget or 1))
        text, style = f"▶{100 * t / max(b, 1):3.0f}%", _STYLE["running"]
    elif cell.status == "solved":
        frac = min(1.0, (cell.timesteps or 0) / max(cell.budget or 1, 1))
        grey = 93 - int(frac * 43)  # grey93 (few timesteps) .. grey50 (the whole budget)
        text, style = format_steps(cell.timesteps), f"black on grey{grey}"
    elif cell.status == "difficult":
        text, style = "■■■■", _STYLE["difficult"]
    elif cell.status == "pruned":
        text, style = "╱╱╱╱", _STYLE["pruned"]
    elif cell.status == "error":
        text, style = "err!", _STYLE["error"]
    else:
        text, style = ("◎" if task == target else "·"), _STYLE["pending"]
    if cell.chosen_at is not None:
        text = f"★{text}" if cell.status != "pruned" else f"★{format_steps(cell.timesteps)}"
        style += " bold underline"
    return Text(f"{text:^7}", style=style)


def _grid(state: LiveState) -> RenderableType:
    space = state.space
    assert space is not None
    dims = space.dimensions
    if len(dims) == 1:
        table = Table(show_header=True, box=None, pad_edge=False)
        for v in dims[0].values:
            table.add_column(format_value(v), justify="center")
        table.add_row(*[_cell_text(t, state.cells[t], state) for t in space.tasks])
        table.title = dims[0].name
        return table
    if len(dims) == 2:
        d1, d2 = dims
        table = Table(box=None, pad_edge=False, title=f"{d2.name} ↑   {d1.name} →")
        table.add_column("", justify="right", style="bold")
        for v in d1.values:
            table.add_column(format_value(v), justify="center")
        for v2 in reversed(d2.values):
            row = [Text(format_value(v2))]
            for v1 in d1.values:
                task = space.task({d1.name: v1, d2.name: v2})
                row.append(_cell_text(task, state.cells[task], state))
            table.add_row(*row)
        return table
    table = Table(box=None, title="tasks")
    table.add_column("task")
    table.add_column("state")
    for t in space.tasks:
        cell = state.cells[t]
        table.add_row(t.label, _cell_text(t, cell, state))
    return table


def render(state: LiveState) -> RenderableType:
    """The whole screen for ``state``."""
    if state.space is None:
        return Text("starting…")
    elapsed = state.clock() - state.started
    left = state.estimate_left()
    prior = state.prior.label if state.prior else "scratch"
    header = Text.assemble(
        (f"acg {state.method}", "bold"),
        f" · iteration {state.iteration} · prior {prior} · budget {format_steps(state.budget)}"
        f" · elapsed {format_seconds(elapsed)}",
        f" · iteration ends in ≤ ~{format_seconds(left)}" if left is not None and state.running else "",
        f" · {state.status}" if state.status != "running" else "",
    )
    parts: list[RenderableType] = [header, _grid(state)]
    if state.running:
        bars = Table(box=None, show_header=False, pad_edge=False)
        bars.add_column(justify="right")
        bars.add_column(width=30)
        bars.add_column()
        for task, (t, b) in sorted(state.running.items()):
            bars.add_row(task.label, ProgressBar(total=max(b, 1), completed=t, width=30),
                         f"{format_steps(t)}/{format_steps(b)}")
        parts.append(bars)
    path = " → ".join(t.label for t in state.path) or "-"
    parts.append(Text(
        f"path {path}\nsearch timesteps {format_steps(state.search_timesteps)} · attempts "
        f"{state.attempts} ({state.reused} reused) · workers {state.workers}"))
    parts.append(Text("· pending  ▶ running  grey: solved (timesteps)  ■ difficult  ╱ pruned  "
                      "★ chosen  ◎ target", style="dim"))
    if state.last:
        parts.append(Text(state.last, style="italic"))
    return Group(*parts)


class LiveView:
    """A listener that keeps a ``rich`` live screen up to date."""

    def __init__(self, console: Console | None = None) -> None:
        import threading

        self.state = LiveState()
        self.console = console or Console()
        self._lock = threading.Lock()
        self._live = Live(console=self.console, refresh_per_second=8, transient=False,
                          get_renderable=self._render)

    def _render(self) -> RenderableType:
        with self._lock:
            return render(self.state)

    def __enter__(self) -> LiveView:
        self._live.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._live.refresh()
        self._live.__exit__(*exc)

    def __call__(self, event: Event) -> None:
        with self._lock:
            self.state.apply(event)


class PlainLog:
    """A listener that prints one plain line per event (progress events are skipped)."""

    def __init__(self, stream: IO[str] | None = None) -> None:
        import sys

        self.stream = stream or sys.stdout
        self.started = time.monotonic()

    def __enter__(self) -> PlainLog:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.stream.flush()

    def line(self, event: Event) -> str | None:
        e: Any = event
        if isinstance(event, AttemptProgressed):
            return None
        if isinstance(event, RunStarted):
            body = f"method={e.method} tasks={len(e.space)} seed={e.seed} budget={e.budget} workers={e.workers}"
        elif isinstance(event, IterationStarted):
            prior = e.prior.label if e.prior else "scratch"
            body = f"iteration={e.iteration} prior={prior} budget={e.budget} candidates={len(e.candidates)}"
        elif isinstance(event, AttemptStarted):
            prior = e.prior.label if e.prior else "scratch"
            body = f"iteration={e.iteration} task={e.task.label} prior={prior} budget={e.budget} seed={e.seed}"
        elif isinstance(event, AttemptFinished):
            a = e.attempt
            state = "error" if a.error else "solved" if a.solved else "cancelled" if a.cancelled else "difficult"
            body = (f"iteration={a.iteration} task={a.label} {state} timesteps={a.timesteps} "
                    f"wall={a.wall_seconds:.2f}s" + (" reused" if e.reused else ""))
        elif isinstance(event, AttemptsDiscarded):
            body = f"iteration={e.iteration} discarded={','.join(a.label for a in e.attempts)}"
        elif isinstance(event, TaskChosen):
            body = f"iteration={e.iteration} chosen={e.task.label} cost={e.cost:.4g}"
        elif isinstance(event, TasksPruned):
            body = (f"iteration={e.iteration} removed_solved={','.join(t.label for t in e.solved) or '-'} "
                    f"pruned={','.join(t.label for t in e.not_between) or '-'}")
        elif isinstance(event, IterationFinished):
            body = (f"iteration={e.iteration} solved={len(e.solved)} "
                    f"difficult={','.join(t.label for t in e.difficult) or '-'}")
        elif isinstance(event, RunFinished):
            totals = e.result.get("totals", {})
            body = f"method={e.method} status={e.status} " + " ".join(f"{k}={v}" for k, v in totals.items())
        else:  # pragma: no cover
            body = repr(event)
        return f"[{time.monotonic() - self.started:8.2f}s] {event.kind:<18} {body}"

    def __call__(self, event: Event) -> None:
        text = self.line(event)
        if text is not None:
            print(text, file=self.stream, flush=True)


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
        from .study import MethodFinished, MethodStarted, StudyFinished, StudyStarted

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


class StudyView:
    """A listener that keeps the study's ``rich`` live screen up to date."""

    def __init__(self, console: Console | None = None) -> None:
        import threading

        self.state = StudyState()
        self.console = console or Console()
        self._lock = threading.Lock()
        self._live = Live(console=self.console, refresh_per_second=8, transient=False,
                          get_renderable=self._render)

    def _render(self) -> RenderableType:
        with self._lock:
            return render_study(self.state)

    def __enter__(self) -> StudyView:
        self._live.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._live.refresh()
        self._live.__exit__(*exc)

    def __call__(self, event: Event) -> None:
        with self._lock:
            self.state.apply(event)


class StudyLog(PlainLog):
    """One plain line per event, each engine line prefixed with the seed and method."""

    def __init__(self, stream: IO[str] | None = None) -> None:
        super().__init__(stream)
        self.state = StudyState()

    def line(self, event: Event) -> str | None:
        from .study import MethodFinished, MethodStarted, StudyFinished, StudyStarted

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
