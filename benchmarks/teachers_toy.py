"""ALP-GMM against a uniform teacher on teachDeepRL's toy parameter space (docs/teachers.md).

One command::

    python benchmarks/teachers_toy.py                       # writes docs/results/teachers_toy.*
    python benchmarks/teachers_toy.py --reference DIR       # also runs teachDeepRL's own code

reproduces the reference's toy experiment (``teachDRL/toy_env/toy_env.py``'s ``__main__``): a
2-D space of 10 x 10 cubes, 20,000 episodes, the percentage of mastered cubes every 1,000
episodes, Random against ALP-GMM with the reference's defaults, for several seeds (the
reference script runs one). With ``--reference DIR`` (a checkout of flowersteam/teachDeepRL)
the same seeds are also run through the reference's own ``ALPGMM`` and ``ToyEnv`` classes,
unmodified (their imports of gym, seaborn, treelib and the plotting module are stubbed: none
is used on this path), so the port is compared with the original in one run.

Writes ``docs/results/teachers_toy.md`` (the table), ``.json`` (every curve) and ``.png`` (mean
curves with their min-max band).
"""

from __future__ import annotations

import argparse
import datetime as dt
import importlib.metadata as md
import importlib.util
import json
import platform
import statistics
import sys
import time
import types
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from acg_teachers.alp_gmm import ALPGMM
from acg_teachers.toy_space import ToyCubes
from threadpoolctl import threadpool_limits

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
#: the reference script's protocol
EPISODES, SCORE_STEP, CUBES, DIMS = 20_000, 1_000, 10, 2
#: the episodes at which the table reads the curves
READ_AT = (2_000, 5_000, 10_000)


@dataclass
class ToyRun:
    """One teacher on one seed: the % of mastered cubes before episode 0, 1000, ..."""

    teacher: str
    seed: int
    scores: list[float]
    seconds: float


@dataclass
class ToyBenchmark:
    """The whole comparison (``docs/results/teachers_toy.json``)."""

    episodes: int
    score_step: int
    cubes: int
    dims: int
    seeds: list[int]
    date: str
    machine: str
    versions: dict[str, str]
    command: str = ""
    runs: list[ToyRun] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> ToyBenchmark:
        runs = [ToyRun(**r) for r in data["runs"]]
        return cls(**{**data, "runs": runs})

    def curves(self, teacher: str) -> np.ndarray:
        return np.array([r.scores for r in self.runs if r.teacher == teacher])

    def teachers(self) -> list[str]:
        return list(dict.fromkeys(r.teacher for r in self.runs))


# ---------------------------------------------------------------------------------- acg's port
def _loop(
    sample: Callable[[], np.ndarray],
    update: Callable[[np.ndarray, float], object],
    episode: Callable[[np.ndarray], float],
    score: Callable[[], float],
    episodes: int,
    step: int,
) -> list[float]:
    """The reference's loop: the score before every ``step``-th episode, then the episode."""
    scores = []
    for i in range(episodes + 1):
        if i % step == 0:
            scores.append(float(score()))
        task = sample()
        update(task, episode(task))
    return scores


def run_port(teacher: str, seed: int, episodes: int, step: int) -> ToyRun:
    env = ToyCubes(CUBES, DIMS)
    start = time.perf_counter()
    if teacher == "random":
        rng = np.random.default_rng(seed)

        def sample() -> np.ndarray:
            return rng.uniform(0.0, 1.0, DIMS)

        scores = _loop(sample, lambda t, r: None, env.episode, env.score, episodes, step)
    else:
        alp = ALPGMM([0.0] * DIMS, [1.0] * DIMS, seed)
        scores = _loop(alp.sample, alp.update, env.episode, env.score, episodes, step)
    return ToyRun(teacher, seed, scores, time.perf_counter() - start)


