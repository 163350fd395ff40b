"""The report's tables: per method, per seed, and the paired per-seed differences.

Unsolved targets are reported honestly: a seed whose target was not solved within the budget
has no timesteps-to-solve (``None``, shown as ``not solved``); it is left out of the means and
intervals, and the rows say how many seeds were left out and which. It is never given the
budget. Methods not finished yet (an interrupted study) are left out the same way.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from acg_core.files import replacing
from acg_core.formatting import count, format_steps
from acg_core.methods import STUDY_METHODS, label
from acg_core.report.data import StudyData
from acg_core.report.headline import Headline, headline
from acg_core.report.held_out import HeldOutData, HeldOutStat, held_out_data, held_out_lines
from acg_core.report.stats import mean_ci
from acg_core.results import MethodResult

__all__ = [
    "COMPARISONS",
    "CONFIDENCE",
    "HELD_OUT_COLUMNS",
    "HELD_OUT_MEASURE",
    "MEASURES",
    "METHOD_NAMES",
    "Tables",
    "method_rows",
    "paired_rows",
    "seed_rows",
    "text_summary",
    "write_csv",
]

CONFIDENCE = 0.95
#: the built-in methods' names (a study's curriculum methods: :func:`acg_core.methods.label`)
METHOD_NAMES = {m.value: m.label for m in STUDY_METHODS}
#: paired differences, each "a − b" per seed
COMPARISONS = (("plan", "direct"), ("direct", "scratch"), ("plan", "scratch"))
MEASURES = ("target_timesteps", "path_timesteps")
#: methods.csv's columns of the held-out test set (only when the study has evaluations): the
#: % of the test set the final policy masters, over seeds
HELD_OUT_COLUMNS = (
    "held_out_mastered_iqm",
    "held_out_mastered_mean",
    "held_out_mastered_ci_low",
    "held_out_mastered_ci_high",
    "held_out_mastered_n",
    "held_out_mastered_per_seed",
)
#: paired.csv's measure of the held-out rows (percentage points, plan − the other method)
HELD_OUT_MEASURE = "held_out_mastered_percent"


def _wall(study: StudyData, seed: int, method: str, result: MethodResult | None) -> float | None:
    """Wall seconds of one method on one seed: summed over the sessions that ran it
    (``study.json``), or, for a plain run directory, the session that finished it."""
    run = study.record.run(seed) if study.record else None
    if run is not None and method in run.methods:
        value = run.methods[method].wall_seconds
        if value:
            return float(value)
    if result is not None:
        return result.totals.wall_seconds
    return None


def _attempt_seconds(run: Any, method: str) -> float | None:
    """The compute a method's attempts took: the sum of their wall seconds (each attempt runs
    on one worker), independent of the number of workers and of sessions. π₀ counts with the
    plan; an attempt copied from another method (``info.same_as``) counts with that one;
    speculative attempts are not included."""
    if run.results.get(method) is None:
        return None
    rows = [a for a in run.attempts.get(method, []) if "same_as" not in a.info]
    if method == "plan":
        rows += [a for a in run.attempts.get("initial", []) if "same_as" not in a.info]
    return round(sum(a.wall_seconds for a in rows), 3)


def seed_rows(study: StudyData) -> list[dict[str, Any]]:
    """One row per (seed, method): what the store says, unrounded."""
    rows = []
    for run in study.runs:
        for m in study.methods:
            s = run.summaries[m]
            rows.append(
                {
                    "seed": run.seed,
                    "method": m,
                    "status": s.status,
                    "target_solved": s.target_solved,
                    "target_timesteps": s.target_timesteps,
                    "path_timesteps": s.path_timesteps,
                    "search_timesteps": s.search_timesteps,
                    "wall_seconds": _wall(study, run.seed, m, run.results[m]),
                    "attempt_seconds": _attempt_seconds(run, m),
                    "curriculum": " → ".join(s.curriculum or ()) if m == "plan" else "",
                }
            )
    return rows


def _stat(values: dict[int, Any]) -> dict[str, Any]:
    usable = [float(v) for v in values.values() if v is not None]
    mean, low, high = mean_ci(usable, CONFIDENCE)
    return {
        "mean": mean,
        "ci_low": low,
        "ci_high": high,
        "n": len(usable),
        "excluded": [s for s, v in values.items() if v is None],
        "per_seed": values,
    }


Rows = list[dict[str, Any]]


def method_rows(study: StudyData, seeds: Rows | None = None) -> Rows:
    """One row per method: timesteps to solve the target, path and search timesteps (means
    and 95 % t-intervals over the seeds whose target was solved) and wall time. ``seeds``:
    :func:`seed_rows` of ``study``, if computed already."""
    seeds = seed_rows(study) if seeds is None else seeds
    out = []
    for m in study.methods:
        mine = [r for r in seeds if r["method"] == m]
        finished = [r for r in mine if r["status"] not in ("pending", "interrupted")]
        solved = {r["seed"] for r in finished if r["target_solved"]}
        row: dict[str, Any] = {
            "method": m,
            "name": label(m),
            "seeds": len(mine),
            "finished": len(finished),
            "not_finished": [r["seed"] for r in mine if r not in finished],
            "target_solved": len(solved),
            "target_not_solved": [r["seed"] for r in finished if not r["target_solved"]],
        }
        for measure in ("target_timesteps", "path_timesteps"):
            row[measure] = _stat({r["seed"]: r[measure] for r in mine})
        if m == "plan" or m in study.curricula:
            row["search_timesteps"] = _stat(
                {r["seed"]: r["search_timesteps"] if r["seed"] in solved else None for r in mine}
            )
        else:
            row["search_timesteps"] = None
        row["wall_seconds"] = _stat({r["seed"]: r["wall_seconds"] for r in finished})
        row["attempt_seconds"] = _stat({r["seed"]: r["attempt_seconds"] for r in finished})
        out.append(row)
    return out


def paired_rows(study: StudyData, rows: Rows | None = None) -> Rows:
    """Per-seed differences a − b for every comparison and measure, over the seeds where both
    methods solved the target; the others are listed as excluded. ``rows``: :func:`seed_rows`
    of ``study``, if computed already."""
    seeds = {(r["seed"], r["method"]): r for r in (seed_rows(study) if rows is None else rows)}
    out = []
    methods = set(study.methods)
    for a, b in COMPARISONS:
        if a not in methods or b not in methods:  # a box without a grid: no plan, no direct
            continue
        for measure in MEASURES:
            diffs: dict[int, Any] = {}
            for run in study.runs:
                va, vb = seeds[(run.seed, a)][measure], seeds[(run.seed, b)][measure]
                diffs[run.seed] = va - vb if va is not None and vb is not None else None
            stat = _stat(diffs)
            out.append({"comparison": f"{a} - {b}", "a": a, "b": b, "measure": measure, **stat})
    return out


def _per_seed(values: Mapping[int, Any], missing: str = "not solved") -> str:
    return ";".join(f"{s}:{missing if v is None else _num(v)}" for s, v in values.items())


def _num(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float) and not v.is_integer():
        return f"{v:.6g}"
    return str(int(v)) if isinstance(v, (int, float)) else str(v)


@dataclass(frozen=True)
class Tables:
    """A study's tables, computed once for the terminal, the CSV files and the report."""

    seeds: Rows
    methods: Rows
    paired: Rows
    headline: Headline
    #: the held-out test set's evaluations (``None``: the study has none)
    held_out: HeldOutData | None = None

    @classmethod
    def of(cls, study: StudyData) -> Tables:
        seeds = seed_rows(study)
        return cls(
            seeds,
            method_rows(study, seeds),
            paired_rows(study, seeds),
            headline(study),
            held_out_data(study),
        )


