"""The held-out test set in the report: per seed and method the share of the test set its
policies master over training (:func:`~acg_core.results.held_out.held_out_curve`), the share
at the end, and its statistics over seeds.

The statistics are SciPy's (imported where they are needed, so a report of a study without a
test set needs no SciPy): the interquartile mean ``scipy.stats.trim_mean(x, 0.25)`` and the
mean with a 95 % percentile bootstrap interval (``scipy.stats.bootstrap``, seeded with
:data:`BOOTSTRAP_SEED`: the same report every time), over the seeds that evaluated the method;
paired per-seed differences against Algorithm 1 (``plan``) over the seeds both evaluated.
A study with no stored test-set evaluation has no :class:`HeldOutData` (``None``): its report
is the one it was before the test set existed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from acg_core.errors import AcgError
from acg_core.formatting import count, format_steps
from acg_core.methods import label
from acg_core.report.data import StudyData
from acg_core.results.held_out import HeldOutEvaluation, HeldOutPoint, held_out_curve
from acg_core.task import Task, TaskSpace

__all__ = [
    "BOOTSTRAP_RESAMPLES",
    "BOOTSTRAP_SEED",
    "HeldOutData",
    "HeldOutPaired",
    "HeldOutStat",
    "MethodHeldOut",
    "TestSet",
    "bootstrap_ci",
    "held_out_data",
    "held_out_lines",
    "held_out_stat",
    "step_values",
]

#: the bootstrap's resamples and seed (a report is the same every time it is written)
BOOTSTRAP_RESAMPLES = 9999
BOOTSTRAP_SEED = 0
CONFIDENCE = 0.95


@dataclass(frozen=True)
class TestSet:
    """The test set as the stored evaluations show it: its tasks, whether they are the space's
    grid (``kind`` ``grid``) or points drawn from the box (``sampled``, with the config's
    ``[evaluation] seed`` when the config says it)."""

    tasks: tuple[Task, ...]
    kind: str
    seed: int | None = None

    __test__ = False  # not a pytest class, whatever its name says

    def describe(self) -> str:
        if self.kind == "grid":
            return f"{count(len(self.tasks), 'task')}: the space's grid"
        drawn = f" (seed {self.seed})" if self.seed is not None else ""
        return f"{count(len(self.tasks), 'task')} sampled uniformly from the box{drawn}"


@dataclass(frozen=True)
class MethodHeldOut:
    """One method on one seed: its points over training; :attr:`final`: the last one (the
    policy it ended with)."""

    seed: int
    method: str
    points: tuple[HeldOutPoint, ...]

    @property
    def final(self) -> HeldOutPoint:
        return self.points[-1]


@dataclass(frozen=True)
class HeldOutStat:
    """Statistics over seeds of one number per seed (a percentage of the test set):
    interquartile mean, mean, the mean's 95 % bootstrap interval (``None`` with fewer than two
    seeds), ``n``, and the seeds left out (no value)."""

    iqm: float | None
    mean: float | None
    ci_low: float | None
    ci_high: float | None
    n: int
    per_seed: Mapping[int, float | None]

    @property
    def excluded(self) -> list[int]:
        return [s for s, v in self.per_seed.items() if v is None]

    def to_json(self) -> dict[str, Any]:
        return {
            "iqm": self.iqm,
            "mean": self.mean,
            "ci_low": self.ci_low,
            "ci_high": self.ci_high,
            "n": self.n,
            "excluded": self.excluded,
            "per_seed": {str(s): v for s, v in self.per_seed.items()},
        }


@dataclass(frozen=True)
class HeldOutPaired:
    """``a − b`` of the percentage mastered at the end, per seed where both were evaluated."""

    a: str
    b: str
    stat: HeldOutStat

    @property
    def comparison(self) -> str:
        return f"{self.a} - {self.b}"


@dataclass(frozen=True)
class HeldOutData:
    """A study's test-set evaluations, read and summarised for the report."""

    test_set: TestSet
    #: method -> its seeds' points, in seed order (methods in the study's order)
    methods: Mapping[str, tuple[MethodHeldOut, ...]]
    #: method -> the % of the test set its final policy masters, over seeds
    stats: Mapping[str, HeldOutStat]
    paired: tuple[HeldOutPaired, ...]
    #: one line per missing evaluation (a finished method with none, a policy not on every task)
    missing: tuple[str, ...]
    #: per method, per seed: task -> whether the final policy masters it
    final_mastered: Mapping[str, Mapping[int, Mapping[Task, bool]]]

    def to_json(self) -> dict[str, Any]:
        return {
            "test_set": {
                "tasks": len(self.test_set.tasks),
                "kind": self.test_set.kind,
                "seed": self.test_set.seed,
                "labels": [t.label for t in self.test_set.tasks],
            },
            "measure": "% of the test set mastered by the final policy",
            "statistics": "IQM (scipy.stats.trim_mean 0.25); mean with a 95 % percentile "
            f"bootstrap interval (scipy.stats.bootstrap, {BOOTSTRAP_RESAMPLES} resamples, "
            f"seed {BOOTSTRAP_SEED})",
            "methods": {m: s.to_json() for m, s in self.stats.items()},
            "paired": [
                {"comparison": p.comparison, "a": p.a, "b": p.b, **p.stat.to_json()}
                for p in self.paired
            ],
            "curves": {
                m: {
                    str(h.seed): [[p.timesteps, p.mastered, p.tasks] for p in h.points]
                    for h in rows
                }
                for m, rows in self.methods.items()
            },
            "missing": list(self.missing),
        }


