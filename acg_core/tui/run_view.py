"""The live view of ``acg plan`` and the plain event log.

:class:`LiveState` folds the engine's events into what the screen shows; :func:`render` is a
pure function of it (tested on its text); :class:`LiveView` drives ``rich.live.Live`` with it.
:class:`PlainLog` prints one line per event instead, for ``--plain`` and non-terminals.

Cells of the task grid: ``·`` pending, ``▶ 40%`` running, timesteps on a grey that darkens with
the fraction of the budget used (solved), ``■■`` on black (difficult), ``╱╱╱`` (pruned or
removed), ``★`` (chosen: on the curriculum's path), ``◎`` the target. With zero-shot screening
a second grid shows the prior's return on each candidate before the iteration trains (bold
green: at or above the threshold, solved at timestep 0 by its attempt).

``acg study`` wraps the same screen in a study header (:class:`StudyState`,
:func:`render_study`, :class:`StudyView`) and prefixes plain lines with the seed and method
(:class:`StudyLog`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import singledispatchmethod
from typing import IO, Any

from rich.console import Console, Group, RenderableType
from rich.live import Live
from rich.progress_bar import ProgressBar
from rich.table import Table
from rich.text import Text

from acg_core.events import (
    AttemptFinished,
    AttemptProgressed,
    AttemptsDiscarded,
    AttemptStarted,
    Event,
    IterationFinished,
    IterationStarted,
    PriorScreened,
    RunFinished,
    RunStarted,
    SkipOutlook,
    TaskChosen,
    TaskScreened,
    TasksPruned,
    TasksSkipped,
)
from acg_core.formatting import count, format_seconds, format_steps
from acg_core.results.screening import Screening
from acg_core.task import Task, TaskSpace, format_value
from acg_core.tui.eta import (
    Estimate,
    estimate,
    per_attempt_rate,
    run_chances,
    seconds_left,
    solve_chance,
)

__all__ = [
    "Estimate",
    "LiveScreen",
    "LiveState",
    "LiveView",
    "PlainLog",
    "Running",
    "format_return",
    "format_seconds",
    "format_steps",
    "render",
]


@dataclass
class Cell:
    status: str = "pending"  # pending | running | solved | difficult | pruned | skipped | error
    timesteps: int | None = None
    budget: int | None = None
    progress: int = 0
    chosen_at: int | None = None


#: the rate of new attempts is measured on this many attempts per worker finished last
RECENT = 3


@dataclass
class Running:
    """A running attempt: its timesteps of ``budget``, when it started (the view's clock), its
    first evaluation (clock, timesteps) and the mean returns its evaluations reported
    (``last``, the ``best`` so far)."""

    timesteps: int
    budget: int
    started: float
    last: float | None = None
    best: float | None = None
    first: tuple[float, int] | None = None

    def evaluated(self, now: float, mean_return: float) -> None:
        if self.first is None:
            self.first = (now, self.timesteps)
        self.last = mean_return
        self.best = mean_return if self.best is None else max(self.best, mean_return)

    def measured(self, now: float) -> tuple[float, float]:
        """(timesteps, seconds) trained since its first evaluation: its own rate, without its
        start (a worker's first attempt imports the learning library; an attempt from scratch
        begins with fast random steps, a transfer with the prior's evaluation)."""
        if self.first is None:
            return 0.0, 0.0
        return float(self.timesteps - self.first[1]), now - self.first[0]


def format_return(value: float) -> str:
    """A mean return to five significant digits (``9053.2``, ``-0.41``)."""
    return f"{value:.5g}"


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
    running: dict[Task, Running] = field(default_factory=dict)
    #: the iteration's attempt order (the target first) and the candidates that left it
    order: tuple[Task, ...] = ()
    done: set[Task] = field(default_factory=set)
    #: of those, the attempts finished without being solved
    closed: set[Task] = field(default_factory=set)
    #: what exact skipping knows of this iteration (``None``: it does not skip)
    outlook: SkipOutlook | None = None
    #: (timesteps, seconds) of the attempts trained in this session, for the rate
    trained: list[tuple[float, float]] = field(default_factory=list)
    #: this run's finished transfer attempts but the target's: (solved, all), for the chance
    #: that a candidate is solved
    transfers: tuple[int, int] = (0, 0)
    #: the command, for the screen shown before the run's first event
    title: str = "acg"
    _chances: tuple[Any, dict[Task, float]] = field(default=(None, {}), repr=False)
    path: list[Task] = field(default_factory=list)
    #: the prior's zero-shot return on this iteration's candidates (screening on)
    screening: dict[Task, Screening] = field(default_factory=dict)
    search_timesteps: int = 0
    skipped: int = 0
    attempts: int = 0
    reused: int = 0
    status: str = "running"
    last: str = ""
    now: float | None = None  # fixed clock for tests

    def clock(self) -> float:
        return self.now if self.now is not None else time.monotonic()

    @singledispatchmethod
    def apply(self, event: Event) -> None:
        """Fold one event into the state (events the view does not show are ignored)."""

    @apply.register
    def _(self, event: RunStarted) -> None:
        self.method, self.space, self.workers = event.method, event.space, event.workers
        self.cells = {t: Cell() for t in event.space.tasks}

    @apply.register
    def _(self, event: IterationStarted) -> None:
        self.iteration, self.prior, self.budget = event.iteration, event.prior, event.budget
        self.screening = {}
        self.order, self.done, self.closed, self.outlook = event.candidates, set(), set(), None
        for t in event.candidates:
            self.cells[t] = Cell(budget=event.budget, chosen_at=self.cells.get(t, Cell()).chosen_at)
        self.last = f"iteration {event.iteration}: {count(len(event.candidates), 'candidate')}"

    @apply.register
    def _(self, event: TaskScreened) -> None:
        self.screening[event.screening.task] = event.screening

    @apply.register
    def _(self, event: PriorScreened) -> None:
        ready = sum(s.reaches_threshold for s in event.screenings)
        self.last = (
            f"iteration {event.iteration}: prior {event.prior.label} screened on "
            f"{count(len(event.screenings), 'candidate')}, {ready} at the threshold"
        )

    @apply.register
    def _(self, event: AttemptStarted) -> None:
        self.running[event.task] = Running(0, event.budget, self.clock())
        self.cells.setdefault(event.task, Cell()).status = "running"

    @apply.register
    def _(self, event: AttemptProgressed) -> None:
        run = self.running.get(event.task)
        if run is not None:
            run.timesteps, run.budget = event.timesteps, event.budget
            if event.mean_return is not None:
                run.evaluated(self.clock(), event.mean_return)

    @apply.register
    def _(self, event: SkipOutlook) -> None:
        if event.iteration == self.iteration:
            self.outlook = event

    @apply.register
    def _(self, event: AttemptFinished) -> None:
        a = event.attempt
        run = self.running.pop(a.task, None)
        if a.iteration == self.iteration:
            self.done.add(a.task)
            if not a.solved:
                self.closed.add(a.task)
        if run is not None and not event.reused:
            self.trained.append((a.timesteps, a.wall_seconds or self.clock() - run.started))
        # the target, attempted first in every iteration, says little of the others' chances
        target = self.space.target if self.space is not None else None
        if a.prior is not None and a.task != target and not a.cancelled and not a.error:
            self.transfers = (self.transfers[0] + a.solved, self.transfers[1] + 1)
        cell = self.cells.setdefault(a.task, Cell())
        cell.timesteps, cell.budget = a.timesteps, a.budget
        cell.status = (
            "error"
            if a.error
            else "solved"
            if a.solved
            else "pending"
            if a.cancelled
            else "difficult"
        )
        self.attempts += 1
        self.reused += int(event.reused)
        self.search_timesteps += a.timesteps
        self.last = (
            f"{a.label} {'solved' if a.solved else 'not solved'} in "
            f"{format_steps(a.timesteps)}" + (" (reused)" if event.reused else "")
        )

    @apply.register
    def _(self, event: AttemptsDiscarded) -> None:
        for a in event.attempts:
            self.search_timesteps -= a.timesteps
            self.cells[a.task].status = "pending"

    @apply.register
    def _(self, event: TasksSkipped) -> None:
        for t in event.tasks:
            self.cells[t].status = "skipped"
        self.skipped += len(event.tasks)
        self.last = f"iteration {event.iteration}: skipped {len(event.tasks)}"

    @apply.register
    def _(self, event: TaskChosen) -> None:
        self.path.append(event.task)
        self.cells[event.task].chosen_at = event.iteration
        self.last = f"iteration {event.iteration}: chose {event.task.label}"

    @apply.register
    def _(self, event: TasksPruned) -> None:
        for t in (*event.solved, *event.not_between):
            if self.cells[t].chosen_at is None:
                self.cells[t].status = "pruned"

    @apply.register
    def _(self, event: IterationFinished) -> None:
        self.outlook = None
        if event.iteration == 0 and event.solved and not self.path:
            self.path.append(event.solved[0])
            self.cells[event.solved[0]].chosen_at = 0

    @apply.register
    def _(self, event: RunFinished) -> None:
        self.status = event.status
        self.last = f"run {event.status}"

    def eta(self) -> Estimate | None:
        """When this iteration ends (:mod:`acg_core.tui.eta`): the attempts running and those
        that can still run, exact skipping's ruled-out candidates left out; ``None`` before a
        timestep was trained."""
        now = self.clock()
        lately = self.trained[-RECENT * max(1, self.workers) :]
        rate = per_attempt_rate([*lately, *(r.measured(now) for r in self.running.values())])
        if rate is None:
            return None
        left = {
            t: seconds_left(r.timesteps, r.budget, r.measured(now), rate)
            for t, r in self.running.items()
        }
        each = self.budget / rate
        return estimate(self.order, left, self.done, self.chances(), each, self.workers)

    def chances(self) -> dict[Task, float]:
        """Each candidate's chance of being attempted (:func:`~acg_core.tui.eta.run_chances`;
        empty without exact skipping: every candidate runs)."""
        if self.outlook is None or self.space is None:
            return {}
        key = (id(self.outlook), len(self.closed), self.transfers)
        if self._chances[0] != key:
            p = solve_chance(*self.transfers)
            found = run_chances(self.outlook, self.space.target, self.closed, p)
            self._chances = (key, found)
        return self._chances[1]

    def estimate_left(self) -> float | None:
        """Seconds until this iteration likely ends (:meth:`eta`)."""
        eta = self.eta()
        return eta.likely if eta is not None else None

    @property
    def ruled_out(self) -> tuple[Task, ...]:
        """Candidates of this iteration that exact skipping already ruled out."""
        return self.outlook.ruled_out if self.outlook is not None else ()


_STYLE = {
    "pending": "dim",
    "running": "bold yellow",
    "difficult": "white on black",
    "pruned": "grey50",
    "skipped": "grey50",
    "error": "bold white on red",
}


def _cell_text(task: Task, cell: Cell, state: LiveState) -> Text:
    target = state.space.target if state.space else None
    if cell.status == "running":
        run = state.running.get(task)
        t, b = (run.timesteps, run.budget) if run is not None else (0, cell.budget or 1)
        text, style = f"▶{100 * t / max(b, 1):3.0f}%", _STYLE["running"]
    elif cell.status == "solved":
        frac = min(1.0, (cell.timesteps or 0) / max(cell.budget or 1, 1))
        grey = 93 - int(frac * 43)  # grey93 (few timesteps) .. grey50 (the whole budget)
        text, style = format_steps(cell.timesteps), f"black on grey{grey}"
    elif cell.status == "difficult":
        text, style = "■■■■", _STYLE["difficult"]
    elif cell.status == "pruned":
        text, style = "╱╱╱╱", _STYLE["pruned"]
    elif cell.status == "skipped" or (cell.status == "pending" and task in state.ruled_out):
        text, style = "skip", _STYLE["skipped"]
    elif cell.status == "error":
        text, style = "err!", _STYLE["error"]
    else:
        text, style = ("◎" if task == target else "·"), _STYLE["pending"]
    if cell.chosen_at is not None:
        text = f"★{text}" if cell.status != "pruned" else f"★{format_steps(cell.timesteps)}"
        style += " bold underline"
    return Text(f"{text:^7}", style=style)


def _screen_text(task: Task, cell: Cell, state: LiveState) -> Text:
    """A cell of the screening grid: the prior's zero-shot return on the task."""
    s = state.screening.get(task)
    if s is None:
        text, style = "", "dim"
    elif s.error is not None:
        text, style = "err!", _STYLE["error"]
    else:
        text = format_steps(s.mean_return)
        style = "bold green" if s.reaches_threshold else "cyan"
    return Text(f"{text:^7}", style=style)


_CellText = Callable[[Task, Cell, LiveState], Text]


def _grid(state: LiveState, cell_text: _CellText = _cell_text) -> RenderableType:
    space = state.space
    assert space is not None
    dims = space.dimensions
    if space.grid is None:  # a box without a grid: the tasks attempted (the target, scratch)
        return _task_list(state, list(state.cells), cell_text)
    if len(dims) == 1:
        table = Table(show_header=True, box=None, pad_edge=False)
        for v in dims[0].values:
            table.add_column(format_value(v), justify="center")
        table.add_row(*[cell_text(t, state.cells[t], state) for t in space.tasks])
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
                row.append(cell_text(task, state.cells[task], state))
            table.add_row(*row)
        return table
    return _task_list(state, list(space.tasks), cell_text)


def _task_list(state: LiveState, tasks: list[Task], cell_text: _CellText) -> RenderableType:
    table = Table(box=None, title="tasks")
    table.add_column("task")
    table.add_column("state")
    for t in tasks:
        table.add_row(t.label, cell_text(t, state.cells[t], state))
    return table


def _ends_in(state: LiveState) -> str:
    """The header's ETA: ``~likely``, and ``(at most ...)`` when more skipping is counted on."""
    eta = state.eta() if state.running and state.status == "running" else None
    if eta is None:
        return ""
    text = f" · iteration ends in ~{format_seconds(eta.likely)}"
    if eta.at_most >= 1.1 * eta.likely + 1.0:
        text += f" (at most {format_seconds(eta.at_most)})"
    return text


def _bars(state: LiveState) -> Table:
    """A bar per running attempt: its timesteps, its last evaluation's mean return and the
    best so far."""
    bars = Table(box=None, show_header=False, pad_edge=False)
    bars.add_column(justify="right")
    bars.add_column(width=30)
    bars.add_column()
    bars.add_column()
    for task, run in sorted(state.running.items()):
        returns = (
            f"return {format_return(run.last)} (best {format_return(run.best)})"
            if run.last is not None and run.best is not None
            else "return -"
        )
        bars.add_row(
            task.label,
            ProgressBar(total=max(run.budget, 1), completed=run.timesteps, width=30),
            f"{format_steps(run.timesteps)}/{format_steps(run.budget)}",
            Text(returns, style="cyan"),
        )
    return bars


def render(state: LiveState) -> RenderableType:
    """The whole screen for ``state``."""
    elapsed = state.clock() - state.started
    if state.space is None:
        return Text.assemble(
            (state.title, "bold"),
            f" · starting… {format_seconds(elapsed)} (loading the plugins, checking the "
            "environments, starting the workers)",
        )
    prior = state.prior.label if state.prior else "scratch"
    header = Text.assemble(
        (f"acg {state.method}", "bold"),
        f" · iteration {state.iteration} · prior {prior} · budget {format_steps(state.budget)}"
        f" · elapsed {format_seconds(elapsed)}",
        _ends_in(state),
        f" · {state.status}" if state.status != "running" else "",
    )
    parts: list[RenderableType] = [header, _grid(state)]
    if state.screening:
        parts.append(Text(f"zero-shot: the prior {prior}'s return before training", style="dim"))
        parts.append(_grid(state, _screen_text))
    if state.running:
        parts.append(_bars(state))
    path = " → ".join(t.label for t in state.path) or "-"
    parts.append(
        Text(
            f"path {path}\nsearch timesteps {format_steps(state.search_timesteps)} · attempts "
            f"{state.attempts} ({state.reused} reused) · workers {state.workers}"
        )
    )
    if state.skipped:
        parts.append(Text(f"skipped {state.skipped} (could not be chosen)", style="dim"))
    parts.append(
        Text(
            "· pending  ▶ running  grey: solved (timesteps)  ■ difficult  ╱ pruned  "
            "skip: skipped  ★ chosen  ◎ target",
            style="dim",
        )
    )
    if state.last:
        parts.append(Text(state.last, style="italic"))
    return Group(*parts)


class LiveScreen:
    """A listener that keeps a ``rich`` live screen of ``state`` drawn by ``draw`` up to date.

    Events are folded into the state under a lock; the screen refreshes 8 times a second from
    its own thread, drawing under the same lock. Opened before the run is put together, it
    shows what ``draw`` makes of the empty state ("starting…") at once; closed before any
    event came (a run refused before it starts), it erases itself."""

    def __init__(self, state: Any, draw: Any, console: Console | None = None) -> None:
        import threading

        self.state = state
        self._draw = draw
        self.console = console or Console()
        self._lock = threading.Lock()
        self._seen = False
        self._live = Live(
            console=self.console, refresh_per_second=8, transient=False, get_renderable=self._render
        )

    def _render(self) -> RenderableType:
        with self._lock:
            return self._draw(self.state)

    def __enter__(self) -> Any:
        self._live.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._live.transient = not self._seen
        self._live.refresh()
        self._live.__exit__(*exc)

    def __call__(self, event: Event) -> None:
        with self._lock:
            self._seen = True
            self.state.apply(event)


class LiveView(LiveScreen):
    """The live screen of ``acg plan`` and ``acg baseline`` (``title``: the command, shown
    until the run's first event)."""

    def __init__(self, console: Console | None = None, title: str = "acg") -> None:
        super().__init__(LiveState(title=title), render, console)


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

    def stamp(self) -> str:
        return f"[{time.monotonic() - self.started:8.2f}s]"

    def line(self, event: Event) -> str | None:
        """The event's line (``None`` for the quiet ones): time, kind, its description."""
        if event.quiet:
            return None
        body = event.describe()
        if event.names_method:
            body = f"method={getattr(event, 'method', '')} {body}"
        return f"{self.stamp()} {event.kind:<18} {body}"

    def __call__(self, event: Event) -> None:
        text = self.line(event)
        if text is not None:
            print(text, file=self.stream, flush=True)