def write_csv(tables: Tables, out: Path) -> list[Path]:
    """``methods.csv``, ``seeds.csv``, ``paired.csv``, ``headline.csv`` in ``out``; returns
    their paths."""
    files = []
    held = tables.held_out
    methods = out / "methods.csv"
    with replacing(methods, newline="") as f:
        w = csv.writer(f)
        w.writerow(
            [
                "method",
                "name",
                "seeds",
                "finished",
                "target_solved",
                "target_not_solved",
                *(
                    f"{m}_{k}"
                    for m in ("target", "path", "search")
                    for k in ("mean", "ci_low", "ci_high", "n", "per_seed")
                ),
                "wall_seconds_mean",
                "wall_seconds_per_seed",
                "attempt_seconds_mean",
                "attempt_seconds_per_seed",
                *(HELD_OUT_COLUMNS if held is not None else ()),
            ]
        )
        for r in tables.methods:
            cells = [
                r["method"],
                r["name"],
                r["seeds"],
                r["finished"],
                r["target_solved"],
                ";".join(map(str, r["target_not_solved"])),
            ]
            for key in ("target_timesteps", "path_timesteps", "search_timesteps"):
                s = r[key]
                cells += (
                    [
                        _num(s["mean"]),
                        _num(s["ci_low"]),
                        _num(s["ci_high"]),
                        s["n"],
                        _per_seed(s["per_seed"]),
                    ]
                    if s
                    else ["", "", "", "", ""]
                )
            cells += [
                _num(r["wall_seconds"]["mean"]),
                _per_seed(r["wall_seconds"]["per_seed"], "-"),
                _num(r["attempt_seconds"]["mean"]),
                _per_seed(r["attempt_seconds"]["per_seed"], "-"),
            ]
            if held is not None:
                cells += _held_out_cells(held.stats.get(r["method"]))
            w.writerow(cells)
    files.append(methods)
    seeds = out / "seeds.csv"
    with replacing(seeds, newline="") as f:
        rows = tables.seeds
        dw = csv.DictWriter(f, fieldnames=list(rows[0]))
        dw.writeheader()
        for row in rows:
            dw.writerow(
                {
                    k: _num(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
                    for k, v in row.items()
                }
            )
    files.append(seeds)
    paired = out / "paired.csv"
    with replacing(paired, newline="") as f:
        w = csv.writer(f)
        w.writerow(
            [
                "comparison",
                "measure",
                "n_pairs",
                "excluded",
                "mean",
                "ci_low",
                "ci_high",
                "per_seed",
            ]
        )
        for r in tables.paired:
            w.writerow(
                [
                    r["comparison"],
                    r["measure"],
                    r["n"],
                    ";".join(map(str, r["excluded"])),
                    _num(r["mean"]),
                    _num(r["ci_low"]),
                    _num(r["ci_high"]),
                    _per_seed(r["per_seed"], "excluded"),
                ]
            )
        for p in held.paired if held is not None else ():
            w.writerow(
                [
                    p.comparison,
                    HELD_OUT_MEASURE,
                    p.stat.n,
                    ";".join(map(str, p.stat.excluded)),
                    _num(p.stat.mean),
                    _num(p.stat.ci_low),
                    _num(p.stat.ci_high),
                    _per_seed(p.stat.per_seed, "excluded"),
                ]
            )
    files.append(paired)
    top = out / "headline.csv"
    with replacing(top, newline="") as f:
        csv.writer(f).writerows(tables.headline.csv_rows())
    files.append(top)
    return files


def _held_out_cells(s: HeldOutStat | None) -> list[Any]:
    if s is None:
        return ["", "", "", "", 0, ""]
    return [
        _num(s.iqm),
        _num(s.mean),
        _num(s.ci_low),
        _num(s.ci_high),
        s.n,
        _per_seed(s.per_seed, "not evaluated"),
    ]


def _signed(v: float) -> str:
    return ("−" if v < 0 else "+") + format_steps(abs(v))


def _fmt_stat(
    s: dict[str, Any] | None, *, signed: bool = False, none: str = "no seed solved"
) -> str:
    if s is None:
        return "-"
    if s["mean"] is None:
        return none
    f = _signed if signed else format_steps
    text = f(s["mean"])
    if s["ci_low"] is not None:
        text += f" [{f(s['ci_low'])}, {f(s['ci_high'])}]"
    if s["excluded"]:
        text += f" (n={s['n']}, {len(s['excluded'])} excluded)"
    return text


def text_summary(study: StudyData, tables: Tables | None = None) -> list[str]:
    """The tables as lines for the terminal."""
    tables = Tables.of(study) if tables is None else tables
    lines = [
        f"study of {count(len(study.runs), 'seed')} ({', '.join(map(str, study.seeds))}); "
        "mean [95% CI] over seeds whose target was solved"
    ]
    for r in tables.methods:
        lines.append(
            f"  {r['name']}: target solved {r['target_solved']}/{r['finished']} finished; "
            f"target timesteps {_fmt_stat(r['target_timesteps'])}; "
            f"path {_fmt_stat(r['path_timesteps'])}"
            + (f"; search {_fmt_stat(r['search_timesteps'])}" if r["search_timesteps"] else "")
            + (f"; not finished: seeds {r['not_finished']}" if r["not_finished"] else "")
        )
    lines.append("paired per-seed differences (negative: the first needed fewer timesteps)")
    for r in tables.paired:
        lines.append(
            f"  {r['comparison']}, {r['measure'].replace('_', ' ')}: "
            + _fmt_stat(r, signed=True, none="no seed where both solved the target")
        )
    if tables.held_out is not None:
        lines += held_out_lines(tables.held_out)
    lines += tables.headline.lines()
    env = next((r.environment for r in study.runs if r.environment is not None), None)
    if env is not None:
        lines.append(f"environment (seed {study.runs[0].seed}): {env.summary()}")
    return lines
