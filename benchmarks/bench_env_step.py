"""Environment-step throughput of ``acg/DoubleInvertedPendulum-v0`` on both backends.

One command::

    python benchmarks/bench_env_step.py            # writes docs/results/bench_env_step.md

measures, in the same run and process,

* env steps/s of each backend (through the simulator plugins, i.e. ``gymnasium.make`` with its
  wrappers, as a learner gets them) on three tasks of the paper's grid, default preset;
* the same with the ``gymnasium`` preset (5 physics steps per env step) beside gymnasium's own
  ``InvertedDoublePendulum-v5``, the like-for-like comparison;
* the raw engine rates: ``mujoco.mj_step`` on our model and on gymnasium's XML model, and
  ``pybullet.stepSimulation`` on our multibody and on pybullet_data's MJCF pendulum,

and reports the ratios: how much of the raw engine rate an env step keeps (the overhead of
observation, reward and wrappers), and ours against gymnasium's.
"""

from __future__ import annotations

import argparse
import datetime as dt
import importlib.metadata as md
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import acg_pendulum
import gymnasium as gym
import mujoco
import numpy as np
import pybullet as pb
import pybullet_data
from acg_pendulum import MujocoSimulator, PendulumParametriser, PybulletSimulator
from acg_pendulum.env import BACKENDS

from acg_core.task import Task

__all__ = ["main"]

TASKS = ("0.3-0.3", "0.7-0.7", "1.1-1.1")
ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "docs" / "results" / "bench_env_step.md"


def _batch(run: Callable[[int], None], seconds: float) -> int:
    """How many calls of ``run`` take about ``seconds`` (after a warm-up)."""
    run(50)  # warm up: lazy imports, first-step checks
    n = 200
    while True:
        start = time.perf_counter()
        run(n)
        elapsed = time.perf_counter() - start
        if elapsed > seconds / 4:
            return max(1, int(n * seconds / elapsed))
        n *= 4


def _rates(
    runs: dict[str, Callable[[int], None]], seconds: float, repeats: int
) -> dict[str, float]:
    """Median calls/s of each run over ``repeats`` timed runs of about ``seconds``.

    The timed runs go round-robin over the rows, so a change of load on a shared machine
    affects every row alike instead of the rows measured at that moment.
    """
    sizes = {name: _batch(run, seconds) for name, run in runs.items()}
    samples: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            start = time.perf_counter()
            run(sizes[name])
            samples[name].append(sizes[name] / (time.perf_counter() - start))
    return {name: statistics.median(values) for name, values in samples.items()}


class _EnvLoop:
    """Steps ``env`` with random actions, resetting when an episode ends; counts episodes."""

    def __init__(self, env: gym.Env) -> None:
        self.env = env
        self.actions = np.random.default_rng(0).uniform(-1, 1, size=(4096, 1)).astype(np.float32)
        self.steps = self.episodes = 0
        env.reset(seed=0)

    def __call__(self, n: int) -> None:
        env, actions = self.env, self.actions
        for i in range(n):
            _, _, terminated, truncated, _ = env.step(actions[i % 4096])
            if terminated or truncated:
                env.reset()
                self.episodes += 1
        self.steps += n

    @property
    def mean_episode(self) -> float:
        return self.steps / max(1, self.episodes)


def _task(label: str) -> Task:
    a, b = (float(v) for v in label.split("-"))
    return Task.of({"length1": a, "length2": b})


def _mj_raw(model: mujoco.MjModel) -> Callable[[int], None]:
    data = mujoco.MjData(model)

    def run(n: int) -> None:
        for _ in range(n):
            mujoco.mj_step(model, data)
            if abs(data.qpos[1]) > 1.0:
                mujoco.mj_resetData(model, data)

    return run