# -- statistics --------------------------------------------------------------------------------
def _stats() -> ModuleType:
    """``scipy.stats``: only a study with a test set needs SciPy (one line, exit 2, without
    it)."""
    try:
        from scipy import stats
    except ImportError:
        raise AcgError(
            "the held-out test set's statistics need SciPy, which is not installed here: "
            "pip install 'scipy>=1.10'"
        ) from None
    return stats


def bootstrap_ci(values: Sequence[float] | np.ndarray) -> tuple[float | None, float | None]:
    """The 95 % percentile bootstrap interval of the mean of ``values`` (seeded); ``None``
    bounds with fewer than two values."""
    data = np.asarray(values, dtype=float)
    if data.size < 2:
        return None, None
    if np.all(data == data[0]):  # every resample is the same
        return float(data[0]), float(data[0])
    found = _stats().bootstrap(
        (data,),
        np.mean,
        n_resamples=BOOTSTRAP_RESAMPLES,
        confidence_level=CONFIDENCE,
        method="percentile",
        random_state=np.random.default_rng(BOOTSTRAP_SEED),
    )
    return float(found.confidence_interval.low), float(found.confidence_interval.high)


def held_out_stat(per_seed: Mapping[int, float | None]) -> HeldOutStat:
    """IQM, mean and bootstrap interval of the seeds' values (``None``: left out)."""
    usable = [float(v) for v in per_seed.values() if v is not None]
    if not usable:
        return HeldOutStat(None, None, None, None, 0, dict(per_seed))
    low, high = bootstrap_ci(usable)
    return HeldOutStat(
        float(_stats().trim_mean(usable, 0.25)),
        float(np.mean(usable)),
        low,
        high,
        len(usable),
        dict(per_seed),
    )


def step_values(points: Sequence[HeldOutPoint], xs: Sequence[float] | np.ndarray) -> np.ndarray:
    """One seed's share at each ``x``: the share of its last point at or before ``x`` (carried
    forward, also past its last point: a seed that stopped early keeps its last share); NaN
    before its first point."""
    ts = np.array([p.timesteps for p in points], dtype=float)
    shares = np.array([p.share for p in points], dtype=float)
    at = np.searchsorted(ts, np.asarray(xs, dtype=float), side="right") - 1
    return np.where(at >= 0, shares[np.maximum(at, 0)], np.nan)


# -- reading -----------------------------------------------------------------------------------
def _test_set(evaluations: Sequence[HeldOutEvaluation], study: StudyData) -> TestSet:
    """The test set: the space's grid when the config says ``tasks = "grid"`` (or, without
    that, when every evaluated task is a grid task and the space is no box, or they are the
    whole grid); otherwise the sampled points evaluated."""
    tasks = tuple(sorted({e.task for e in evaluations}))
    space: TaskSpace = study.space
    grid = space.grid
    evaluation = study.runs[0].config.get("evaluation")
    said = evaluation if isinstance(evaluation, Mapping) else {}
    on_grid = grid is not None and set(tasks) <= set(grid)
    if "tasks" in said:
        on_grid = on_grid and said["tasks"] == "grid"
    else:
        on_grid = on_grid and (not space.is_box or set(tasks) == set(grid or ()))
    if grid is not None and on_grid:
        return TestSet(tuple(grid), "grid")
    seed = said.get("seed", 0 if "tasks" in said else None)
    return TestSet(tasks, "sampled", int(seed) if isinstance(seed, int) else None)


