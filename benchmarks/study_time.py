"""What a user waits for: a whole ``acg study`` timed, the batched learner against SB3's
(issue 25, item 4).

::

    python benchmarks/study_time.py                      # both configs, 3 seeds, 2 workers
    python benchmarks/study_time.py --table-only         # the table from finished runs

For each config in ``--configs`` (default: ``examples/hard-sac.toml``, then
``examples/hard-batched-sac.toml``: the same family, budgets, threshold and SAC settings, one
attempt at a time against an iteration's attempts as one JAX program), one after the other on
the same machine, it runs the user's command ``acg study CONFIG --seeds K --workers W --plain``
into ``--out/<config stem>/`` and records its wall time and CPU time (``getrusage`` of the
child processes: the study and every worker it started), then each seed's wall time and each
method's solved count as the study's ``study.json`` records them. The results go to
``--json`` (default ``docs/results/study_time.json``) and a Markdown table to ``--md``
(default ``docs/results/study_time.md``), ratios against the first config (the baseline, run
in the same invocation).

A config whose study directory already has a complete ``study.json`` is not run again (its
recorded times are kept), so an interrupted benchmark is continued by starting it again; a
partial study is removed and run afresh, because a resumed study's time is not the whole.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from acg_core.results.environment import capture

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CONFIGS = ("examples/hard-sac.toml", "examples/hard-batched-sac.toml")


@dataclass(frozen=True)
class Timing:
    """One config's study: the command's times and what the study found."""

    config: str
    seeds: int
    workers: int
    wall_seconds: float
    cpu_seconds: float
    seed_wall_seconds: dict[str, float]
    solved: dict[str, str]  # method -> "k/n"
    exit_code: int


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _complete(study_dir: Path) -> dict[str, object] | None:
    path = study_dir / "study.json"
    if not path.is_file():
        return None
    data = json.loads(path.read_text())
    return data if data.get("status") == "complete" else None


def _solved(study: dict[str, object]) -> tuple[dict[str, float], dict[str, str]]:
    walls: dict[str, float] = {}
    counts: dict[str, list[int]] = {}
    for run in study["runs"]:  # type: ignore[attr-defined]
        walls[str(run["seed"])] = float(run["wall_seconds"])
        for method, result in run["methods"].items():
            tally = counts.setdefault(method, [0, 0])
            tally[0] += bool(result.get("target_solved"))
            tally[1] += 1
    return walls, {m: f"{k}/{n}" for m, (k, n) in counts.items()}


def run_study(config: str, out: Path, seeds: int, workers: int) -> Timing:
    study_dir = out / Path(config).stem
    if study_dir.exists():
        shutil.rmtree(study_dir)
    args = [sys.executable, "-m", "acg_core.cli", "study", config, "--seeds", str(seeds)]
    args += ["--workers", str(workers), "--out", str(study_dir), "--plain"]
    cpu0, t0 = _child_cpu(), time.perf_counter()
    with open(out / f"{study_dir.name}.log", "w") as log:
        code = subprocess.run(args, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT).returncode
    wall, cpu = time.perf_counter() - t0, _child_cpu() - cpu0
    study = _complete(study_dir) or {"runs": []}
    walls, solved = _solved(study)
    return Timing(config, seeds, workers, wall, cpu, walls, solved, code)


def write_table(timings: list[Timing], md: Path) -> None:
    base = timings[0]
    lines = [
        "# A whole study timed (`benchmarks/study_time.py`)",
        "",
        f"Written by `python benchmarks/study_time.py --seeds {base.seeds} --workers "
        f"{base.workers}`: each config's `acg study` run one after the other on the same "
        f"machine ({capture().cpu or platform.machine()}, {os.cpu_count()} cores, "
        "no GPU); CPU time is the study's and its workers'. Ratios against the first row, "
        "measured in the same run.",
        "",
        "| config | wall | ÷ first | CPU | ÷ first | wall per seed | reached the target |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for t in timings:
        seeds = ", ".join(f"{s}: {w / 60:.1f} min" for s, w in t.seed_wall_seconds.items())
        solved = ", ".join(f"{m} {k}" for m, k in t.solved.items())
        lines.append(
            f"| `{t.config}` | {t.wall_seconds / 60:.1f} min | "
            f"{t.wall_seconds / base.wall_seconds:.2f} | {t.cpu_seconds / 60:.1f} min | "
            f"{t.cpu_seconds / base.cpu_seconds:.2f} | {seeds} | {solved} |"
        )
    md.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--configs", default=",".join(DEFAULT_CONFIGS))
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", type=Path, default=ROOT / "runs" / "study-time")
    p.add_argument("--json", type=Path, default=ROOT / "docs/results/study_time.json")
    p.add_argument("--md", type=Path, default=ROOT / "docs/results/study_time.md")
    p.add_argument("--table-only", action="store_true")
    a = p.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    known = {t["config"]: t for t in json.loads(a.json.read_text())} if a.json.is_file() else {}
    timings: list[Timing] = []
    for config in a.configs.split(","):
        done = _complete(a.out / Path(config).stem)
        if config in known and (done or a.table_only):
            timings.append(Timing(**known[config]))
            continue
        if a.table_only:
            continue
        timings.append(run_study(config, a.out, a.seeds, a.workers))
        a.json.write_text(json.dumps([asdict(t) for t in timings], indent=1) + "\n")
    if timings:
        write_table(timings, a.md)
    return 0 if all(t.exit_code == 0 for t in timings) else 1


if __name__ == "__main__":
    raise SystemExit(main())
