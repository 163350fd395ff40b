"""Update-to-data benchmark: does ``batched-ddpg`` with one gradient step every second
environment step (``train_freq = 2``, ``gradient_steps = 1``: "½") need more timesteps to
transfer than with one every step ("1"), and how much faster does it run?

One command (about 20 minutes on one shared core)::

    python benchmarks/bench_utd.py [--seeds 5] [--budget 16000] [--out docs/results/bench_utd.md]

``examples/hard-batched.toml``'s family and learner (``examples/hard.toml``'s family, threshold
9100, evaluation every 1000 timesteps with 5 episodes; batched-ddpg with the ``ddpg``
learner's defaults), the transfer benchmark's two transfers of its group (a)
(``benchmarks/bench_transfer.py``): one-step 1.1-1.1 -> 1.5-1.5 and direct 0.3-0.3 -> 1.5-1.5.

**Priors** (common random numbers: both ratios of a seed start from the same file), trained
once per seed at the default ratio and cached under ``--priors``, as the transfer benchmark
makes them: 0.3-0.3 from scratch (budget 15,000, the study's ``initial_budget``), then 1.1-1.1
by one transfer from it (budget 20,000). Each stage is one batch of the seeds.

**Runs.** Per ratio, one batch (one program) of every seed's two transfers, budget
``--budget``; the attempt seed depends on (seed, source, target) only. Recorded per run: the
timesteps to the threshold (or none), the curve; per batch: wall and CPU seconds and the
members' timesteps per second of each. Written: ``--out`` (markdown) and the same name with
``.json`` (every run).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "examples" / "hard-batched.toml"
B = 8000
PRIOR_BUDGET, PATH_BUDGET = 15_000, 20_000
TRANSFERS = {"one-step": ("1.1-1.1", "1.5-1.5"), "direct": ("0.3-0.3", "1.5-1.5")}
#: ratio label -> (train_freq, gradient_steps)
RATIOS = {"1": (1, 1), "½": (2, 1)}


#: (task, seed, policy path, prior, prior task, budget)
Attempt = tuple[str, int, Path, "str | None", "str | None", int]


@dataclass(frozen=True)
class Run:
    """One transfer attempt of the benchmark."""

    ratio: str
    transfer: str
    seed: int
    attempt_seed: int
    solved: bool
    timesteps: int
    curve: list[list[float]]


@dataclass(frozen=True)
class BatchTime:
    """One batch's cost: its members' timesteps over its wall and CPU seconds."""

    ratio: str
    members: int
    timesteps: int
    wall_seconds: float
    cpu_seconds: float

    @property
    def per_wall_second(self) -> float:
        return self.timesteps / self.wall_seconds

    @property
    def per_cpu_second(self) -> float:
        return self.timesteps / self.cpu_seconds


class Bench:
    """The config's components and the learner for a ratio."""

    def __init__(self, priors: Path, threshold: float | None = None) -> None:
        from acg_core.config.components import build_components
        from acg_core.config.resolve import load_config

        self.components = build_components(load_config(str(CONFIG)))
        self.options = dict(self.components.config.learner.options)
        self.priors = priors
        self.threshold = self.components.config.threshold if threshold is None else threshold

    def task(self, label: str) -> Any:
        from acg_core.task import Task

        names = [d.name for d in self.components.space.dimensions]
        return Task.of({n: float(v) for n, v in zip(names, label.split("-"), strict=True)})

    def learner(self, ratio: str) -> Any:
        from acg_batched import BatchedDDPGLearner

        freq, steps = RATIOS[ratio]
        return BatchedDDPGLearner(**self.options, train_freq=freq, gradient_steps=steps)

    def batch(self, ratio: str, attempts: list[Attempt]) -> tuple[list[Any], BatchTime]:
        """``attempts`` as one batch of the ``ratio``'s learner."""
        from acg_core.interfaces import AttemptSpec, NullContext

        specs = [
            AttemptSpec(
                task=self.task(task),
                budget=budget,
                seed=seed,
                threshold=self.threshold,
                policy_path=str(path),
                prior_policy=prior,
                prior_task=None if prior_task is None else self.task(prior_task),
            )
            for task, seed, path, prior, prior_task, budget in attempts
        ]
        envs = [self.components.env_factory(s.task) for s in specs]
        contexts = [NullContext() for _ in specs]
        wall, cpu = time.perf_counter(), time.process_time()
        outcomes = dict(self.learner(ratio).learn_batch(specs, envs, contexts))
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        ordered = [outcomes[i] for i in range(len(specs))]
        steps = sum(
            min(o.timesteps, s.budget) if o.solved else s.budget
            for o, s in zip(ordered, specs, strict=True)
        )
        return ordered, BatchTime(ratio, len(specs), steps, round(wall, 1), round(cpu, 1))


