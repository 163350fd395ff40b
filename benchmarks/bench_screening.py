"""What zero-shot screening costs on the real pendulum, and whether it is the attempts' own
t = 0 evaluation.

One command screens a stored π₀ on every other task of a run directory's space, as Algorithm
1's first iteration would (the attempt's spec: seed from (run seed, 1, task), the learner's
``eval_episodes``), once serially in this process and once through a ``ProcessExecutor`` with
``--workers`` workers, and prints the wall time of each, the evaluation timesteps, and the
training wall time of the direct baseline's attempts from the same π₀ (the iteration screening
precedes). When the directory holds the direct baseline, every screened return is compared
with the first (t = 0) evaluation of its attempt, which must be the same number::

    python benchmarks/bench_screening.py RUN_DIR [--config examples/hard.toml] [--workers 2]

``RUN_DIR`` is read only (its π₀ policy file is copied to a temporary directory).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

from acg_core.config.components import build_components
from acg_core.config.resolve import load_config
from acg_core.execution import ProcessExecutor, SerialExecutor
from acg_core.execution.screening import ScreeningJob
from acg_core.interfaces import AttemptSpec
from acg_core.results.screening import Screening, screening_key
from acg_core.seeding import derive_seed
from acg_core.storage.store import RunStore


def _jobs(config_path: str, run_dir: Path, tmp: Path) -> tuple[list[ScreeningJob], RunStore]:
    cfg = load_config(config_path)
    store = RunStore.read_only(run_dir)
    cfg = cfg.with_overrides(seed=int(store.config["run"]["seed"]))
    c = build_components(cfg)
    initial = c.space.initial
    a0 = next(a for a in store.attempts("initial") if a.task == initial)
    assert a0.policy, "π₀ has no policy file"
    source = Path(a0.policy) if Path(a0.policy).is_absolute() else run_dir / a0.policy
    prior = tmp / source.name
    shutil.copy(source, prior)
    jobs = []
    for task in c.space.tasks:
        if task == initial:
            continue
        seed = derive_seed(cfg.seed, 1, task.label)
        spec = AttemptSpec(
            task, cfg.budget, seed, cfg.threshold, str(tmp / task.label), str(prior), initial
        )
        key = screening_key(1, task, initial, seed)
        jobs.append(ScreeningJob("plan", 1, spec, c.learner, c.env_factory(task), key))
    return jobs, store


def _report(name: str, screened: list[Screening], wall: float) -> None:
    steps = sum(s.eval_timesteps for s in screened)
    errors = [s.error for s in screened if s.error]
    print(
        f"{name}: {len(screened)} tasks, {steps} eval timesteps, wall {wall:.1f} s "
        f"({steps / max(wall, 1e-9):.0f} steps/s)" + (f", errors: {errors}" if errors else "")
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--config", default="examples/hard.toml")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        jobs, store = _jobs(args.config, args.run_dir, Path(tmp))
        start = time.perf_counter()
        serial = SerialExecutor().evaluate(jobs, lambda e: None)
        _report("serial", serial, time.perf_counter() - start)
        with ProcessExecutor(args.workers) as ex:
            start = time.perf_counter()
            parallel = ex.evaluate(jobs, lambda e: None)
            _report(f"{args.workers} workers", parallel, time.perf_counter() - start)
    same = all(a.mean_return == b.mean_return for a, b in zip(serial, parallel, strict=True))
    print(f"serial and parallel returns identical: {same}")
    direct = {a.task: a for a in store.attempts("direct") if a.iteration == 1}
    if direct:
        train = sum(a.wall_seconds for a in direct.values())
        print(f"direct baseline's {len(direct)} attempts from π₀: {train:.1f} s of attempt wall")
        t0 = {t: a.curve[0][1] for t, a in direct.items() if a.curve and a.curve[0][0] == 0}
        diff = [
            (s.label, s.mean_return, t0[s.task])
            for s in serial
            if s.task in t0 and s.mean_return != t0[s.task]
        ]
        print(
            f"screened return == the attempt's t = 0 return on {len(t0) - len(diff)} of "
            f"{len(t0)} tasks" + (f"; differ: {diff}" if diff else "")
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
