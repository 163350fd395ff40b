"""Executor benchmark: the same 8-attempt iteration serially, with the process pool and on Ray.

One command::

    python benchmarks/bench_executors.py [--budget 3000] [--workers 2]
                                         [--out docs/results/bench_executors.md]

**The iteration.** ``examples/quick.toml``'s family (gymnasium preset, MuJoCo, DDPG as written
there). A prior is trained once on 0.3-0.3 from scratch (``--prior-budget`` timesteps); then
8 transfer attempts from it, on the 8 tasks of the 3 x 3 grid other than 0.3-0.3 (pole
lengths 0.3, 0.9, 1.5 m), each with budget ``--budget`` and an unreachable threshold, so that
every attempt trains for its whole budget and the executors do exactly the same work. The
attempts' seeds are fixed, so each executor produces the same 8 outcomes (checked).

**Executors**, in one process, one after another, on the same jobs: ``SerialExecutor``,
``ProcessExecutor(--workers)``, ``RayExecutor`` on a local Ray instance of ``--workers`` CPUs
(its start-up is timed apart and not counted in the iteration's wall time).

**Figures.** For each executor: the iteration's wall time, the speed-up over serial, and the
per-attempt overhead: ``(wall x workers - sum of the attempts' own wall times) / 8``, i.e. the
time a worker slot was busy with anything but training (start-up, pickling, policy transfer,
scheduling, waiting), as a percentage of the mean serial attempt. The machine's load is
recorded, since other processes on it slow every executor.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from acg_core.config.components import build_components
from acg_core.config.resolve import load_config
from acg_core.execution import AttemptJob, Executor, ProcessExecutor, SerialExecutor
from acg_core.interfaces import Attempt, AttemptSpec, NullContext
from acg_core.seeding import derive_seed
from acg_core.task import Task

ROOT = Path(__file__).resolve().parents[1]
LENGTHS = (0.3, 0.9, 1.5)


def _components(budget: int):
    cfg = load_config(ROOT / "examples" / "quick.toml")
    return build_components(cfg)


def _task(a: float, b: float) -> Task:
    return Task.of({"length1": a, "length2": b})


def _job(c, folder: Path, task: Task, prior: Attempt | None, budget: int, threshold: float):
    seed = derive_seed(0, 1 if prior else 0, task.label)
    key = f"bench-{task.label}"
    spec = AttemptSpec(
        task=task,
        budget=budget,
        seed=seed,
        threshold=threshold,
        policy_path=str(folder / key),
        prior_policy=prior.policy if prior else None,
        prior_task=prior.task if prior else None,
    )
    return AttemptJob("bench", 1, spec, c.learner, c.env_factory(task), key)


def _timed(executor: Executor, jobs: list[AttemptJob]) -> tuple[float, list[Attempt]]:
    t0 = time.perf_counter()
    attempts = executor.run(jobs, lambda event: None)
    return time.perf_counter() - t0, attempts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=3000)
    ap.add_argument("--prior-budget", type=int, default=3000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "docs" / "results" / "bench_executors.md"))
    args = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    c = _components(args.budget)
    work = Path(tempfile.mkdtemp(prefix="bench-executors-"))
    from acg_core.execution.api import run_job

    prior_job = _job(c, work, _task(0.3, 0.3), None, args.prior_budget, 1e9)
    prior = run_job(prior_job, NullContext())
    assert prior.error is None, prior.error
    tasks = [_task(a, b) for a in LENGTHS for b in LENGTHS if (a, b) != (0.3, 0.3)]
    rows = []
    outcomes = {}
    for name in ("serial", "process pool", "ray"):
        folder = work / name.replace(" ", "-")
        folder.mkdir()
        jobs = [_job(c, folder, t, prior, args.budget, 1e9) for t in tasks]
        startup = 0.0
        t0 = time.perf_counter()
        if name == "serial":
            executor: Executor = SerialExecutor()
        elif name == "process pool":
            executor = ProcessExecutor(args.workers)
        else:
            from acg_core.execution.ray.executor import RayExecutor

            executor = RayExecutor(num_cpus=args.workers)
        startup = time.perf_counter() - t0
        with executor:
            wall, attempts = _timed(executor, jobs)
        errors = [a.error for a in attempts if a.error]
        assert not errors, errors[0]
        outcomes[name] = [(a.label, a.timesteps, a.curve) for a in attempts]
        slots = 1 if name == "serial" else args.workers
        own = sum(a.wall_seconds for a in attempts)
        rows.append((name, slots, startup, wall, own, (wall * slots - own) / len(attempts)))
    same = outcomes["serial"] == outcomes["process pool"] == outcomes["ray"]
    _write(Path(args.out), args, rows, same, os.getloadavg())


def _write(out: Path, args, rows, same: bool, load) -> None:
    serial_wall, serial_attempt = rows[0][3], rows[0][4] / 8
    lines = [
        "# Executor benchmark",
        "",
        f"`python benchmarks/bench_executors.py --budget {args.budget} --workers {args.workers}`"
        f" ({time.strftime('%Y-%m-%d')}, {os.cpu_count()} CPUs, load average before the "
        f"report {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}).",
        "",
        f"8 DDPG transfer attempts of {args.budget} timesteps each from one 0.3-0.3 prior "
        f"(examples/quick.toml's family); mean serial attempt {serial_attempt:.1f} s. "
        f"Same 8 outcomes (timesteps and curves) from every executor: {'yes' if same else 'NO'}.",
        "",
        "| executor | slots | start-up (s) | iteration wall (s) | speed-up over serial | "
        "overhead per attempt (s) | overhead / serial attempt |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, slots, startup, wall, _own, overhead in rows:
        lines.append(
            f"| {name} | {slots} | {startup:.1f} | {wall:.1f} | {serial_wall / wall:.2f}x | "
            f"{overhead:.2f} | {100 * overhead / serial_attempt:.1f} % |"
        )
    speed = {name: serial_wall / wall for name, _, _, wall, _, _ in rows}
    ray_overhead = 100 * rows[2][5] / serial_attempt
    lines += [
        "",
        f"Ray ÷ process pool, same run: {speed['ray'] / speed['process pool']:.2f}.",
        "",
        "| goal | measured | met |",
        "| --- | --- | --- |",
        f"| Ray ≥ 1.7x over serial | {speed['ray']:.2f}x | {_yes(speed['ray'] >= 1.7)} |",
        f"| process pool ≥ 1.8x | {speed['process pool']:.2f}x | "
        f"{_yes(speed['process pool'] >= 1.8)} |",
        f"| Ray overhead ≤ 2 % of an attempt | {ray_overhead:.1f} % | {_yes(ray_overhead <= 2)} |",
    ]
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def _yes(ok: bool) -> str:
    return "yes" if ok else "no"


if __name__ == "__main__":
    main()