def priors(
    bench: Bench, seeds: list[int], budgets: tuple[int, int] = (PRIOR_BUDGET, PATH_BUDGET)
) -> dict[tuple[int, str], str | None]:
    """Each seed's 0.3-0.3 and 1.1-1.1 policy (``None``: not solved), cached."""
    from acg_core.seeding import derive_seed

    cache = bench.priors / "priors.json"
    known: dict[str, str | None] = json.loads(cache.read_text()) if cache.exists() else {}
    out: dict[tuple[int, str], str | None] = {}
    stages = (("0.3-0.3", budgets[0], None), ("1.1-1.1", budgets[1], "0.3-0.3"))
    for task, budget, source in stages:
        todo = [s for s in seeds if f"{s}:{task}" not in known]
        todo = [s for s in todo if source is None or known.get(f"{s}:{source}")]
        if todo:
            attempts = [
                (
                    task,
                    derive_seed(s, "bench_utd", "prior", task),
                    bench.priors / f"seed-{s}" / task,
                    None if source is None else known[f"{s}:{source}"],
                    source,
                    budget,
                )
                for s in todo
            ]
            outcomes, cost = bench.batch("1", attempts)
            for s, o in zip(todo, outcomes, strict=True):
                known[f"{s}:{task}"] = o.policy if o.solved else None
                print(f"prior seed {s} {task}: solved={o.solved} at {o.timesteps}", flush=True)
            print(f"  ({cost.members} members, {cost.wall_seconds} s)", flush=True)
            cache.parent.mkdir(parents=True, exist_ok=True)
            cache.write_text(json.dumps(known))
        for s in seeds:
            out[(s, task)] = known.get(f"{s}:{task}")
    return out


def measure(
    bench: Bench, seeds: list[int], budget: int, prior_budgets: tuple[int, int]
) -> tuple[list[Run], list[BatchTime]]:
    from acg_core.seeding import derive_seed

    policies = priors(bench, seeds, prior_budgets)
    runs: list[Run] = []
    costs: list[BatchTime] = []
    for ratio in RATIOS:
        keys: list[tuple[str, int, int]] = []
        attempts: list[Attempt] = []
        for name, (source, target) in TRANSFERS.items():
            for s in seeds:
                prior = policies[(s, source)]
                if prior is None:
                    print(f"seed {s} {name}: prior {source} unsolved, skipped", flush=True)
                    continue
                seed_ = derive_seed(s, "bench_utd", "run", source, target)
                path = bench.priors / "runs" / f"ratio-{RATIOS[ratio][0]}" / f"seed-{s}" / name
                keys.append((name, s, seed_))
                attempts.append((target, seed_, path, prior, source, budget))
        if not attempts:
            continue
        outcomes, cost = bench.batch(ratio, attempts)
        costs.append(cost)
        for (name, s, seed_), o in zip(keys, outcomes, strict=True):
            curve = [[int(t), round(float(r), 1)] for t, r in o.curve]
            runs.append(Run(ratio, name, s, seed_, o.solved, int(o.timesteps), curve))
            print(f"ratio {ratio} {name} seed {s}: solved={o.solved} at {o.timesteps}", flush=True)
        print(f"ratio {ratio}: {cost}", flush=True)
    return runs, costs


def _k(n: float) -> str:
    return f"{n / 1000:.0f}k" if n % 1000 == 0 else f"{n / 1000:.1f}k"