# ------------------------------------------------------------------------- teachDeepRL's code
def _stub_reference_imports() -> None:
    """Modules the reference imports and this path never uses (gym's ``Box`` is gymnasium's)."""
    import gymnasium

    gym = types.ModuleType("gym")
    gym.spaces = gymnasium.spaces  # type: ignore[attr-defined]
    sys.modules.setdefault("gym", gym)
    sys.modules.setdefault("gym.spaces", gymnasium.spaces)
    treelib = types.ModuleType("treelib")
    treelib.Tree = object  # type: ignore[attr-defined]
    sys.modules.setdefault("treelib", treelib)
    seaborn = types.ModuleType("seaborn")
    seaborn.set = lambda *a, **k: None  # type: ignore[attr-defined]
    sys.modules.setdefault("seaborn", seaborn)
    plots = types.ModuleType("teachDRL.teachers.utils.plot_utils")
    for name in ("region_plot_gif", "gmm_plot_gif", "random_plot_gif"):
        setattr(plots, name, None)
    sys.modules.setdefault("teachDRL.teachers.utils.plot_utils", plots)


def _reference(root: Path) -> tuple[Any, Any]:
    """teachDeepRL's ``ALPGMM`` and ``ToyEnv`` classes from the checkout at ``root``."""
    _stub_reference_imports()
    sys.path.insert(0, str(root))
    from teachDRL.teachers.algos.alp_gmm import ALPGMM as RefALPGMM

    spec = importlib.util.spec_from_file_location(
        "teachdrl_toy_env", root / "teachDRL" / "toy_env" / "toy_env.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return RefALPGMM, module.ToyEnv


def run_reference(root: Path, teacher: str, seed: int, episodes: int, step: int) -> ToyRun:
    ref_alpgmm, toy_env = _reference(root)
    env = toy_env(nb_cubes=CUBES, nb_dims=DIMS)
    start = time.perf_counter()
    # the reference draws from numpy's global state (its ALPGMM seeds it; 0 means "random")
    np.random.seed(seed)
    if teacher == "reference-random":
        scores = _loop(
            lambda: np.random.random(DIMS),
            lambda t, r: None,
            env.episode,
            env.get_score,
            episodes,
            step,
        )
    else:
        alp = ref_alpgmm([0] * DIMS, [1] * DIMS, seed=seed)
        scores = _loop(
            alp.sample_task,
            lambda t, r: alp.update(np.array(t), r),
            env.episode,
            env.get_score,
            episodes,
            step,
        )
    return ToyRun(teacher, seed, scores, time.perf_counter() - start)


# ---------------------------------------------------------------------------------- reporting
def _cell(values: np.ndarray) -> str:
    mean = float(values.mean())
    sd = statistics.stdev(values.tolist()) if len(values) > 1 else 0.0
    return f"{mean:.1f} ± {sd:.1f} [{values.min():.0f}–{values.max():.0f}]"


def _first_at(curves: np.ndarray, level: float, step: int) -> str:
    hits = []
    for curve in curves:
        reached = np.nonzero(curve >= level)[0]
        hits.append(f"{reached[0] * step / 1000:g}k" if reached.size else "—")
    return ", ".join(hits)


def _read_at(bench: ToyBenchmark) -> list[int]:
    return [n for n in READ_AT if n < bench.episodes] + [bench.episodes]


def table(bench: ToyBenchmark) -> list[str]:
    read = _read_at(bench)
    head = "| teacher | seeds | " + " | ".join(f"{n // 1000}k episodes" for n in read)
    lines = [head + " | first ≥ 25 % (per seed) | s / run |", "| --- " * (len(read) + 4) + "|"]
    for teacher in bench.teachers():
        curves = bench.curves(teacher)
        cols = [_cell(curves[:, n // bench.score_step]) for n in _read_at(bench)]
        secs = statistics.mean(r.seconds for r in bench.runs if r.teacher == teacher)
        lines.append(
            f"| {teacher} | {len(curves)} | "
            + " | ".join(cols)
            + f" | {_first_at(curves, 25.0, bench.score_step)} | {secs:.1f} |"
        )
    return lines


def figure(bench: ToyBenchmark, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {
        "random": "grey",
        "alp-gmm": "tab:blue",
        "reference-random": "black",
        "reference-alp-gmm": "tab:orange",
    }
    fig, ax = plt.subplots(figsize=(7, 4.5))
    x = np.arange(bench.episodes // bench.score_step + 1) * bench.score_step / 1000
    for teacher in bench.teachers():
        curves = bench.curves(teacher)
        color = colors.get(teacher)
        style = "--" if teacher.startswith("reference-") else "-"
        ax.plot(
            x, curves.mean(axis=0), style, color=color, label=f"{teacher} (mean of {len(curves)})"
        )
        ax.fill_between(x, curves.min(axis=0), curves.max(axis=0), color=color, alpha=0.2)
    ax.set_xlabel("episodes (× 1000)")
    ax.set_ylabel("% mastered cubes")
    ax.set_xlim(0, x[-1])
    ax.set_ylim(0, 100)
    ax.set_title("teachDeepRL toy space, 10 × 10 cubes: mean and min–max over seeds")
    ax.legend(loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(bench: ToyBenchmark, command: str) -> str:
    return "\n".join(
        [
            "# ALP-GMM on teachDeepRL's toy space",
            "",
            f"`{command}` — {bench.date}, {bench.machine}; "
            + ", ".join(f"{k} {v}" for k, v in bench.versions.items())
            + ".",
            "",
            f"{bench.cubes} × {bench.cubes} cubes, {bench.episodes:,} episodes, seeds "
            f"{bench.seeds}. Cells: % of mastered cubes, mean ± standard deviation over the "
            "seeds [min–max]. `random` and `alp-gmm` are acg's port "
            "(`acg_teachers.toy_space.ToyCubes`, `acg_teachers.alp_gmm.ALPGMM` with its "
            "defaults); `reference-*` are teachDeepRL's own classes run in the same loop "
            "(`--reference`). What the numbers mean and how the port differs: "
            "[docs/teachers.md](../teachers.md#the-reference-comparison).",
            "",
            *table(bench),
            "",
            "![curves](teachers_toy.png)",
            "",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds 1..N (default 5)")
    parser.add_argument("--episodes", type=int, default=EPISODES)
    parser.add_argument("--reference", type=Path, help="a teachDeepRL checkout to run as well")
    parser.add_argument("--out", type=Path, default=RESULTS, help="folder for teachers_toy.*")
    parser.add_argument(
        "--redraw", action="store_true", help="rewrite the .md and .png from the .json, no runs"
    )
    args = parser.parse_args(argv)
    if args.redraw:
        data = json.loads((args.out / "teachers_toy.json").read_text())
        bench = ToyBenchmark.from_json(data)
        figure(bench, args.out / "teachers_toy.png")
        (args.out / "teachers_toy.md").write_text(markdown(bench, data["command"]))
        return 0
    seeds = list(range(1, args.seeds + 1))  # the reference takes seed 0 for "unseeded"
    versions = {p: md.version(p) for p in ("numpy", "scikit-learn")}
    bench = ToyBenchmark(
        episodes=args.episodes,
        score_step=SCORE_STEP,
        cubes=CUBES,
        dims=DIMS,
        seeds=seeds,
        date=dt.date.today().isoformat(),
        machine=f"{platform.processor() or platform.machine()}, Python {platform.python_version()}",
        versions=versions,
    )
    teachers = ["random", "alp-gmm"]
    root = None if args.reference is None else args.reference.resolve()
    if root is not None:
        teachers += ["reference-random", "reference-alp-gmm"]
    for name in teachers:
        for seed in seeds:
            with threadpool_limits(limits=1):  # the reference's fits too: tiny, threads only cost
                if name.startswith("reference-"):
                    assert root is not None
                    run = run_reference(root, name, seed, args.episodes, SCORE_STEP)
                else:
                    run = run_port(name, seed, args.episodes, SCORE_STEP)
            bench.runs.append(run)
            print(
                f"{name:18s} seed {seed}: {run.scores[-1]:5.1f} % in {run.seconds:.1f} s",
                flush=True,
            )
    args.out.mkdir(parents=True, exist_ok=True)
    bench.command = "python benchmarks/teachers_toy.py " + " ".join(
        a if not a.startswith("/") else "DIR" for a in (argv if argv is not None else sys.argv[1:])
    )
    bench.command = bench.command.strip()
    (args.out / "teachers_toy.json").write_text(json.dumps(bench.to_json(), indent=1) + "\n")
    figure(bench, args.out / "teachers_toy.png")
    (args.out / "teachers_toy.md").write_text(markdown(bench, bench.command))
    print("\n".join(table(bench)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
