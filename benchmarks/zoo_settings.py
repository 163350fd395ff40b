"""RL Zoo's tuned settings, loaded by ``[learner] hyperparams = "zoo"``, against the zoo's own
thresholds (issue 22, item 8): for each of (CartPole-v1, ppo) and (Pendulum-v1, td3), one
``acg study`` of the scratch baseline only (``--methods scratch --scratch-tasks target``) on
the env at gymnasium's defaults, with the zoo's ``n_timesteps`` as the scratch budget,
``--seeds`` seeds (default 5).

::

    python benchmarks/zoo_settings.py                 # both settings, 5 seeds, resumable
    python benchmarks/zoo_settings.py --settings CartPole-v1-ppo
    python benchmarks/zoo_settings.py --table-only    # docs/results/zoo_settings.md from
                                                      # the studies in --out

Each study lives in ``--out`` (default ``runs/zoo-settings``), ``ENV-LEARNER/``, and is resumed
when started again. The table (``docs/results/zoo_settings.md``) and the records
(``docs/results/zoo_settings.json``) are rewritten from every study that has a ``study.json``.

Thresholds: CartPole-v1's registered ``reward_threshold`` (475, what the zoo's benchmark calls
solved). Pendulum-v1 has none registered; -200 is used: the zoo's benchmark table (its
repository's ``benchmark.md``; the rl_zoo3 package ships none) gives TD3 on Pendulum-v1, trained
for its 20k timesteps, -151.9 +- 90.2 over 750 episodes, and the mean of 10 such episodes has a
standard error of about 90 / sqrt(10) = 29: -200 is that result less 1.7 standard errors.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import platform
import sqlite3
import subprocess
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Setting:
    """One zoo entry run from scratch on the env at gymnasium's defaults."""

    env_id: str
    learner: str
    n_timesteps: int  # the zoo's, the scratch budget
    threshold: float
    threshold_source: str
    eval_every: int
    target: dict[str, float]  # gymnasium's defaults
    initial: dict[str, float]  # a second task acg needs; never trained on here

    @property
    def name(self) -> str:
        return f"{self.env_id}-{self.learner}"


SETTINGS = (
    Setting(
        "CartPole-v1",
        "ppo",
        100_000,
        475.0,
        "gymnasium's registered reward_threshold",
        5000,  # a multiple of the zoo's n_envs = 8
        {"length": 0.5, "masspole": 0.1},
        {"length": 1.0, "masspole": 0.2},
    ),
    Setting(
        "Pendulum-v1",
        "td3",
        20_000,
        -200.0,
        "none registered: the zoo's benchmark.md, TD3 Pendulum-v1 20k: -151.9 +- 90.2 (750 "
        "episodes), less 1.7 standard errors of a 10-episode mean (29)",
        1000,
        {"m": 1.0, "l": 1.0},
        {"m": 0.5, "l": 0.5},
    ),
)
EVAL_EPISODES = 10


@dataclass(frozen=True)
class Row:
    """One setting's result over its seeds."""

    env_id: str
    learner: str
    n_timesteps: int
    threshold: float
    threshold_source: str
    eval_every: int
    eval_episodes: int
    seeds: int
    solved: int
    timesteps: list[int | None]  # per seed, at the solving evaluation; None: not solved
    final_returns: list[float | None]  # per seed, the last evaluation's mean return
    wall_seconds: list[float | None]  # per seed, the attempt's wall time
    command: str


def _toml(v: object) -> str:
    return json.dumps(v) if isinstance(v, str) else repr(v)


def _table(d: dict[str, float]) -> str:
    return "{ " + ", ".join(f"{k} = {v!r}" for k, v in d.items()) + " }"


def config_text(s: Setting) -> str:
    lines = [
        "[run]",
        "seed = 0",
        "budget = 1000",
        f"initial_budget = {s.n_timesteps}",
        f"scratch_budget = {s.n_timesteps}",
        f"threshold = {s.threshold!r}",
        "",
        "[space]",
        f"initial = {_table(s.initial)}",
        f"target = {_table(s.target)}",
        "n = 2",
        "",
        "[parametriser]",
        'name = "gymnasium"',
        f"env_id = {_toml(s.env_id)}",
        "dimensions = [" + ", ".join(_toml(k) for k in s.target) + "]",
        "",
        "[simulator]",
        'name = "gymnasium"',
        "",
        "[learner]",
        f"name = {_toml(s.learner)}",
        'hyperparams = "zoo"',
        f"eval_every = {s.eval_every}",
        f"eval_episodes = {EVAL_EPISODES}",
    ]
    return "\n".join(lines) + "\n"


def study_args(s: Setting, out: Path, seeds: int) -> list[str]:
    cfg, folder = str(out / f"{s.name}.toml"), str(out / s.name)
    methods = ["--methods", "scratch", "--scratch-tasks", "target"]
    return ["acg", "study", cfg, "--seeds", str(seeds), *methods, "--out", folder]


def run_setting(s: Setting, out: Path, seeds: int) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{s.name}.toml").write_text(config_text(s))
    args = [*study_args(s, out, seeds), "--plain"]
    if (out / s.name / "study.json").exists():
        args.append("--resume")
    print(" ".join(args), flush=True)
    subprocess.run([sys.executable, "-m", "acg_core.cli", *args[1:]], cwd=ROOT, check=False)


