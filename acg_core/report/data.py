"""Read a run directory or a study directory into what the report draws and tabulates.

Everything comes from the stores (``run.sqlite``: the attempts with their learning curves, and
each method's result); nothing is retrained and no policy file is opened. A study directory is
one with ``study.json`` or ``seed-<s>/run.sqlite`` folders; a run directory (``acg plan`` /
``acg baseline``) is read as a study of one seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from acg_core.errors import StoreError
from acg_core.interfaces import Attempt
from acg_core.methods import is_curriculum, study_methods
from acg_core.results import (
    BaselineResult,
    Curriculum,
    MethodResult,
    MethodSummary,
    StudyRecord,
    parse_json,
)
from acg_core.results.environment import Environment, differences
from acg_core.results.held_out import HeldOutEvaluation
from acg_core.storage.directory import (
    STORE_FILE,
    STUDY_FILE,
    RunDirectory,
    StudyDirectory,
    study_fingerprint,
)
from acg_core.storage.lock import holder
from acg_core.storage.store import RunStore
from acg_core.task import Task, TaskSpace

__all__ = ["IterationView", "RunData", "Segment", "StudyData", "curve_of", "load"]


@dataclass(frozen=True)
class Segment:
    """One attempt on a method's way to the target, placed after the ones before it."""

    label: str
    start: int  # timesteps trained on the way before this attempt
    timesteps: int
    solved: bool
    curve: tuple[tuple[int, float], ...]


@dataclass(frozen=True)
class IterationView:
    """One iteration of Algorithm 1 as Figs. 5-7 draw it."""

    iteration: int
    budget: int
    prior: Task
    attempts: dict[Task, tuple[bool, int]]  # task -> (solved, timesteps)
    chosen: Task | None
    pruned: frozenset[Task]  # no longer between the chosen task and the target
    removed: frozenset[Task]  # not a candidate in this iteration (removed earlier, or M_0)
    skipped: frozenset[Task] = frozenset()  # could not be chosen: not attempted (exact skipping)
    screening: dict[Task, float] = field(default_factory=dict)  # the prior's zero-shot returns


@dataclass
class RunData:
    """One run directory (one seed): its space, stored results and attempts."""

    seed: int
    directory: Path
    space: TaskSpace
    config: dict[str, Any]
    results: dict[str, MethodResult | None]
    attempts: dict[str, list[Attempt]]  # method (and "initial") -> non-speculative attempts
    summaries: dict[str, MethodSummary] = field(default_factory=dict)
    environment: Environment | None = None
    #: the test-set evaluations of every method's policies (``[evaluation]``; none without)
    held_out: tuple[HeldOutEvaluation, ...] = ()

    @property
    def threshold(self) -> float:
        return float(self.config["run"]["threshold"])

    def baseline(self, method: str) -> dict[Task, Attempt]:
        """The baseline's attempt on each task its result file lists (direct: π₀ on the
        initial task). A store may hold more (an earlier ``scratch_tasks = "all"`` run cut
        short): those are real attempts but not part of the result."""
        rows = {a.task: a for a in self.attempts.get(method, []) if a.error is None}
        result = self.results.get(method)
        if isinstance(result, BaselineResult):
            listed = {Task.of(r.params) for r in result.tasks}
            rows = {t: a for t, a in rows.items() if t in listed}
        if method == "direct" and self.results.get("direct") is not None:
            for a in self.attempts.get("initial", []):
                rows.setdefault(a.task, a)
        return rows

    def initial_attempt(self) -> Attempt | None:
        return next(
            (a for a in self.attempts.get("initial", []) if a.task == self.space.initial), None
        )

    def iterations(self) -> list[IterationView]:
        """Algorithm 1's iterations (1, 2, …) replayed from the stored curriculum: the
        candidates of iteration i+1 are those of i minus the tasks solved in i and those
        pruned after i."""
        result = self.results.get("plan")
        if not isinstance(result, Curriculum):
            return []
        space = self.space
        candidates = set(space.tasks) - {space.initial}
        views = []
        for it in result.iterations:
            attempts = {space.task(a.params): (a.solved, a.timesteps) for a in it.attempts}
            chosen = space.task(it.chosen) if it.chosen else None
            pruned = frozenset(space.task(p) for p in it.pruned)
            views.append(
                IterationView(
                    it.iteration,
                    it.budget,
                    space.task(it.prior),
                    attempts,
                    chosen,
                    pruned,
                    frozenset(set(space.tasks) - candidates),
                    frozenset(space.task(p) for p in it.skipped),
                    {space.task(r.params): r.mean_return for r in it.screening},
                )
            )
            if chosen is not None:
                candidates -= {t for t, (ok, _) in attempts.items() if ok} | pruned
        return views

    def chain(self, method: str) -> list[Attempt]:
        """The attempts the method trained on its way to the target, in order: scratch — the
        target from scratch; direct — π₀, then the target from π₀; plan — π₀, each chosen task,
        and (stuck) the last iteration's unsolved attempt on the target. Empty when the method
        has no stored result."""
        if self.results.get(method) is None:
            return []
        if is_curriculum(method) or method == "scratch":  # one attempt: the target's
            return self._on_target(method)
        a0 = self.initial_attempt()
        start = [a0] if a0 else []
        if method == "direct":
            return start + self._on_target("direct")
        return start + self._plan_chain()

    def _on_target(self, method: str) -> list[Attempt]:
        """The method's first attempt on the target, if any."""
        return [a for a in self.attempts.get(method, []) if a.task == self.space.target][:1]

    def _plan_chain(self) -> list[Attempt]:
        """Algorithm 1's chosen attempts after π₀, in order; when the target was not chosen,
        ended by the last iteration's attempt on it."""
        by_key = {(a.iteration, a.task): a for a in self.attempts.get("plan", [])}
        target = self.space.target
        chain: list[Attempt] = []
        last_target = None
        for view in self.iterations():
            if view.chosen is not None and (view.iteration, view.chosen) in by_key:
                chain.append(by_key[(view.iteration, view.chosen)])
            elif (view.iteration, target) in by_key:
                last_target = by_key[(view.iteration, target)]
        if (not chain or chain[-1].task != target) and last_target is not None:
            chain.append(last_target)
        return chain

    def path(self, method: str) -> list[Segment]:
        """:meth:`chain` as segments placed one after the other."""
        segments, start = [], 0
        for a in self.chain(method):
            segments.append(Segment(a.label, start, a.timesteps, a.solved, a.curve))
            start += a.timesteps
        return segments

    def attempt_on(self, method: str, task: Task) -> Attempt | None:
        """The method's attempt on ``task`` whose policy shows what it learned there: the one
        on its way to the target (:meth:`chain`; on the target, the final policy), else its
        latest attempt on that task (Algorithm 1: the last iteration that attempted it)."""
        on_path = [a for a in self.chain(method) if a.task == task]
        if on_path:
            return on_path[-1]
        if self.results.get(method) is None:
            return None
        if method == "plan":
            tried = [a for a in self.attempts.get("plan", []) if a.task == task and not a.error]
            return max(tried, key=lambda a: a.iteration) if tried else None
        return self.baseline(method).get(task)


