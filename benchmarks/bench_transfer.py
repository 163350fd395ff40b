"""Transfer benchmark: which learner options make one-step transfer cheap and reliable?

One command measures transfer attempts on ``examples/hard.toml``'s family (gymnasium preset,
MuJoCo, DDPG defaults as written there, threshold 9100, evaluation every 1000 timesteps with 5
episodes) for several learner variants, 5 seeds each::

    python benchmarks/bench_transfer.py [--out docs/results/bench_transfer.jsonl]
                                        [--cells a b c | CELL-ID ...] [--seeds 5]
                                        [--budget 32000] [--deadline 05:40]
    python benchmarks/bench_transfer.py --table      # -> bench_transfer.md and .json

**Runs.** One run is one transfer attempt (the learner's ``learn`` with an ``AttemptSpec``, as
the engine makes it) from a source task's policy to a target task, with budget ``--budget``
(4 B = 32,000 by default; B = 8,000 is the study's; the table censors every run at the
smallest budget any run had). It records the prior's return at t = 0 on
the target (``evaluate_prior``), the timesteps to the threshold (or null), whether that is
within B, the lowest evaluation return in the first 2,000 timesteps, the whole curve and the
wall time. One JSON line per finished run is appended to ``--out``; a restart skips the runs
already there, so the benchmark is resumable and partial results are usable.

**Priors** (common random numbers: every variant of a seed starts from the same file). Per
algorithm and seed, trained once and cached under ``--priors`` (``/tmp/bench_transfer_priors``):
0.3-0.3 from scratch (budget 15k for DDPG, the study's ``initial_budget``; 30k for TD3 and SAC,
which learn it more slowly: docs/results/bench_learner.md), then 1.1-1.1 and 0.7-0.7 as the
study would get them, by one default transfer from that 0.3-0.3 policy (budget 20k, the
study's scratch budget). A prior that does not reach the threshold is recorded and its runs
are skipped. The attempt seed of a run depends on (seed, source, target) only, not on the
variant.

**Cells** (run in this priority order, all seeds of a cell before the next): (a) one-step
1.1-1.1 -> 1.5-1.5 and direct 0.3-0.3 -> 1.5-1.5 with each of default, burn-in 2k, lr factor
0.3, warm-up 2k, TD3, SAC; (b) one-step 0.7-0.7 -> 1.1-1.1 and 0.3-0.3 -> 0.7-0.7 with default
and the best non-default variant of (a) (most one-step runs solved within B, then lowest
median timesteps); (c) burn-in 1k, warm-up 1k, warm-up 5k, carried replay buffer, 10
evaluation episodes, on the two transfers of (a).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import shutil
import statistics
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "examples" / "hard.toml"
B = 8000
FIRST = 2000  # "early" window for the lowest evaluation return
PRIOR_BUDGET = {"ddpg": 15_000, "td3": 30_000, "sac": 30_000}
PATH_BUDGET = 20_000
ONE_STEP, DIRECT = ("1.1-1.1", "1.5-1.5"), ("0.3-0.3", "1.5-1.5")
PATH_B = (("0.7-0.7", "1.1-1.1"), ("0.3-0.3", "0.7-0.7"))

#: variant -> (algorithm, learner options over hard.toml's)
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "default": ("ddpg", {}),
    "burn-in 2k": ("ddpg", {"transfer_critic_burn_in": 2000}),
    "lr x0.3": ("ddpg", {"transfer_lr_factor": 0.3}),
    "warm-up 2k": ("ddpg", {"transfer_learning_starts": 2000}),
    "td3": ("td3", {}),
    "sac": ("sac", {}),
    "burn-in 1k": ("ddpg", {"transfer_critic_burn_in": 1000}),
    "warm-up 1k": ("ddpg", {"transfer_learning_starts": 1000}),
    "warm-up 5k": ("ddpg", {"transfer_learning_starts": 5000}),
    "carry buffer": ("ddpg", {"carry_replay_buffer": True}),
    "eval 10 episodes": ("ddpg", {"eval_episodes": 10}),
}
A_VARIANTS = ["default", "burn-in 2k", "lr x0.3", "warm-up 2k", "td3", "sac"]
C_VARIANTS = ["burn-in 1k", "warm-up 1k", "warm-up 5k", "carry buffer", "eval 10 episodes"]


@dataclass(frozen=True)
class Cell:
    group: str
    source: str
    target: str
    variant: str

    @property
    def id(self) -> str:
        return f"{self.group}:{self.variant}:{self.source}>{self.target}"

    @property
    def algorithm(self) -> str:
        return VARIANTS[self.variant][0]


def cells(best: str | None) -> list[Cell]:
    """Every cell in priority order; group (b) needs the best variant of (a)."""
    out = [Cell("a", s, t, v) for v in A_VARIANTS for s, t in (ONE_STEP, DIRECT)]
    for s, t in PATH_B:
        out += [Cell("b", s, t, v) for v in ["default", *([best] if best else [])]]
    out += [Cell("c", s, t, v) for v in C_VARIANTS for s, t in (ONE_STEP, DIRECT)]
    return out


# -- the benchmark's components -------------------------------------------------------------
@dataclass
class Bench:
    components: Any
    base_options: dict[str, Any]
    priors: Path
    budget: int
    done: set[tuple[str, str, str, int]] = field(default_factory=set)

    def task(self, label: str) -> Any:
        from acg_core.task import Task

        names = [d.name for d in self.components.space.dimensions]
        return Task.of({n: float(v) for n, v in zip(names, label.split("-"), strict=True)})

    def learner(self, variant: str) -> Any:
        from acg_sb3 import DDPGLearner, SACLearner, TD3Learner

        algorithm, extra = VARIANTS[variant]
        options = dict(self.base_options)
        if algorithm != "ddpg":  # their own defaults otherwise (SAC explores without noise)
            options.pop("noise_std", None)
        cls = {"ddpg": DDPGLearner, "td3": TD3Learner, "sac": SACLearner}[algorithm]
        return cls(**{**options, **extra})

    def attempt(
        self,
        learner: Any,
        task: str,
        budget: int,
        seed: int,
        path: Path,
        prior: str | None,
        prior_task: str | None,
    ) -> tuple[Any, float]:
        from acg_core.interfaces import AttemptSpec, NullContext

        spec = AttemptSpec(
            task=self.task(task),
            budget=budget,
            seed=seed,
            threshold=self.components.config.threshold,
            policy_path=str(path),
            prior_policy=prior,
            prior_task=None if prior_task is None else self.task(prior_task),
        )
        start = time.perf_counter()
        outcome = learner.learn(spec, self.components.env_factory(spec.task), NullContext())
        return outcome, time.perf_counter() - start


def load_bench(priors: Path, budget: int) -> Bench:
    from acg_core.config.components import build_components
    from acg_core.config.resolve import load_config

    components = build_components(load_config(str(CONFIG)))
    return Bench(components, dict(components.config.learner.options), priors, budget)


# -- priors ---------------------------------------------------------------------------------
def prior(bench: Bench, algorithm: str, seed: int, task: str) -> dict[str, Any]:
    """The cached prior of (algorithm, seed, task): ``{"policy", "solved", "timesteps", ...}``."""
    from acg_core.seeding import derive_seed

    folder = bench.priors / algorithm / f"seed-{seed}"
    meta_path = folder / f"{task}.json"
    if meta_path.exists():
        return json.loads(meta_path.read_text())
    folder.mkdir(parents=True, exist_ok=True)
    # carry_replay_buffer = true only saves the buffer beside the policy (for the
    # "carry buffer" variant); training is unchanged: the 0.3-0.3 source below is a copy
    # without a buffer, so the path transfer starts from an empty buffer as by default.
    learner = bench.learner({"ddpg": "default"}.get(algorithm, algorithm))
    learner = type(learner)(**{**learner.given, "carry_replay_buffer": True})
    if task == "0.3-0.3":
        source, budget, source_task = None, PRIOR_BUDGET[algorithm], None
    else:
        base = prior(bench, algorithm, seed, "0.3-0.3")
        if not base["solved"]:
            return _write(
                meta_path,
                {
                    "task": task,
                    "solved": False,
                    "policy": None,
                    "reason": "its 0.3-0.3 prior is unsolved",
                },
            )
        source = str(folder / "0.3-0.3.source.zip")
        shutil.copyfile(base["policy"], source)
        budget, source_task = PATH_BUDGET, "0.3-0.3"
    seed_ = derive_seed(seed, "bench_transfer", "prior", algorithm, task)
    out, wall = bench.attempt(learner, task, budget, seed_, folder / task, source, source_task)
    meta = {
        "task": task,
        "algorithm": algorithm,
        "seed": seed,
        "attempt_seed": seed_,
        "source": source_task,
        "budget": budget,
        "solved": out.solved,
        "timesteps": out.timesteps,
        "policy": out.policy,
        "wall_seconds": round(wall, 1),
    }
    print(
        f"prior {algorithm} seed {seed} {task}: solved={out.solved} at {out.timesteps} "
        f"({wall:.0f} s)",
        flush=True,
    )
    return _write(meta_path, meta)


def _write(path: Path, meta: dict[str, Any]) -> dict[str, Any]:
    path.write_text(json.dumps(meta))
    return meta


# -- runs -----------------------------------------------------------------------------------
def run(bench: Bench, cell: Cell, seed: int) -> dict[str, Any]:
    """One transfer attempt of ``cell`` for ``seed``, as a JSON-ready record."""
    from acg_core.seeding import derive_seed

    base = {
        "cell": cell.id,
        "group": cell.group,
        "source": cell.source,
        "target": cell.target,
        "variant": cell.variant,
        "algorithm": cell.algorithm,
        "options": VARIANTS[cell.variant][1],
        "seed": seed,
        "budget": bench.budget,
        "B": B,
    }
    source = prior(bench, cell.algorithm, seed, cell.source)
    if not source["solved"]:
        return {
            **base,
            "skipped": f"prior {cell.source} not solved",
            "prior_timesteps": source.get("timesteps"),
        }
    attempt_seed = derive_seed(seed, "bench_transfer", "run", cell.source, cell.target)
    path = bench.priors / "runs" / cell.algorithm / f"seed-{seed}" / cell.variant.replace(" ", "_")
    outcome, wall = bench.attempt(
        bench.learner(cell.variant),
        cell.target,
        bench.budget,
        attempt_seed,
        path,
        source["policy"],
        cell.source,
    )
    curve = [[int(t), round(float(r), 2)] for t, r in outcome.curve]
    early = [r for t, r in curve if 0 < t <= FIRST]
    return {
        **base,
        "attempt_seed": attempt_seed,
        "prior_timesteps": source["timesteps"],
        "prior_return": curve[0][1] if curve and curve[0][0] == 0 else None,
        "timesteps": outcome.timesteps if outcome.solved else None,
        "solved": outcome.solved,
        "solved_within_B": outcome.solved and outcome.timesteps <= B,
        "min_return_first_2k": min(early) if early else None,
        "curve": curve,
        "eval_timesteps": outcome.eval_timesteps,
        "wall_seconds": round(wall, 1),
    }


def read_runs(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def best_variant(runs: list[dict[str, Any]]) -> str | None:
    """The non-default DDPG/TD3/SAC variant of (a) with most one-step runs solved within B,
    then the lowest median one-step timesteps (None until (a) has one-step runs)."""
    scores = []
    for variant in A_VARIANTS[1:]:
        rows = [
            r
            for r in runs
            if r["variant"] == variant
            and r["group"] == "a"
            and (r["source"], r["target"]) == ONE_STEP
            and "skipped" not in r
        ]
        if rows:
            scores.append((-sum(r["solved_within_B"] for r in rows), _median_steps(rows), variant))
    return min(scores)[2] if scores else None


def _median_steps(rows: list[dict[str, Any]]) -> float:
    return statistics.median(r["timesteps"] if r["solved"] else float("inf") for r in rows)


def _past(deadline: str | None) -> bool:
    if not deadline:
        return False
    hour, minute = (int(x) for x in deadline.split(":"))
    now = dt.datetime.now(dt.UTC)
    return (now.hour, now.minute) >= (hour, minute)


def selected(all_cells: list[Cell], wanted: list[str] | None) -> list[Cell]:
    if not wanted:
        return all_cells
    return [c for c in all_cells if c.group in wanted or c.id in wanted]


def benchmark(args: argparse.Namespace) -> int:
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    bench = load_bench(Path(args.priors), args.budget)
    runs = read_runs(out)
    done = {(r["cell"], r["seed"]) for r in runs}
    groups = ["a", "b", "c"]
    for group in groups:
        best = best_variant(read_runs(out)) if group != "a" else None
        for cell in selected([c for c in cells(best) if c.group == group], args.cells):
            for seed in range(args.seeds):
                if (cell.id, seed) in done:
                    continue
                if _past(args.deadline):
                    print(f"deadline {args.deadline} UTC reached: stopping", flush=True)
                    return 0
                record = run(bench, cell, seed)
                with out.open("a") as f:
                    f.write(json.dumps(record) + "\n")
                done.add((cell.id, seed))
                print(
                    f"{cell.id} seed {seed}: timesteps={record.get('timesteps')} "
                    f"prior_return={record.get('prior_return')} "
                    f"wall={record.get('wall_seconds')} s",
                    flush=True,
                )
    return 0


# -- the table ------------------------------------------------------------------------------
def _k(n: float) -> str:
    return f"{n / 1000:g}k" if n else "0"


def summarise(rows: list[dict[str, Any]], budget: int) -> dict[str, Any]:
    """Figures of one cell from its runs."""
    ran = [r for r in rows if "skipped" not in r]
    steps = sorted(r["timesteps"] for r in ran if r["solved"])
    unsolved = len(ran) - len(steps)
    median = _median_steps(ran) if ran else None
    early = [r["min_return_first_2k"] for r in ran if r["min_return_first_2k"] is not None]
    prior = [r["prior_return"] for r in ran if r["prior_return"] is not None]
    return {
        "runs": len(ran),
        "skipped": len(rows) - len(ran),
        "median_timesteps": None if median is None or median == float("inf") else median,
        "median_unsolved": median == float("inf"),
        "min_timesteps": steps[0] if steps else None,
        "max_timesteps": None if unsolved or not steps else steps[-1],
        "unsolved_within_budget": unsolved,
        "solved_within_B": sum(r["solved_within_B"] for r in ran),
        "median_min_return_first_2k": statistics.median(early) if early else None,
        "median_prior_return": statistics.median(prior) if prior else None,
        "median_wall_seconds": statistics.median(r["wall_seconds"] for r in ran) if ran else None,
        "timesteps": [r["timesteps"] for r in sorted(ran, key=lambda r: r["seed"])],
        "budget": budget,
    }


def _row(cell: str, s: dict[str, Any]) -> str:
    budget = f"> {_k(s['budget'])}"
    median = budget if s["median_unsolved"] else _k(s["median_timesteps"])
    low = _k(s["min_timesteps"]) if s["min_timesteps"] is not None else budget
    high = budget if s["unsolved_within_budget"] else _k(s["max_timesteps"])
    early = s["median_min_return_first_2k"]
    prior = s["median_prior_return"]
    per_seed = ", ".join(_k(t) if t is not None else "✗" for t in s["timesteps"])
    return (
        f"| {cell} | {median} | {low}–{high} | {s['solved_within_B']}/{s['runs']} | "
        f"{'–' if early is None else f'{early:,.0f}'} | "
        f"{'–' if prior is None else f'{prior:,.0f}'} | {per_seed} | "
        f"{s['median_wall_seconds']:.0f} |"
    )


def censored(runs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The runs with one common budget, the smallest any run had: a run solved later counts
    as unsolved. Training is deterministic for a seed, so a run of a larger budget is, up to
    the smaller budget, the run the smaller budget would have made."""
    cap = min((r["budget"] for r in runs), default=0)
    out = []
    for r in runs:
        late = "skipped" not in r and r["solved"] and r["timesteps"] > cap
        out.append({**r, "budget": cap, **({"solved": False, "timesteps": None} if late else {})})
    return out