def _curve(seed_dir: Path) -> list[tuple[int, float]]:
    """The scratch attempt's learning curve, from the run's store (read only)."""
    path = seed_dir / "run.sqlite"
    if not path.exists():
        return []
    with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
        got = db.execute("SELECT curve FROM attempts WHERE method = 'scratch'").fetchone()
    return [(int(t), float(r)) for t, r in json.loads(got[0])] if got else []


def _seed_result(m: dict, seed_dir: Path) -> tuple[int | None, float | None, float | None]:
    curve = _curve(seed_dir)
    t = m.get("target_timesteps") if m.get("target_solved") else None
    return t, (curve[-1][1] if curve else None), m.get("wall_seconds")


def row(s: Setting, out: Path, seeds: int) -> Row | None:
    path = out / s.name / "study.json"
    if not path.exists():
        return None
    study = json.loads(path.read_text())
    results = []
    for run in study["runs"]:
        m = run["methods"].get("scratch", {})
        if m.get("status") in (None, "pending", "running"):
            continue
        results.append(_seed_result(m, out / s.name / run["directory"]))
    return Row(
        s.env_id,
        s.learner,
        s.n_timesteps,
        s.threshold,
        s.threshold_source,
        s.eval_every,
        EVAL_EPISODES,
        len(results),
        sum(t is not None for t, _, _ in results),
        [t for t, _, _ in results],
        [r for _, r, _ in results],
        [w for _, _, w in results],
        " ".join(study_args(s, Path("OUT"), seeds)),
    )


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def versions() -> str:
    """The versions of the packages the numbers depend on."""
    names = ("rl_zoo3", "stable-baselines3", "gymnasium", "torch")
    out = []
    for name in names:
        try:
            out.append(f"{name} {importlib.metadata.version(name)}")
        except importlib.metadata.PackageNotFoundError:
            out.append(f"{name} (not installed)")
    return ", ".join(out)


def _fmt(v: float | None, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def write_table(rows: list[Row], md: Path, machine: str) -> None:
    lines = [
        "# RL Zoo's tuned settings (`hyperparams = \"zoo\"`) against the zoo's thresholds",
        "",
        "Written by `python benchmarks/zoo_settings.py` (issue 22, item 8): scratch only, the",
        "env at gymnasium's defaults, the zoo's `n_timesteps` as the budget, evaluated every",
        f"`eval_every` timesteps on {EVAL_EPISODES} deterministic episodes (solved: mean >=",
        "threshold; training stops there). Timesteps: at the solving evaluation, `-` where not",
        "solved; return: the last evaluation's mean (the solving one where solved); wall: the",
        "attempt's seconds, its evaluations included.",
        "",
        f"Machine: {machine}, {_cores()} cores, shared with other work (`nice -n 10`).",
        f"Versions: {versions()}.",
        "",
        "| setting | budget | threshold | eval_every | solved | timesteps | return | wall s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        ts = ", ".join(_fmt(t, ",") for t in r.timesteps)
        fin = ", ".join(_fmt(x, ".0f") for x in r.final_returns)
        wall = ", ".join(_fmt(w, ".0f") for w in r.wall_seconds)
        lines.append(
            f"| {r.env_id} {r.learner} | {r.n_timesteps:,} | {r.threshold:g} | {r.eval_every:,} "
            f"| {r.solved}/{r.seeds} | {ts} | {fin} | {wall} |"
        )
    lines += ["", "Thresholds:", ""]
    lines += [f"- {r.env_id}: {r.threshold:g} ({r.threshold_source})" for r in rows]
    lines += [
        "",
        "Run: `nice -n 10 python benchmarks/zoo_settings.py --out OUT`, which writes each config",
        "below to `OUT/ENV-LEARNER.toml` and runs (resuming with `--resume`):",
        "",
    ]
    lines += [f"    {r.command}" for r in rows]
    for r in rows:
        text = config_text(next(s for s in SETTINGS if s.env_id == r.env_id))
        lines += ["", f"`{r.env_id}-{r.learner}.toml`:", "", "```toml", text.rstrip(), "```"]
    md.write_text("\n".join(lines) + "\n")
    record = {
        "machine": machine,
        "cores": _cores(),
        "versions": versions(),
        "rows": [asdict(r) for r in rows],
    }
    md.with_suffix(".json").write_text(json.dumps(record, indent=1) + "\n")


def _cores() -> int:
    return os.cpu_count() or 1


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--settings", default=",".join(s.name for s in SETTINGS))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "zoo-settings")
    ap.add_argument("--table", type=Path, default=ROOT / "docs" / "results" / "zoo_settings.md")
    ap.add_argument("--table-only", action="store_true")
    a = ap.parse_args()
    by_name = {s.name: s for s in SETTINGS}
    names = [n for n in a.settings.split(",") if n]
    unknown = [n for n in names if n not in by_name]
    if unknown:
        print(f"--settings: unknown {unknown} (accepted: {', '.join(by_name)})", file=sys.stderr)
        return 2
    todo = [by_name[n] for n in names]
    machine = cpu_model()
    for s in [] if a.table_only else todo:
        run_setting(s, a.out, a.seeds)
        rows = [r for s2 in todo if (r := row(s2, a.out, a.seeds))]
        write_table(rows, a.table, machine)
    rows = [r for s in todo if (r := row(s, a.out, a.seeds))]
    write_table(rows, a.table, machine)
    return 0


if __name__ == "__main__":
    sys.exit(main())
