"""Learnability of every shipped gymnasium family at both ends of each parameter's declared
range (issue 22, item 8): for each family and parameter, two ``acg study`` runs of the scratch
baseline only (``--methods scratch --scratch-tasks target``), the target being the parameter's
low or its high end, every other parameter at its default, ``--seeds`` seeds each.

::

    python benchmarks/family_ranges.py                  # every family, 3 seeds, resumable
    python benchmarks/family_ranges.py --families Pendulum-v1,CartPole-v1
    python benchmarks/family_ranges.py --table-only     # docs/results/family_ranges.md from
                                                        # the finished studies

Each study lives in ``--out`` (default ``runs/family-ranges``), ``FAMILY-PARAM-END/``, and is
resumed when started again (an interrupted run loses at most its running attempt). The table
(``docs/results/family_ranges.md``) and the per-run records (``docs/results/family_ranges.json``)
are rewritten from every study that has a ``study.json``, finished or not.

The learner, budgets and threshold per family are those of its example (or RL Zoo's settings
for one env where it has no example): ``SETTINGS`` below, shown in the table.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "plugins")]

from acg_gym.families import FAMILIES  # noqa: E402

#: per family: [run] budgets and threshold, and the [learner] table
SETTINGS: dict[str, dict[str, dict[str, object]]] = {
    "Pendulum-v1": {
        "run": {"scratch_budget": 15000, "threshold": -300.0},
        "learner": {
            "name": "ddpg",
            "eval_every": 1000,
            "eval_episodes": 5,
            "learning_starts": 1000,
        },
    },
    "InvertedPendulum-v5": {
        "run": {"scratch_budget": 15000, "threshold": 950.0},
        "learner": {
            "name": "ddpg",
            "eval_every": 1000,
            "eval_episodes": 5,
            "learning_starts": 1000,
        },
    },
    "CartPole-v1": {
        "run": {"scratch_budget": 20000, "threshold": 475.0},
        "learner": {
            "name": "ppo",
            "n_steps": 256,
            "batch_size": 64,
            "n_epochs": 20,
            "gamma": 0.98,
            "gae_lambda": 0.8,
            "learning_rate": 0.001,
            "ent_coef": 0.0,
            "eval_every": 1000,
            "eval_episodes": 5,
        },
    },
    "Acrobot-v1": {  # RL Zoo's DQN settings for Acrobot-v1 (n_timesteps 1e5), threshold -100
        "run": {"scratch_budget": 100000, "threshold": -100.0},
        "learner": {
            "name": "dqn",
            "learning_rate": 0.00063,
            "batch_size": 128,
            "buffer_size": 50000,
            "learning_starts": 0,
            "gamma": 0.99,
            "target_update_interval": 250,
            "train_freq": 4,
            "gradient_steps": -1,
            "exploration_fraction": 0.12,
            "exploration_final_eps": 0.1,
            "policy_kwargs": {"net_arch": [256, 256]},
            "eval_every": 5000,
            "eval_episodes": 5,
        },
    },
    "MountainCarContinuous-v0": {  # RL Zoo's SAC settings (n_timesteps 5e4), threshold 90
        "run": {"scratch_budget": 50000, "threshold": 90.0},
        "learner": {
            "name": "sac",
            "learning_rate": 0.0003,
            "buffer_size": 50000,
            "batch_size": 512,
            "ent_coef": 0.1,
            "train_freq": 32,
            "gradient_steps": 32,
            "gamma": 0.9999,
            "tau": 0.01,
            "learning_starts": 0,
            "use_sde": True,
            "policy_kwargs": {"log_std_init": -3.67, "net_arch": [64, 64]},
            "eval_every": 5000,
            "eval_episodes": 5,
        },
    },
}

#: the order runs are taken in: the cheapest families first
ORDER = (
    "Pendulum-v1",
    "CartPole-v1",
    "InvertedPendulum-v5",
    "Acrobot-v1",
    "MountainCarContinuous-v0",
)


@dataclass(frozen=True)
class Corner:
    family: str
    parameter: str
    end: str  # "low" | "high"
    value: float
    default: float

    @property
    def name(self) -> str:
        return f"{self.family}-{self.parameter}-{self.end}"


@dataclass(frozen=True)
class Row:
    """One corner's result over its seeds."""

    family: str
    parameter: str
    end: str
    value: float
    learner: str
    scratch_budget: int
    threshold: float
    seeds: int
    solved: int
    timesteps: list[int | None]