def paired(runs: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per DDPG variant and transfer, seed by seed against the default on the same prior
    (common random numbers): seeds faster / equal / slower, and the median difference of
    timesteps (an unsolved run counts as the budget)."""

    def steps(r: dict[str, Any]) -> int:
        return r["timesteps"] if r["solved"] else r["budget"]

    ran = [r for r in runs if "skipped" not in r]
    default = {(r["source"], r["target"], r["seed"]): r for r in ran if r["variant"] == "default"}
    out: dict[str, dict[str, Any]] = {}
    for r in ran:
        base = default.get((r["source"], r["target"], r["seed"]))
        if r["variant"] == "default" or r["algorithm"] != "ddpg" or base is None:
            continue
        entry = out.setdefault(r["cell"], {"diffs": []})
        entry["diffs"].append(steps(r) - steps(base))
    for entry in out.values():
        d = entry["diffs"]
        entry.update(
            faster=sum(x < 0 for x in d),
            equal=sum(x == 0 for x in d),
            slower=sum(x > 0 for x in d),
            median_difference=statistics.median(d),
        )
    return out


def paired_lines(runs: list[dict[str, Any]]) -> list[str]:
    rows = paired(runs)
    if not rows:
        return []
    lines = [
        "",
        "Paired with the default (same seed, same prior, same attempt seed; DDPG "
        "variants only; an unsolved run counts as the budget):",
        "",
        "| cell | seeds faster / equal / slower | median difference (timesteps) |",
        "| --- | --- | --- |",
    ]
    for cell, e in rows.items():
        lines.append(
            f"| {cell} | {e['faster']} / {e['equal']} / {e['slower']} | "
            f"{e['median_difference']:+,.0f} |"
        )
    return lines


def table(args: argparse.Namespace) -> int:
    runs = censored(read_runs(Path(args.out)))
    order = [c.id for c in cells(best_variant(runs))]
    by_cell: dict[str, list[dict[str, Any]]] = {}
    for r in sorted(runs, key=lambda r: order.index(r["cell"]) if r["cell"] in order else 99):
        by_cell.setdefault(r["cell"], []).append(r)
    summary = {cell: summarise(rows, rows[0]["budget"]) for cell, rows in by_cell.items()}
    lines = [
        "# Transfer benchmark (`benchmarks/bench_transfer.py`)",
        "",
        "Written by `python benchmarks/bench_transfer.py --table` from `bench_transfer.jsonl` "
        f"(one line per run; {len(runs)} runs). Machine: {os.cpu_count()} cores, no GPU, one "
        "torch thread, shared with other work while it ran.",
        "",
        f"`examples/hard.toml`'s family, threshold 9100, B = {B:,}; runs of budget "
        f"{_k(max(r['budget'] for r in runs)) if runs else '?'}; timesteps are multiples of "
        '1,000 (evaluation every 1,000). "early low" = median over runs of the lowest evaluation '
        f'return in the first {FIRST:,} timesteps; "prior" = median return of the source policy '
        "on the target at t = 0. Per-seed timesteps in seed order (✗ = not solved within the "
        "run's budget).",
        "",
        "| cell (group:variant:source>target) | median | min–max | ≤ B | early low | prior at 0 "
        "| per seed | median wall s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [_row(cell, s) for cell, s in summary.items() if s["runs"]]
    lines += paired_lines(runs)
    skipped = {cell: s["skipped"] for cell, s in summary.items() if s["skipped"]}
    if skipped:
        lines += ["", f"Runs skipped because their prior was not solved: {skipped}"]
    md = Path(args.table_out or Path(args.out).with_suffix(".md"))
    md.write_text("\n".join(lines) + "\n")
    md.with_suffix(".json").write_text(
        json.dumps({"cells": summary, "paired": paired(runs)}, indent=1) + "\n"
    )
    print("\n".join(lines))
    return 0


def parse(argv: Iterable[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(ROOT / "docs" / "results" / "bench_transfer.jsonl"))
    p.add_argument("--cells", nargs="*", help="groups (a b c) or cell ids; default: all")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--budget", type=int, default=4 * B, help="per run (default 4 B = 32,000)")
    p.add_argument("--priors", default="/tmp/bench_transfer_priors")
    p.add_argument("--deadline", help="HH:MM UTC: start no run after it")
    p.add_argument("--table", action="store_true", help="write the markdown table and JSON")
    p.add_argument("--table-out", help="markdown path (default: --out with .md)")
    return p.parse_args(list(argv) if argv is not None else None)


def main(argv: Iterable[str] | None = None) -> int:
    args = parse(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    return table(args) if args.table else benchmark(args)


if __name__ == "__main__":
    sys.exit(main())