def _pb_raw(client: int, body: int, joint: int) -> Callable[[int], None]:
    def run(n: int) -> None:
        for _ in range(n):
            pb.stepSimulation(physicsClientId=client)
        pb.resetJointState(body, joint, 0.05, 0.0, physicsClientId=client)

    return run


def measure(seconds: float, repeats: int) -> tuple[dict[str, float], dict[str, float]]:
    """Every rate, by row name (steps/s), and the mean episode length under random actions,
    by row."""
    runs: dict[str, Callable[[int], None]] = {}
    loops: dict[str, _EnvLoop] = {}
    sims = {"mujoco": MujocoSimulator(), "pybullet": PybulletSimulator()}
    for preset in ("roboschool", "gymnasium"):
        parametriser = PendulumParametriser(preset=preset)
        labels = TASKS if preset == "roboschool" else ("0.6-0.6",)
        for backend, sim in sims.items():
            for label in labels:
                env = sim.make_env(parametriser.physics(_task(label)))
                loops[f"{backend} {preset} {label}"] = _EnvLoop(env)
                runs[f"env {backend} {preset} {label}"] = loops[f"{backend} {preset} {label}"]
    try:
        v5 = gym.make("InvertedDoublePendulum-v5")
    except ImportError as exc:  # gymnasium's MuJoCo envs need the extra gymnasium[mujoco]
        print(
            f"InvertedDoublePendulum-v5 not measured: {exc} (pip install 'gymnasium[mujoco]')",
            file=sys.stderr,
        )
    else:
        loops["v5"] = _EnvLoop(v5)
        runs["env gymnasium InvertedDoublePendulum-v5"] = loops["v5"]

    constants = acg_pendulum.resolve_constants("gymnasium")
    ours_mj = BACKENDS["mujoco"](constants)
    runs["raw mj_step acg model (RK4, 0.6-0.6)"] = _mj_raw(ours_mj.model)
    xml = Path(gym.__file__).parent / "envs" / "mujoco" / "assets" / "inverted_double_pendulum.xml"
    runs["raw mj_step gymnasium XML (RK4)"] = _mj_raw(mujoco.MjModel.from_xml_path(str(xml)))
    ours_pb = BACKENDS["pybullet"](constants)
    ours_pb.set_state(np.array([0.0, 0.05, 0.0]), np.zeros(3))
    runs["raw stepSimulation acg multibody (0.6-0.6)"] = _pb_raw(ours_pb.client, ours_pb.body, 1)
    client = pb.connect(pb.DIRECT)
    bodies = pb.loadMJCF(
        os.path.join(pybullet_data.getDataPath(), "mjcf", "inverted_double_pendulum.xml"),
        physicsClientId=client,
    )
    pb.setGravity(0, 0, -9.8, physicsClientId=client)
    runs["raw stepSimulation pybullet_data MJCF"] = _pb_raw(client, bodies[-1], 2)
    try:
        rates = _rates(runs, seconds, repeats)
    finally:
        for loop in loops.values():
            loop.env.close()
        ours_mj.close()
        ours_pb.close()
        pb.disconnect(physicsClientId=client)
    return rates, {name: loop.mean_episode for name, loop in loops.items()}