def table(runs: list[Run], costs: list[BatchTime], budget: int, seeds: list[int]) -> str:
    lines = [
        "# Update-to-data in `batched-ddpg` (`benchmarks/bench_utd.py`)",
        "",
        f"Written by `python benchmarks/bench_utd.py --seeds {len(seeds)} --budget {budget}`. "
        "Machine: 2 cores, no GPU, **shared with another long measurement while it ran** "
        "(run under `nice`): the steps/s are this run's, comparable with each other only.",
        "",
        "`examples/hard-batched.toml` (hard.toml's family, batched-ddpg, threshold 9100, "
        "evaluation every 1,000 timesteps with 5 episodes); the transfer benchmark's one-step "
        "(1.1-1.1 -> 1.5-1.5) and direct (0.3-0.3 -> 1.5-1.5) transfers; the same priors and "
        "attempt seeds for both ratios. Ratio 1: `train_freq = 1, gradient_steps = 1` (the "
        "default); ½: `train_freq = 2, gradient_steps = 1`. Timesteps to the threshold per seed "
        f"in seed order (✗: not within the budget {_k(budget)}); B = 8k.",
        "",
        "| ratio | transfer | solved | ≤ B | median | mean (solved) | per seed |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for ratio in RATIOS:
        for name in TRANSFERS:
            rows = [r for r in runs if r.ratio == ratio and r.transfer == name]
            solved = [r.timesteps for r in rows if r.solved]
            censored = [r.timesteps if r.solved else budget for r in rows]
            median = _k(statistics.median(censored)) if rows else "-"
            mean = _k(round(statistics.mean(solved), -2)) if solved else "-"
            seeds_ = ", ".join(_k(r.timesteps) if r.solved else "✗" for r in rows)
            within = sum(1 for t in solved if t <= B)
            lines.append(
                f"| {ratio} | {name} | {len(solved)}/{len(rows)} | {within}/{len(rows)} | "
                f"{median} | {mean} | {seeds_} |"
            )
    lines += [
        "",
        "One batch (one compiled program) per ratio holds every run of that ratio. Steps/s: "
        "the members' training timesteps (to the solve, or the budget) over the batch's wall "
        "and CPU seconds (evaluations included).",
        "",
        "| ratio | members | timesteps | wall s | CPU s | steps/s (wall) | steps/CPU s |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for c in costs:
        lines.append(
            f"| {c.ratio} | {c.members} | {c.timesteps:,} | {c.wall_seconds:,.0f} | "
            f"{c.cpu_seconds:,.0f} | {c.per_wall_second:,.0f} | {c.per_cpu_second:,.0f} |"
        )
    return "\n".join(lines) + "\n"


def parse(argv: Iterable[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--budget", type=int, default=2 * B, help="per run (default 2 B = 16,000)")
    p.add_argument("--priors", default="/tmp/bench_utd_priors")
    p.add_argument("--out", default=str(ROOT / "docs" / "results" / "bench_utd.md"))
    p.add_argument(
        "--prior-budgets",
        type=int,
        nargs=2,
        default=[PRIOR_BUDGET, PATH_BUDGET],
        help="the 0.3-0.3 and 1.1-1.1 priors' budgets (default 15000 20000)",
    )
    p.add_argument("--threshold", type=float, help="override the config's (a smoke run)")
    return p.parse_args(None if argv is None else list(argv))


def main(argv: Iterable[str] | None = None) -> int:
    args = parse(argv)
    from acg_batched.learner import limit_threads

    limit_threads(1)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    seeds = list(range(args.seeds))
    bench = Bench(Path(args.priors), args.threshold)
    runs, costs = measure(bench, seeds, args.budget, tuple(args.prior_budgets))
    out = Path(args.out)
    out.write_text(table(runs, costs, args.budget, seeds))
    record = {"runs": [asdict(r) for r in runs], "batches": [asdict(c) for c in costs]}
    out.with_suffix(".json").write_text(json.dumps(record, indent=1, ensure_ascii=False))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
