"""CURROT's point-mass protocol on acg: the teachers against the target-only default
(docs/teachers.md, "The point mass (currot's benchmark)").

One command::

    python benchmarks/point_mass.py --seeds 3        # the full protocol (hours)
    python benchmarks/point_mass.py --smoke          # 1 seed, 8,192 steps: the script works

copies ``examples/point_mass.toml`` into ``OUT/point_mass.toml`` once (the snapshot every later
call resumes from: editing the example does not change a study under way), runs

    acg study OUT/point_mass.toml --seeds K --methods M,... --out OUT/study --resume --plain \
        --workers W

and reads the study and its stores into ``docs/results/point_mass.md`` and ``.json``: per
method, how many seeds reached the target's threshold, the timesteps to it, and the mean
evaluation return on the target over training (the stored curves). ``--smoke`` shrinks the
snapshot's budgets (PPO ``n_steps`` 1,024, every budget 8,192, an evaluation every 2,048 steps)
and, by default, runs ``scratch`` and ``alp-gmm`` only. The methods default to the snapshot's
``[study] methods``.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from acg_core.storage.store import RunStore

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "point_mass.toml"
RESULTS = ROOT / "docs" / "results"
#: the smoke run's replacements of the snapshot's settings
SMOKE = {
    "n_steps": "1024",
    "budget": "8192",
    "initial_budget": "8192",
    "scratch_budget": "8192",
    "curriculum_budget": "8192",
    "eval_every": "2048",
}
SMOKE_METHODS = ("scratch", "alp-gmm")
#: the teachers being written (docs/teachers.md): counted in the full run's estimate until
#: the example's [study] methods lists them
COMING: tuple[str, ...] = ()


@dataclass
class SeedResult:
    """One method on one seed."""

    method: str
    seed: int
    status: str
    solved: bool
    target_timesteps: int | None
    trained: int
    steps_per_second: float | None
    #: ``[timesteps, mean evaluation return on the target]``; for ``direct`` the timesteps
    #: count its initial policy's training too
    curve: list[list[float]] = field(default_factory=list)


@dataclass
class MethodSummary:
    method: str
    reached: int
    seeds: int
    timesteps_median: float | None
    final_return_mean: float | None
    best_return_mean: float | None


@dataclass
class PointMassBenchmark:
    """``docs/results/point_mass.json``."""

    smoke: bool
    config: str
    threshold: float
    seeds: list[int]
    methods: list[str]
    date: str
    machine: str
    command: str
    wall_seconds: float
    results: list[SeedResult] = field(default_factory=list)
    summaries: list[MethodSummary] = field(default_factory=list)
    #: the full protocol's training timesteps per method and seed, and its estimated hours
    full_timesteps: dict[str, int] = field(default_factory=dict)
    full_hours_estimate: float | None = None
    #: attempts the study ran at once (``acg study --workers``; its seeds run side by side)
    workers: int = 1

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> PointMassBenchmark:
        results = [SeedResult(**r) for r in data["results"]]
        summaries = [MethodSummary(**s) for s in data["summaries"]]
        return cls(**{**data, "results": results, "summaries": summaries})


def snapshot(out: Path, smoke: bool) -> Path:
    """``OUT/point_mass.toml``: the example as it is now (with the smoke budgets), written
    once; a later call uses the snapshot it finds."""
    path = out / "point_mass.toml"
    if path.exists():
        return path
    text = EXAMPLE.read_text()
    if smoke:
        for key, value in SMOKE.items():
            text, n = re.subn(rf"(?m)^{key} = [^#\n]*", f"{key} = {value} ", text)
            if n != 1:
                raise SystemExit(f"{EXAMPLE}: expected one '{key} = ...' line, found {n}")
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def full_timesteps(config: dict[str, Any]) -> dict[str, int]:
    """Each method's training timesteps per seed under ``config`` (direct: at most)."""
    run, study = config["run"], config.get("study", {})
    curriculum = int(study.get("curriculum_budget", run["scratch_budget"]))
    grid = int(config["space"].get("n", 1)) ** len(config["space"]["target"])
    out = {"scratch": int(run["scratch_budget"])}
    out["direct"] = int(run["initial_budget"]) + (grid - 1) * int(run["budget"])
    for method in (*study.get("methods", []), *COMING):
        out.setdefault(method, curriculum)
    return out


def _target_curve(
    store: RunStore, method: str, target: dict[str, float]
) -> tuple[list[list[float]], float]:
    want = {k: float(v) for k, v in target.items()}
    attempts = [a for a in store.attempts(method) if dict(a.task.params) == want]
    offset = 0
    if method == "direct":
        offset = sum(a.timesteps for a in store.attempts("initial"))
    if not attempts:
        return [], float("nan")
    last = attempts[-1]
    sps = float(last.info.get("steps_per_second", float("nan")))
    return [[float(t + offset), float(r)] for t, r in last.curve], sps


def collect(study_dir: Path, methods: list[str], target: dict[str, float]) -> list[SeedResult]:
    study = json.loads((study_dir / "study.json").read_text())
    out = []
    for run in study["runs"]:
        store = RunStore.read_only(study_dir / run["directory"])
        for method in methods:
            m = run["methods"].get(method)
            if m is None or m["status"] == "pending":
                continue
            curve, sps = _target_curve(store, method, target)
            out.append(
                SeedResult(
                    method=method,
                    seed=int(run["seed"]),
                    status=m["status"],
                    solved=bool(m["target_solved"]),
                    target_timesteps=m["target_timesteps"],
                    trained=int(m["search_timesteps"] or 0),
                    steps_per_second=None if sps != sps else sps,
                    curve=curve,
                )
            )
    return out