def report(
    rates: dict[str, float], episodes: dict[str, float], seconds: float, repeats: int
) -> str:
    """The results as a markdown page."""
    raw_mj = rates["raw mj_step acg model (RK4, 0.6-0.6)"]
    raw_pb = rates["raw stepSimulation acg multibody (0.6-0.6)"]
    v5 = rates.get("env gymnasium InvertedDoublePendulum-v5", float("nan"))
    lines = [
        "# Env-step benchmark: `acg/DoubleInvertedPendulum-v0`",
        "",
        "Written by `python benchmarks/bench_env_step.py` on "
        f"{dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC.",
        f"Python {platform.python_version()}, {platform.machine()}, {os.cpu_count()} CPUs; "
        f"gymnasium {gym.__version__}, mujoco {mujoco.__version__}, pybullet "
        f"{md.version('pybullet')}; median of {repeats} runs of ~{seconds:g} s each, taken "
        "round-robin over "
        "the rows; one process, one core (other jobs share the machine: compare rows of one run, "
        "not numbers across runs).",
        "",
        "Env steps go through `gymnasium.make` (OrderEnforcing and PassiveEnvChecker wrappers),",
        "with uniform random actions and a reset whenever an episode ends (resets included).",
        "",
        "## Env steps per second",
        "",
        "| backend | preset | task | physics steps / env step | mean episode (steps) "
        "| env steps/s | env step time ÷ its physics time | ÷ gymnasium v5 rate |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name, rate in rates.items():
        if not name.startswith("env ") or "InvertedDoublePendulum-v5" in name:
            continue
        _, backend, preset, label = name.split()
        substeps = 1 if preset == "roboschool" else 5
        raw = raw_mj if backend == "mujoco" else raw_pb
        overhead = (raw / substeps) / rate
        episode = episodes[f"{backend} {preset} {label}"]
        lines.append(
            f"| {backend} | {preset} | {label} | {substeps} | {episode:.0f} | {rate:,.0f} | "
            f"{overhead:.2f}× | {rate / v5:.2f} |"
        )
    lines.append(
        f"| gymnasium `InvertedDoublePendulum-v5` (MuJoCo) | — | 0.6-0.6 | 5 | "
        f"{episodes.get('v5', float('nan')):.0f} | {v5:,.0f} | "
        f"{(rates['raw mj_step gymnasium XML (RK4)'] / 5) / v5:.2f}× | 1.00 |"
    )
    lines += [
        "",
        "The ratio column is (time of one env step) ÷ (time of its physics steps alone): 1.00× "
        "would",
        "mean no overhead at all; the rest is observation, reward, tip kinematics, wrappers and",
        "resets. Random actions end short-pole episodes within a few steps, so those rows spend a",
        "larger share of their time in `reset` (the mean episode column). Only the `gymnasium`",
        "preset rows compare like for like with v5 (five physics steps per env step); the",
        "`roboschool` rows do one physics step per env step.",
        "The MuJoCo raw rate is measured with RK4 at 0.01 s (the integrator of both presets);",
        "PyBullet's with the gymnasium preset's constants (its cost does not depend on them).",
        "",
        "## Raw engine steps per second",
        "",
        "| engine call | model | steps/s | ours ÷ reference |",
        "| --- | --- | ---: | ---: |",
        f"| `mujoco.mj_step` | acg model (MjSpec, 0.6-0.6) | {raw_mj:,.0f} | "
        f"{raw_mj / rates['raw mj_step gymnasium XML (RK4)']:.2f} |",
        "| `mujoco.mj_step` | gymnasium's XML | "
        f"{rates['raw mj_step gymnasium XML (RK4)']:,.0f} | 1.00 |",
        f"| `pybullet.stepSimulation` | acg multibody (0.6-0.6) | {raw_pb:,.0f} | "
        f"{raw_pb / rates['raw stepSimulation pybullet_data MJCF']:.2f} |",
        f"| `pybullet.stepSimulation` | pybullet_data's MJCF | "
        f"{rates['raw stepSimulation pybullet_data MJCF']:,.0f} | 1.00 |",
        "",
        "pybullet_data's MJCF pendulum also holds a floor and a rail with collision shapes, so",
        "Bullet's collision pipeline runs each step; our multibody has no collision shapes.",
        "PyBullet's env step also reads the joint velocities once per physics step to apply the",
        "joint damping (gymnasium preset only; the roboschool preset has none).",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=0.6, help="length of one timed run")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per row (median)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="markdown file to write")
    args = parser.parse_args(argv)
    rates, episodes = measure(args.seconds, args.repeats)
    text = report(rates, episodes, args.seconds, args.repeats)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text, encoding="utf-8")
    print(text)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