def _missing(study: StudyData, test_set: TestSet, found: set[tuple[int, str]]) -> list[str]:
    """A line per finished method of a seed without evaluations, and per policy evaluated on
    fewer tasks than the test set has."""
    lines = []
    n = len(test_set.tasks)
    for run in study.runs:
        for m in study.methods:
            if run.results.get(m) is not None and (run.seed, m) not in found:
                lines.append(f"seed {run.seed}: {m} has no test-set evaluation")
    for run in study.runs:
        for m in study.methods:
            for p in held_out_curve(run.held_out, m):
                if p.tasks < n:
                    lines.append(
                        f"seed {run.seed}: {m}'s policy at {format_steps(p.timesteps)} "
                        f"timesteps was evaluated on {p.tasks} of {n} test tasks"
                    )
    return lines


def _final_mastered(
    run_evaluations: Sequence[HeldOutEvaluation], point: HeldOutPoint, method: str
) -> dict[Task, bool]:
    return {
        e.task: e.mastered
        for e in run_evaluations
        if e.method == method and e.policy == point.policy and e.timesteps == point.timesteps
    }


def held_out_data(study: StudyData) -> HeldOutData | None:
    """The study's test-set evaluations (``RunData.held_out`` of each seed) summarised, or
    ``None`` when no seed has any."""
    every = [e for run in study.runs for e in run.held_out]
    if not every:
        return None
    test_set = _test_set(every, study)
    stored = {e.method for e in every}
    names = [m for m in study.methods if m in stored] + sorted(stored - set(study.methods))
    methods: dict[str, tuple[MethodHeldOut, ...]] = {}
    final: dict[str, dict[int, dict[Task, bool]]] = {}
    for m in names:
        rows = []
        for run in study.runs:
            points = held_out_curve(run.held_out, m)
            if points:
                rows.append(MethodHeldOut(run.seed, m, points))
                final.setdefault(m, {})[run.seed] = _final_mastered(run.held_out, points[-1], m)
        methods[m] = tuple(rows)
    n = len(test_set.tasks)
    percent = {
        m: {run.seed: _final_percent(methods[m], run.seed, n) for run in study.runs} for m in names
    }
    stats = {m: held_out_stat(percent[m]) for m in names}
    paired = tuple(
        HeldOutPaired("plan", m, held_out_stat(_differences(percent["plan"], percent[m])))
        for m in names
        if m != "plan" and "plan" in percent
    )
    found = {(h.seed, m) for m, rows in methods.items() for h in rows}
    return HeldOutData(
        test_set, methods, stats, paired, tuple(_missing(study, test_set, found)), final
    )


def _final_percent(rows: Sequence[MethodHeldOut], seed: int, tasks: int) -> float | None:
    """The seed's % mastered by its last policy; ``None`` when that policy's evaluation is
    not complete (an interrupted study: a share of some test tasks is no share of the set)."""
    mine = next((h for h in rows if h.seed == seed), None)
    if mine is None or mine.final.tasks < tasks:
        return None
    return 100.0 * mine.final.share


def _differences(
    a: Mapping[int, float | None], b: Mapping[int, float | None]
) -> dict[int, float | None]:
    return {
        s: (va - vb) if (va := a.get(s)) is not None and (vb := b.get(s)) is not None else None
        for s in a
    }


# -- text --------------------------------------------------------------------------------------
def _pct(v: float | None, signed: bool = False) -> str:
    if v is None:
        return "-"
    return f"{v:+.1f}" if signed else f"{v:.1f}"


def _stat_text(s: HeldOutStat, *, signed: bool = False, unit: str = "%") -> str:
    if s.mean is None:
        return "no seed evaluated"
    text = f"IQM {_pct(s.iqm, signed)}{unit}, mean {_pct(s.mean, signed)}{unit}"
    if s.ci_low is not None:
        text += f" [{_pct(s.ci_low, signed)}, {_pct(s.ci_high, signed)}]"
    per = ", ".join(f"{seed}: {_pct(v, signed)}" for seed, v in s.per_seed.items() if v is not None)
    text += f" (n={s.n}; {per})"
    if s.excluded:
        text += f"; no value for seed(s) {', '.join(map(str, s.excluded))}"
    return text


def held_out_lines(data: HeldOutData) -> list[str]:
    """The test set's lines of ``report.txt``: what it is, each method's % mastered at the end
    and the paired differences against Algorithm 1."""
    lines = [
        f"held-out test set: {data.test_set.describe()}; % of the test set mastered at the end "
        "(IQM, mean [95% bootstrap CI] over seeds)"
    ]
    for m, s in data.stats.items():
        lines.append(f"  {label(m)}: {_stat_text(s)}")
    for p in data.paired:
        lines.append(
            f"  {p.comparison}, % mastered at the end (paired per seed): "
            + (
                _stat_text(p.stat, signed=True, unit=" points")
                if p.stat.n
                else "no seed where both were evaluated"
            )
        )
    return lines