@dataclass
class StudyData:
    """The seeds of a study (or the one seed of a run directory)."""

    directory: Path
    kind: str  # "study" | "run"
    runs: list[RunData]
    record: StudyRecord | None
    notes: list[str] = field(default_factory=list)

    @property
    def space(self) -> TaskSpace:
        return self.runs[0].space

    @property
    def threshold(self) -> float:
        return self.runs[0].threshold

    @property
    def seeds(self) -> list[int]:
        return [r.seed for r in self.runs]

    @property
    def methods(self) -> tuple[str, ...]:
        """The study's methods in the tables' order: scratch, direct, Algorithm 1, then the
        curriculum methods (``study.json``'s order, then any other a store holds); on a box
        without a grid, where Algorithm 1 and the direct baseline cannot run, not those two."""
        names = study_methods(self.curricula)
        if self.runs and self.space.grid is None:
            return tuple(m for m in names if m not in ("plan", "direct"))
        return names

    @property
    def curricula(self) -> tuple[str, ...]:
        """The curriculum methods of the study (``docs/curricula.md``)."""
        listed = [m for m in (self.record.methods if self.record else ()) if is_curriculum(m)]
        stored = [m for r in self.runs for m in r.results if is_curriculum(m)]
        return tuple(dict.fromkeys([*listed, *stored]))


def curve_of(
    segments: list[Segment], threshold: float, *, paper_style: bool = False
) -> tuple[list[float], list[float], list[tuple[float, str]]]:
    """The points of a method's curve along cumulative timesteps, and its switches
    ``(timesteps, label of the next task)``.

    Each attempt's evaluation curve is cut at its timesteps (where it solved, so the next task
    starts there) and shifted by the timesteps before it. ``paper_style``: the k attempts before
    the last are rescaled so that attempt j ends at j/(k+1) of the threshold (the paper's
    drawing of intermediate tasks at 1/3 and 2/3); those returns are then not real.
    """
    xs: list[float] = []
    ys: list[float] = []
    switches: list[tuple[float, str]] = []
    k = len(segments) - 1
    for j, seg in enumerate(segments):
        if j > 0:
            switches.append((float(seg.start), seg.label))
        points = [(t, r) for t, r in seg.curve if t <= seg.timesteps] or list(seg.curve)
        scale = None
        if paper_style and j < k and points:
            top = max(r for _, r in points) or 1.0
            scale = (j + 1) / (k + 1) * threshold / top
        for t, r in points:
            xs.append(float(seg.start + t))
            ys.append(float(r * scale) if scale is not None else float(r))
    return xs, ys, switches


