"""The figures that say whether the curriculum paid for itself, per seed and over the seeds.

Three numbers answer it (docs/study.md, "The headline"):

* **solved**: in how many seeds Algorithm 1 reached the target (and direct transfer within B);
* **path ÷ direct**: Algorithm 1's path timesteps over direct transfer's (π₀ included in both);
  where the direct baseline was not run, its attempt on the target is Algorithm 1's
  first-iteration attempt on the target, the same training run;
* **search ÷ scratch**: every timestep Algorithm 1 trained (π₀ and every attempt) over the
  timesteps learning the target from scratch took.

A method that did not solve the target within its budget has no timesteps, only a lower bound
(more than π₀ + B for direct transfer, more than ``scratch_budget`` for scratch). The ratio of
such a seed is then a bound, not a value: kept, marked ``<``, and left out of the median, which
is taken over the exact ratios only. A seed where Algorithm 1 did not reach the target has no
ratio (``None``).

Each **episode curriculum** (a curriculum method, ``docs/curricula.md``) adds a line: in how many
seeds it reached the target within ``study.curriculum_budget``, and its timesteps (all its one
agent trained) over Algorithm 1's search timesteps; a seed where it did not reach the target is
censored at the cap, so its ratio is a lower bound, marked ``>``.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from acg_core.formatting import format_steps
from acg_core.report.data import RunData, StudyData
from acg_core.results import Curriculum

__all__ = [
    "BASELINES",
    "CurriculumLine",
    "Headline",
    "Ratio",
    "baselines_hint",
    "curriculum_lines",
    "headline",
    "plan_only",
]

#: the methods a curriculum is compared with
BASELINES = ("scratch", "direct")


@dataclass(frozen=True)
class Ratio:
    """``a ÷ b`` on one seed: exact (``bound`` is ``=``) or, where ``b`` was censored at its
    budget, an upper bound (``<``: the true ratio is smaller than ``value``); where ``a`` was,
    a lower bound (``>``)."""

    value: float
    bound: str = "="

    @property
    def exact(self) -> bool:
        return self.bound == "="

    def text(self) -> str:
        return f"{'' if self.exact else self.bound + ' '}{self.value:.2f}"

    def to_json(self) -> dict[str, Any]:
        return {"value": round(self.value, 4), "bound": self.bound}


@dataclass(frozen=True)
class CurriculumLine:
    """One curriculum method in the headline."""

    finished: int
    solved: int
    vs_search: Mapping[int, Ratio | None]


@dataclass(frozen=True)
class Headline:
    """The headline of a study (or a single run directory, as a study of one seed)."""

    seeds: tuple[int, ...]
    plan_finished: int
    plan_solved: int
    direct_finished: int
    direct_solved: int
    path_vs_direct: Mapping[int, Ratio | None]
    search_vs_scratch: Mapping[int, Ratio | None]
    skipped_attempts: Mapping[int, int | None]
    #: per curriculum method: (finished, solved, its timesteps ÷ Algorithm 1's search per seed)
    curricula: Mapping[str, CurriculumLine] = field(default_factory=dict)

    @staticmethod
    def median(ratios: Mapping[int, Ratio | None]) -> float | None:
        """Median of the exact ratios (bounds and missing seeds left out)."""
        exact = [r.value for r in ratios.values() if r is not None and r.exact]
        return statistics.median(exact) if exact else None

    def lines(self) -> list[str]:
        """The headline as lines of ``report.txt``."""
        out = [
            "headline (does the curriculum pay for itself?)",
            f"  Algorithm 1 reached the target: {self.plan_solved}/{self.plan_finished} "
            f"finished; direct transfer within B: {self.direct_solved}/{self.direct_finished}",
        ]
        for name, ratios in (
            ("path ÷ direct's path", self.path_vs_direct),
            ("search ÷ scratch on the target", self.search_vs_scratch),
        ):
            out.append(f"  {name}: {_describe(ratios)}")
        for name, line in self.curricula.items():
            out.append(
                f"  {name} (episode curriculum) reached the target: {line.solved}/{line.finished} "
                f"finished; its timesteps ÷ Algorithm 1's search: {_describe(line.vs_search)}"
            )
        skipped = [v for v in self.skipped_attempts.values() if v is not None]
        if skipped:
            per_seed = ", ".join(
                f"{s}: {v}" for s, v in self.skipped_attempts.items() if v is not None
            )
            out.append(f"  attempts skipped by exact skipping: {sum(skipped)} ({per_seed})")
        return out

    def to_json(self) -> dict[str, Any]:
        def ratios(values: Mapping[int, Ratio | None]) -> dict[str, Any]:
            return {
                "median_of_exact": self.median(values),
                "per_seed": {str(s): r.to_json() if r else None for s, r in values.items()},
            }

        return {
            "plan_finished": self.plan_finished,
            "plan_solved": self.plan_solved,
            "direct_finished": self.direct_finished,
            "direct_solved": self.direct_solved,
            "path_vs_direct": ratios(self.path_vs_direct),
            "search_vs_scratch": ratios(self.search_vs_scratch),
            "skipped_attempts": {str(s): v for s, v in self.skipped_attempts.items()},
            "curricula": {
                m: {
                    "finished": line.finished,
                    "solved": line.solved,
                    "vs_plan_search": ratios(line.vs_search),
                }
                for m, line in self.curricula.items()
            },
        }

    def csv_rows(self) -> list[list[Any]]:
        """``headline.csv``: one row per seed."""
        rows: list[list[Any]] = [
            ["seed", "path_vs_direct", "path_vs_direct_bound", "search_vs_scratch",
             "search_vs_scratch_bound", "skipped_attempts"]
        ]  # fmt: skip
        for seed in self.seeds:
            row: list[Any] = [seed]
            for values in (self.path_vs_direct, self.search_vs_scratch):
                r = values.get(seed)
                row += [f"{r.value:.4f}", r.bound] if r else ["", ""]
            skipped = self.skipped_attempts.get(seed)
            row.append("" if skipped is None else skipped)
            rows.append(row)
        return rows


def _describe(ratios: Mapping[int, Ratio | None]) -> str:
    exact = {s: r for s, r in ratios.items() if r is not None and r.exact}
    missing = [s for s, r in ratios.items() if r is None]
    parts = []
    median = Headline.median(ratios)
    if median is not None:
        values = ", ".join(f"{s}: {r.text()}" for s, r in exact.items())
        parts.append(f"median {median:.2f} over {len(exact)} seed(s) ({values})")
    for bound, why in (
        ("<", "bounds where the other method did not solve within its budget"),
        (">", "bounds where it did not solve within its cap"),
    ):
        bounds = {s: r for s, r in ratios.items() if r is not None and r.bound == bound}
        if bounds:
            values = ", ".join(f"{s}: {r.text()}" for s, r in bounds.items())
            parts.append(f"{why} ({values})")
    if missing:
        parts.append(f"no ratio for seed(s) {', '.join(map(str, missing))}")
    return "; ".join(parts) or "no seed"


def _initial_timesteps(run: RunData) -> int | None:
    a0 = run.initial_attempt()
    return a0.timesteps if a0 is not None and a0.solved else None


def _direct_target(run: RunData) -> tuple[bool, int] | None:
    """Direct transfer's attempt on the target, (solved, timesteps): from the direct baseline,
    or, where it was not run, Algorithm 1's first-iteration attempt on the target, which is the
    same training run (same prior π₀, budget B and seed: common random numbers)."""
    direct = run.summaries.get("direct")
    if direct is not None and direct.status not in ("pending", "interrupted", "failed"):
        return direct.target_solved, direct.target_timesteps or 0
    result = run.results.get("plan")
    if not isinstance(result, Curriculum) or not result.iterations:
        return None
    first, target = result.iterations[0], run.space.target.label
    budget = int(run.config["run"]["budget"])
    if first.iteration != 1 or first.prior_label != run.space.initial.label:
        return None
    row = next((a for a in first.attempts if a.label == target), None)
    if row is None or first.budget != budget:
        return None
    return row.solved, row.timesteps


def _path_vs_direct(run: RunData) -> Ratio | None:
    plan = run.summaries.get("plan")
    initial = _initial_timesteps(run)
    found = _direct_target(run)
    if plan is None or plan.path_timesteps is None or initial is None or found is None:
        return None
    solved, timesteps = found
    if solved:
        return Ratio(plan.path_timesteps / (initial + timesteps))
    # direct transfer needed more than π₀ + B: the ratio is below plan / (π₀ + B)
    return Ratio(plan.path_timesteps / (initial + int(run.config["run"]["budget"])), "<")


def _search_vs_scratch(run: RunData) -> Ratio | None:
    plan, scratch = run.summaries.get("plan"), run.summaries.get("scratch")
    if plan is None or plan.path_timesteps is None or plan.search_timesteps is None:
        return None
    if scratch is None:
        return None
    if scratch.target_timesteps is not None:
        return Ratio(plan.search_timesteps / scratch.target_timesteps)
    if scratch.status == "unsolved":
        return Ratio(plan.search_timesteps / int(run.config["run"]["scratch_budget"]), "<")
    return None


def _curriculum_vs_search(run: RunData, method: str) -> Ratio | None:
    """A curriculum method's timesteps over Algorithm 1's search timesteps; censored at the
    cap (``study.curriculum_budget``) where it did not reach the target."""
    plan, mine = run.summaries.get("plan"), run.summaries.get(method)
    if plan is None or plan.path_timesteps is None or not plan.search_timesteps:
        return None
    if mine is None or mine.status in ("pending", "interrupted", "failed"):
        return None
    if mine.target_timesteps is not None:
        return Ratio(mine.target_timesteps / plan.search_timesteps)
    return Ratio((mine.search_timesteps or 0) / plan.search_timesteps, ">")


def _curriculum_line(study: StudyData, method: str) -> CurriculumLine:
    done = [
        s
        for r in study.runs
        if (s := r.summaries.get(method)) is not None and s.status not in ("pending", "interrupted")
    ]
    return CurriculumLine(
        finished=len(done),
        solved=sum(s.target_solved for s in done),
        vs_search={r.seed: _curriculum_vs_search(r, method) for r in study.runs},
    )


def _skipped(run: RunData) -> int | None:
    result = run.results.get("plan")
    if not isinstance(result, Curriculum):
        return None
    return result.execution.skipped_attempts if result.execution else None


def headline(study: StudyData) -> Headline:
    """The headline of ``study``, from its stored results."""

    plans = [s for r in study.runs if (s := r.summaries.get("plan")) is not None]
    plan = [s.target_solved for s in plans if s.status not in ("pending", "interrupted")]
    direct = [found[0] for r in study.runs if (found := _direct_target(r)) is not None]
    return Headline(
        seeds=tuple(study.seeds),
        plan_finished=len(plan),
        plan_solved=sum(plan),
        direct_finished=len(direct),
        direct_solved=sum(direct),
        path_vs_direct={r.seed: _path_vs_direct(r) for r in study.runs},
        search_vs_scratch={r.seed: _search_vs_scratch(r) for r in study.runs},
        skipped_attempts={r.seed: _skipped(r) for r in study.runs},
        curricula={m: _curriculum_line(study, m) for m in study.curricula},
    )


# -- what exists before the baselines do --------------------------------------------------------
def plan_only(study: StudyData) -> bool:
    """True when Algorithm 1 has finished on some seed and no baseline has even started on
    any (``acg plan`` alone, as the README's first job leaves it): nothing is there to
    compare with yet. (A baseline cut short has attempts stored: its report says what is
    missing, seed by seed.)"""
    runs = study.runs
    return any(run.results.get("plan") for run in runs) and not any(
        run.results.get(m) or run.attempts.get(m) for run in runs for m in BASELINES
    )


def curriculum_lines(study: StudyData) -> list[str]:
    """What Algorithm 1 found, one line per seed that finished it: the status, the path with
    each step's timesteps, the path and search timesteps and the wall time."""
    lines = []
    for run in study.runs:
        plan = run.results.get("plan")
        if not isinstance(plan, Curriculum):
            continue
        path = " → ".join(f"{s.label} ({format_steps(s.timesteps)})" for s in plan.curriculum)
        t = plan.totals
        lines.append(
            f"seed {run.seed}: {plan.status}: {path or '-'}; path "
            f"{format_steps(t.path_timesteps)}, search {format_steps(t.search_timesteps)} "
            f"timesteps, wall {t.wall_seconds:.1f} s"
        )
    return lines


def baselines_hint(study: StudyData) -> str:
    """One line: the commands that add the baselines to a report that has none yet."""
    d = study.directory
    if study.kind == "study":
        config = (study.record.config.path if study.record is not None else None) or "CONFIG"
        return (
            f"no baselines yet: `acg study {config} --out {d} --resume --seeds "
            f"{len(study.runs)} --methods scratch,direct` adds them"
        )
    return (
        f"no baselines yet: `acg baseline scratch CONFIG --out {d}` and `acg baseline direct "
        f"CONFIG --out {d}` add them (CONFIG: the configuration of the run), or `acg study "
        "CONFIG` runs every method on several seeds"
    )