def summarise(results: list[SeedResult], methods: list[str]) -> list[MethodSummary]:
    out = []
    for method in methods:
        rows = [r for r in results if r.method == method]
        if not rows:
            continue
        reached = [r.target_timesteps for r in rows if r.solved and r.target_timesteps]
        finals = [r.curve[-1][1] for r in rows if r.curve]
        bests = [max(p[1] for p in r.curve) for r in rows if r.curve]
        out.append(
            MethodSummary(
                method=method,
                reached=len(reached),
                seeds=len(rows),
                timesteps_median=statistics.median(reached) if reached else None,
                final_return_mean=statistics.fmean(finals) if finals else None,
                best_return_mean=statistics.fmean(bests) if bests else None,
            )
        )
    return out


def _num(v: float | None, fmt: str = "{:.1f}") -> str:
    return "—" if v is None else fmt.format(v)


def markdown(bench: PointMassBenchmark) -> str:
    kind = "a smoke run (tiny budgets; not the protocol)" if bench.smoke else "the full protocol"
    lines = [
        "# The point mass (CURROT's benchmark): results",
        "",
        f"Written by `{bench.command}` on {bench.date} ({bench.machine}): {kind}. "
        f"Config: `{bench.config}`; threshold {bench.threshold:g} (mean return of the "
        "deterministic evaluation episodes on the target gate (3, 0.5)); "
        f"seeds {bench.seeds}; wall {bench.wall_seconds / 60:.1f} min. The reference's protocol"
        ' and how this one differs: docs/teachers.md, "The point mass (currot\'s benchmark)".',
        "",
        "| method | target reached | timesteps to it (median) | final return | best return |",
        "| --- | --- | --- | --- | --- |",
    ]
    for s in bench.summaries:
        lines.append(
            f"| {s.method} | {s.reached} of {s.seeds} | {_num(s.timesteps_median, '{:,.0f}')} "
            f"| {_num(s.final_return_mean)} | {_num(s.best_return_mean)} |"
        )
    lines += ["", "Evaluation return on the target over training (per seed):", ""]
    for r in bench.results:
        pts = ", ".join(f"{int(t):,}: {v:.1f}" for t, v in r.curve)
        lines.append(f"- {r.method}, seed {r.seed} ({r.status}): {pts or 'no curve stored'}")
    if bench.full_hours_estimate is not None:
        per = ", ".join(f"{m} {t:,}" for m, t in bench.full_timesteps.items())
        lines += [
            "",
            f"The full protocol trains, per seed, {per} timesteps; at this run's "
            f"{_num(_sps(bench), '{:.0f}')} steps/s per attempt (training and evaluation, one"
            f" core) {len(bench.full_timesteps)} methods x 3 seeds take about "
            f"{bench.full_hours_estimate:.0f} hours with {bench.workers} worker(s) (the seeds"
            " run side by side, one attempt per worker). Not run yet.",
        ]
    return "\n".join(lines) + "\n"


def _sps(bench: PointMassBenchmark) -> float | None:
    rates = [r.steps_per_second for r in bench.results if r.steps_per_second]
    return statistics.fmean(rates) if rates else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--methods", default="", help="comma-separated (default: [study] methods)")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "point_mass-bench")
    ap.add_argument("--smoke", action="store_true", help="tiny budgets: the script works")
    ap.add_argument("--workers", type=int, default=2, help="attempts at once (acg study --workers)")
    ap.add_argument("--results", type=Path, default=RESULTS)
    args = ap.parse_args(argv)

    config_path = snapshot(args.out, args.smoke)
    config = tomllib.loads(config_path.read_text())
    if args.methods:
        methods = args.methods.split(",")
    elif args.smoke:
        methods = list(SMOKE_METHODS)
    else:
        methods = list(config.get("study", {}).get("methods", ["scratch"]))
    study_dir = args.out / "study"
    cmd = ["acg", "study", str(config_path), "--seeds", str(args.seeds), "--methods",
           ",".join(methods), "--out", str(study_dir), "--resume", "--plain",
           "--workers", str(args.workers)]  # fmt: skip
    start = dt.datetime.now(dt.UTC)
    rc = subprocess.run(cmd, check=False).returncode
    if rc not in (0,):
        print(f"acg study exited {rc}", file=sys.stderr)
        return rc

    results = collect(study_dir, methods, config["space"]["target"])
    full = full_timesteps(tomllib.loads(EXAMPLE.read_text()))
    bench = PointMassBenchmark(
        smoke=args.smoke,
        config=str(
            config_path.relative_to(ROOT) if config_path.is_relative_to(ROOT) else config_path
        ),
        threshold=float(config["run"]["threshold"]),
        seeds=sorted({r.seed for r in results}),
        methods=methods,
        date=start.strftime("%Y-%m-%d %H:%M UTC"),
        machine=f"{platform.machine()}, {os.cpu_count()} cores",
        command="python benchmarks/point_mass.py " + " ".join(argv or sys.argv[1:]),
        wall_seconds=float(
            json.loads((study_dir / "study.json").read_text())["totals"]["wall_seconds"]
        ),
        results=results,
        summaries=summarise(results, methods),
        full_timesteps=full,
        workers=args.workers,
    )
    sps = _sps(bench)
    if sps:
        bench.full_hours_estimate = 3 * sum(full.values()) / sps / 3600 / args.workers
    args.results.mkdir(parents=True, exist_ok=True)
    (args.results / "point_mass.json").write_text(json.dumps(bench.to_json(), indent=1) + "\n")
    (args.results / "point_mass.md").write_text(markdown(bench))
    print(f"wrote {args.results / 'point_mass.md'} and .json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