def _open(directory: Path) -> RunStore:
    return RunStore.read_only(directory)


def _held_out(store: RunStore) -> tuple[HeldOutEvaluation, ...]:
    """The store's test-set evaluations (none in a store without the ``held_out`` table)."""
    return tuple(store.held_out())


def load_run(directory: Path, seed: int | None = None) -> RunData:
    """One run directory, read from its store."""
    store = _open(directory)
    try:
        config = store.config
        space = TaskSpace.from_dict(config["space"])
        names = study_methods(m for m in store.methods() if is_curriculum(m))
        if space.grid is None:  # a box without a grid: Algorithm 1 and direct cannot run
            names = tuple(m for m in names if m not in ("plan", "direct"))
        results: dict[str, MethodResult | None] = {m: store.result(m) for m in names}
        attempts: dict[str, list[Attempt]] = {}
        for a in store.attempts(include_speculative=False):
            attempts.setdefault(a.method, []).append(a)
        environment = store.environment
        held_out = _held_out(store)
    finally:
        store.close()
    run = RunData(
        seed if seed is not None else int(config["run"]["seed"]),
        directory,
        space,
        config,
        results,
        attempts,
        environment=environment,
        held_out=held_out,
    )
    run.summaries = {
        m: r.summary() if (r := results[m]) else MethodSummary.pending() for m in results
    }
    return run


def _every_method(study: StudyData) -> StudyData:
    """Every seed with a result slot and a ``pending`` summary for each method of the study
    (a curriculum method that has not run on that seed yet)."""
    for run in study.runs:
        for m in study.methods:
            run.results.setdefault(m, None)
            run.summaries.setdefault(m, MethodSummary.pending())
    return study


def environment_notes(runs: list[RunData]) -> list[str]:
    """A note for every seed whose store was made under another environment than the first
    seed's: its figures reproduce only in distribution, not exactly."""
    known = [r for r in runs if r.environment is not None]
    if not known:
        return []
    first = known[0]
    assert first.environment is not None
    notes = []
    for run in known[1:]:
        assert run.environment is not None
        changed = differences(first.environment, run.environment)
        if changed:
            notes.append(
                f"seed {run.seed} ran under another environment than seed {first.seed} "
                f"({'; '.join(changed[:3])}): the seeds are comparable in "
                "distribution only"
            )
    return notes


def _study_record(path: Path) -> StudyRecord | None:
    if not path.exists():
        return None
    try:
        return StudyRecord.from_json(parse_json(path.read_text()))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise StoreError(f"{path}: not a readable acg study file ({exc})") from None


def _running(record: StudyRecord, directory: Path) -> tuple[StudyRecord, str]:
    """A study whose file says ``running``: still running when a process holds its lock,
    otherwise it was stopped without writing its file (``kill -9``, a power cut) and is read as
    ``interrupted``."""
    pid = holder(directory)
    if pid is not None:
        return record, f"the study is still running (pid {pid}): only what is finished is shown"
    return replace(record, status="interrupted"), (
        f"{STUDY_FILE} says running but no acg process holds {directory}: the study was "
        f"killed; continue it with acg study --out {directory} --resume"
    )


def load(directory: str | Path) -> StudyData:
    """A study directory or a run directory; :class:`StoreError` (exit 2) for anything else."""
    d = Path(directory)
    study = StudyDirectory(d)
    seed_dirs = study.seeds()
    record = _study_record(study.record)
    if record is not None or seed_dirs:
        found = dict(seed_dirs)
        notes = [
            f"seed {s} is listed in {STUDY_FILE} but has no run store yet (not reported)"
            for s in (record.seeds if record else ())
            if s not in found
        ]
        if record is not None and record.status == "running":
            record, note = _running(record, d)
            notes.insert(0, note)
        runs = [load_run(folder.path, s) for s, folder in seed_dirs]
        if not runs:
            raise StoreError(
                f"{directory}: a study directory with no finished attempts yet "
                "(no seed-<s>/run.sqlite); continue it with acg study --resume"
            )
        if len({study_fingerprint(r.config) for r in runs}) > 1:
            raise StoreError(
                f"{directory}: its seed directories hold different configurations; "
                "accepted: a directory made by one acg study"
            )
        return _every_method(StudyData(d, "study", runs, record, notes + environment_notes(runs)))
    if RunDirectory(d).exists():
        return _every_method(StudyData(d, "run", [load_run(d)], None, []))
    raise StoreError(
        f"{directory}: not a run directory (no {STORE_FILE}) nor a study directory "
        f"(no {STUDY_FILE}); accepted: the --out of acg plan, acg baseline or acg study"
    )