def corners(families: list[str]) -> list[Corner]:
    out = []
    for env_id in families:
        for name, p in FAMILIES[env_id].parameters.items():
            for end, value in (("low", p.spec.low), ("high", p.spec.high)):
                out.append(Corner(env_id, name, end, value, p.spec.default))
    return out


def _toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(v) if not isinstance(v, list) else "[" + ", ".join(map(_toml_value, v)) + "]"


def config_text(c: Corner) -> str:
    s = SETTINGS[c.family]
    run = {"seed": 0, "budget": 1000, "initial_budget": s["run"]["scratch_budget"], **s["run"]}
    lines = ["[run]", *(f"{k} = {_toml_value(v)}" for k, v in run.items())]
    lines += [
        "",
        "[space]",
        f"initial = {{ {c.parameter} = {c.default!r} }}",
        f"target = {{ {c.parameter} = {c.value!r} }}",
        "n = 2",
        "",
        "[parametriser]",
        'name = "gymnasium"',
        f'env_id = "{c.family}"',
        f'dimensions = ["{c.parameter}"]',
        "",
        "[simulator]",
        'name = "gymnasium"',
        "",
        "[learner]",
        *(f"{k} = {_toml_value(v)}" for k, v in s["learner"].items()),
    ]
    return "\n".join(lines) + "\n"


def run_corner(c: Corner, out: Path, seeds: int) -> int:
    folder = out / c.name
    out.mkdir(parents=True, exist_ok=True)
    cfg = out / f"{c.name}.toml"
    cfg.write_text(config_text(c))
    args = [sys.executable, "-m", "acg_core.cli", "study", str(cfg), "--seeds", str(seeds)]
    args += ["--methods", "scratch", "--scratch-tasks", "target", "--out", str(folder), "--plain"]
    if (folder / "study.json").exists():
        args.append("--resume")
    print(" ".join(args[2:]), flush=True)
    return subprocess.run(args, cwd=ROOT, check=False).returncode


def row(c: Corner, out: Path) -> Row | None:
    path = out / c.name / "study.json"
    if not path.exists():
        return None
    study = json.loads(path.read_text())
    s = SETTINGS[c.family]
    times: list[int | None] = []
    for seed in study["runs"]:
        m = seed["methods"].get("scratch", {})
        if m.get("status") in (None, "pending", "running"):
            continue
        times.append(m.get("target_timesteps") if m.get("target_solved") else None)
    return Row(
        c.family,
        c.parameter,
        c.end,
        c.value,
        str(s["learner"]["name"]),
        int(s["run"]["scratch_budget"]),
        float(s["run"]["threshold"]),  # type: ignore[arg-type]
        len(times),
        sum(t is not None for t in times),
        times,
    )


def write_table(rows: list[Row], md: Path) -> None:
    lines = [
        "# Shipped gymnasium families at the ends of their ranges",
        "",
        "Written by `python benchmarks/family_ranges.py` (scratch only, one parameter at an",
        "end, the others at their defaults). Solved: seeds whose target was reached within",
        "the scratch budget; timesteps: the solving evaluation's, `-` where not solved.",
        "",
        "| family | parameter | end | value | learner | budget | threshold | solved | timesteps |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        ts = ", ".join("-" if t is None else f"{t:,}" for t in r.timesteps)
        lines.append(
            f"| {r.family} | {r.parameter} | {r.end} | {r.value:g} | {r.learner} | "
            f"{r.scratch_budget:,} | {r.threshold:g} | {r.solved}/{r.seeds} | {ts} |"
        )
    md.write_text("\n".join(lines) + "\n")
    md.with_suffix(".json").write_text(json.dumps([asdict(r) for r in rows], indent=1) + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--families", default=",".join(ORDER))
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "family-ranges")
    ap.add_argument("--table", type=Path, default=ROOT / "docs" / "results" / "family_ranges.md")
    ap.add_argument("--table-only", action="store_true")
    a = ap.parse_args()
    families = [f for f in a.families.split(",") if f]
    unknown = [f for f in families if f not in SETTINGS]
    if unknown:
        print(f"--families: unknown {unknown} (accepted: {', '.join(ORDER)})", file=sys.stderr)
        return 2
    todo = corners(families)
    if not a.table_only:
        for c in todo:
            run_corner(c, a.out, a.seeds)
            write_table([r for c2 in todo if (r := row(c2, a.out))], a.table)
    write_table([r for c in todo if (r := row(c, a.out))], a.table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
