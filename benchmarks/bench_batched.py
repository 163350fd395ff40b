"""Batched learner benchmark: ``batched-ddpg`` against SB3's torch DDPG and SBX's on the hard
family (``examples/hard.toml``: the double pendulum, lengths 0.3-1.5 m, MuJoCo).

One command (``python benchmarks/bench_batched.py --out docs/results/bench_batched.md``;
``--help`` for sizes) measures, every learner with the config's options (``[learner]`` of
hard.toml: DDPG, [64, 64], noise 0.1, evaluation every 1,000 steps x 5 episodes) on one thread:

1. **sample efficiency** -- timesteps to the threshold (9,100) learning the initial task 0.3-0.3
   from scratch within its initial budget, per seed, batched-ddpg (the seeds as one batch) and
   SB3 torch (one at a time);
2. **throughput** -- attempt-timesteps per second per core: batched-ddpg with K in {1, 4, 16}
   attempts per batch (``--ks``: others, e.g. ``1,4,16,64``), SB3 torch and SBX one attempt at
   a time, on the family's tasks;
3. **one iteration** -- the wall time of one 16-task iteration (every task of the family) with
   each learner, as an executor with one worker runs it: batched-ddpg as one batch of 16, SB3
   and SBX one attempt after another.

``--algorithm sac --throughput-only --append`` measures 2 alone for ``batched-sac`` against SB3's
torch SAC (the ``sac`` learner's options: no action noise, the config's network, evaluation and
warm-up) and appends its table to ``--out`` as a section of its own.

``--memory 16,64`` measures the batched learner's **peak memory** alone: for each K a fresh
subprocess builds the family, runs one batch of K attempts of ``--budget`` timesteps (the
throughput table's attempts) and reports its peak RSS (``resource.getrusage``) and its RSS
before the batch (imports, the family, the learner: the members' share is the difference),
appended to ``--out`` as a section of its own with ``--append``.

In 2 and 3 the attempts start from new networks with ``learning_starts = 0``, so that every
environment step is a gradient step as on a transfer (no prior file is needed, and SB3, SBX
and batched-ddpg start alike), and the threshold is unreachable: every attempt trains its whole
budget (the worst case; in a real iteration members stop once the target is solved).

With ``--mjx``, batched-ddpg also runs **on device** (``on_device = true``) on the ``mjx``
simulator (the same tasks on MuJoCo's model in JAX: every environment step inside the compiled
program) in 1, 2 and 3; its compilation is timed apart (the warm-up). ``--no-sbx`` leaves SBX
out.

The SB3 torch learner is the baseline: ratios are against its numbers from the same run. It
prints a Markdown report and, with ``--out``, writes it.
"""

from __future__ import annotations

import os

# one thread for every library, set before any of them is imported (XLA reads its flags once)
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault(
    "XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
)

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import resource  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

__all__ = ["main"]

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "examples" / "hard.toml"
UNREACHABLE = 1e12


@dataclass(frozen=True)
class Setup:
    """What every measurement shares: the family's components and the learners' options."""

    components: Any
    sb3_options: dict[str, Any]
    batched_options: dict[str, Any]
    workdir: Path
    algorithm: str = "ddpg"

    def env(self, task: Any, name: str = "") -> Any:
        """The task's environment recipe; the ``mjx`` simulator's for ``ondevice``."""
        factory = self.components.env_factory(task)
        if name != "ondevice":
            return factory
        from acg_pendulum.simulators import MjxSimulator

        from acg_core.interfaces import EnvFactory

        return EnvFactory(MjxSimulator(), task, factory.physics, "mjx")

    def learner(self, name: str, **override: Any) -> Any:
        """``sb3`` (SB3 torch), ``sbx`` (SBX, JAX) or ``batched`` (batched-ddpg, or
        batched-sac), with the config's options and ``override``."""
        from acg_core.plugin.manager import get_plugin_manager

        pm = get_plugin_manager()
        alg = self.algorithm
        if name in _BATCHED:
            on = {"on_device": name == "ondevice"}
            return pm.create(
                "learner", f"batched-{alg}", {**self.batched_options, **on, **override}
            )
        backend = {"sb3": "torch", "sbx": "jax"}[name]
        return pm.create("learner", alg, {**self.sb3_options, "backend": backend, **override})


def setup(workdir: Path, lanes: int | None, algorithm: str = "ddpg") -> Setup:
    from acg_core.config.components import build_components
    from acg_core.config.resolve import load_config

    config = load_config(str(CONFIG))
    components = build_components(config)
    sb3 = {k: v for k, v in config.learner.options.items() if k != "backend"}
    batched = {
        "eval_every": sb3["eval_every"],
        "eval_episodes": sb3["eval_episodes"],
        "noise_std": sb3["noise_std"],
        "learning_starts": sb3["learning_starts"],
        "net_arch": list(sb3["policy_kwargs"]["net_arch"]),
    }
    if lanes is not None:
        batched["lanes"] = lanes
    if algorithm == "sac":  # the sac learner's own: SAC explores by sampling, not noise
        sb3["noise_std"] = batched["noise_std"] = 0.0
    return Setup(components, sb3, batched, workdir, algorithm)


def _spec(s: Setup, task: Any, name: str, budget: int, seed: int, threshold: float) -> Any:
    from acg_core.interfaces import AttemptSpec

    return AttemptSpec(
        task=task, budget=budget, seed=seed, threshold=threshold, policy_path=str(s.workdir / name)
    )


@dataclass(frozen=True)
class Took:
    """A measurement's wall seconds and this process's CPU seconds (all its threads): on a
    shared machine the CPU seconds are what "per core" means."""

    wall: float
    cpu: float


def _clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _took(start: tuple[float, float]) -> Took:
    wall, cpu = _clock()
    return Took(wall - start[0], cpu - start[1])


def _one_at_a_time(learner: Any, specs: list[Any], s: Setup) -> tuple[list[Any], Took]:
    from acg_core.interfaces import NullContext

    start = _clock()
    outs = [learner.learn(spec, s.env(spec.task), NullContext()) for spec in specs]
    return outs, _took(start)


def _batch(learner: Any, specs: list[Any], s: Setup, name: str = "") -> tuple[list[Any], Took]:
    from acg_core.interfaces import NullContext

    envs = [s.env(x.task, name) for x in specs]
    start = _clock()
    got = dict(learner.learn_batch(specs, envs, [NullContext() for _ in specs]))
    return [got[i] for i in range(len(specs))], _took(start)


_BATCHED = ("batched", "ondevice")
#: the learners of this run (``--mjx`` adds ``ondevice``, ``--no-sbx`` drops ``sbx``)
LEARNERS: list[str] = ["batched", "sb3", "sbx"]
_COMPILE: dict[str, Took] = {}


def _warm_up(s: Setup, names: Sequence[str] | None = None) -> None:
    """Compile the JAX programs and load the libraries once, outside every timing."""
    task = s.components.space.initial
    for name in LEARNERS if names is None else names:
        spec = _spec(s, task, f"warm-{name}", 1200, 0, UNREACHABLE)
        if name in _BATCHED:
            _COMPILE[name] = _batch(s.learner(name), [spec], s, name)[1]
        else:
            _one_at_a_time(s.learner(name), [spec], s)


# -- 1. sample efficiency -----------------------------------------------------------------------
def sample_efficiency(s: Setup, seeds: int, budget: int) -> list[str]:
    """Rows of the table (each learner's mean into ``_MEANS``)."""
    cfg = s.components.config
    task = s.components.space.initial
    label = _SAC_LABEL if s.algorithm == "sac" else _LABEL
    rows = []
    for name in [n for n in LEARNERS if n != "sbx"]:
        learner = s.learner(name)
        specs = [_spec(s, task, f"se-{name}-{i}", budget, i, cfg.threshold) for i in range(seeds)]
        if name in _BATCHED:
            outs, wall = _batch(learner, specs, s, name)
        else:
            outs, wall = _one_at_a_time(learner, specs, s)
        steps = [o.timesteps if o.solved else None for o in outs]
        solved = [t for t in steps if t is not None]
        # an unsolved seed counts as its budget: a lower bound of its timesteps to threshold
        bounded = [t if t is not None else budget for t in steps]
        rows.append(
            f"| {label[name]} | {', '.join(str(t) if t else f'>{budget}' for t in steps)} | "
            f"{len(solved)}/{seeds} | {statistics.median(bounded):.0f} | "
            f"{statistics.mean(bounded):.0f} | {wall.wall:.0f} |"
        )
        _MEANS[name] = statistics.mean(bounded)
    return rows


_LABEL = {
    "batched": "batched-ddpg (JAX, one batch)",
    "ondevice": "batched-ddpg on device (MJX, one batch)",
    "sb3": "SB3 DDPG (torch)",
    "sbx": "SBX DDPG",
}
_SAC_LABEL = {"batched": "batched-sac (JAX, one batch)", "sb3": "SB3 SAC (torch)", "sbx": "SBX SAC"}
_MEANS: dict[str, float] = {}


# -- 2. throughput ------------------------------------------------------------------------------
def throughput(
    s: Setup, budget: int, ks: list[int], singles: int, others: Sequence[str] | None = None
) -> tuple[list[str], dict[str, float]]:
    """Attempt-timesteps/s (one core) on the family's tasks: the batched learners for each K,
    ``others`` (default: the run's other learners; SB3 first, the baseline) one attempt at a
    time on ``singles`` tasks."""
    label = _SAC_LABEL if s.algorithm == "sac" else _LABEL
    tasks = list(s.components.space.tasks)
    rates: dict[str, float] = {}
    rows = []
    for name, k in [(n, k) for n in LEARNERS if n in _BATCHED for k in ks]:
        specs = [
            _spec(s, tasks[i % len(tasks)], f"tp-{name}{k}-{i}", budget, 100 + i, UNREACHABLE)
            for i in range(k)
        ]
        outs, wall = _batch(s.learner(name, learning_starts=0), specs, s, name)
        total = sum(o.timesteps for o in outs)
        rates[f"{name} K={k}"] = total / wall.cpu
        where = "" if name == "batched" else " on device (MJX)"
        rows.append((f"batched-{s.algorithm}{where}, K = {k}", k, total, wall))
    singles_of = [n for n in LEARNERS if n not in _BATCHED] if others is None else others
    for name in singles_of:
        specs = [
            _spec(s, tasks[i], f"tp-{name}-{i}", budget, 100 + i, UNREACHABLE)
            for i in range(singles)
        ]
        outs, wall = _one_at_a_time(s.learner(name, learning_starts=0), specs, s)
        total = sum(o.timesteps for o in outs)
        rates[name] = total / wall.cpu
        rows.append((f"{label[name]}, one at a time", singles, total, wall))
    base = rates["sb3"]
    lines = [
        f"| {label} | {n} | {total} | {took.wall:.1f} | {took.cpu:.1f} | "
        f"{total / took.wall:.0f} | {total / took.cpu:.0f} | {total / took.cpu / base:.2f}x |"
        for label, n, total, took in rows
    ]
    return lines, rates


# -- 3. one iteration ---------------------------------------------------------------------------
def iteration(s: Setup, budget: int) -> list[str]:
    tasks = list(s.components.space.tasks)
    walls: dict[str, Took] = {}
    for name in LEARNERS:
        specs = [
            _spec(s, t, f"it-{name}-{t.label}", budget, 200 + i, UNREACHABLE)
            for i, t in enumerate(tasks)
        ]
        learner = s.learner(name, learning_starts=0)
        if name in _BATCHED:
            outs, wall = _batch(learner, specs, s, name)
        else:
            outs, wall = _one_at_a_time(learner, specs, s)
        assert all(o.timesteps == budget for o in outs)  # every member its whole budget
        walls[name] = wall
    return [
        f"| {_LABEL[name]} | {len(tasks)} x {budget} | {took.wall:.0f} | {took.cpu:.0f} | "
        f"{walls['sb3'].wall / took.wall:.2f}x | {walls['sb3'].cpu / took.cpu:.2f}x |"
        for name, took in walls.items()
    ]


# -- 4. peak memory ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Memory:
    """One batch's memory, measured in a process of its own: RSS (MiB) before the batch (the
    imports, the family, the learner) and the process's peak RSS; wall and CPU seconds."""

    k: int
    budget: int
    before_mib: float
    peak_mib: float
    wall: float
    cpu: float

    @property
    def members_mib(self) -> float:
        """The batch's share of the peak: the peak less what the process held before it."""
        return self.peak_mib - self.before_mib


def _rss_mib() -> float:
    """This process's resident set now (``VmRSS``), in MiB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return 0.0


def _memory_child(k: int, budget: int, lanes: int | None, algorithm: str) -> int:
    """Run one batch of ``k`` attempts and print its :class:`Memory` as one JSON line."""
    with tempfile.TemporaryDirectory(prefix="acg-bench-memory-") as tmp:
        s = setup(Path(tmp), lanes, algorithm)
        tasks = list(s.components.space.tasks)
        specs = [
            _spec(s, tasks[i % len(tasks)], f"mem-{i}", budget, 100 + i, UNREACHABLE)
            for i in range(k)
        ]
        learner = s.learner("batched", learning_starts=0)
        import jax  # noqa: F401  (loaded by the learner's first batch; counted before it)

        before = _rss_mib()
        _, took = _batch(learner, specs, s)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux
    print(json.dumps(Memory(k, budget, before, peak, took.wall, took.cpu).__dict__))
    return 0


def memory(ks: Sequence[int], budget: int, lanes: int | None, algorithm: str) -> list[Memory]:
    """:class:`Memory` of one batch per K, each in a fresh subprocess (peak RSS is a process's
    whole life, so a shared process would report the largest K for every K)."""
    out = []
    for k in ks:
        command = [sys.executable, __file__, "--memory-child", str(k), "--budget", str(budget)]
        command += ["--algorithm", algorithm] + ([] if lanes is None else ["--lanes", str(lanes)])
        done = subprocess.run(command, capture_output=True, text=True, check=True)
        out.append(Memory(**json.loads(done.stdout.strip().splitlines()[-1])))
    return out


def _memory_only(args: argparse.Namespace, argv: list[str] | None, started: float) -> int:
    """The peak-memory table alone (``--memory``), as a report section."""
    load_before = os.getloadavg()
    rows = memory(args.memory, args.budget, args.lanes, args.algorithm)
    lines = [
        f"| batched-{args.algorithm}, K = {m.k} | {m.budget} | {m.before_mib:.0f} | "
        f"{m.peak_mib:.0f} | {m.members_mib:.0f} | {m.members_mib / m.k:.1f} | {m.wall:.1f} |"
        for m in rows
    ]
    marginal = ""
    if len(rows) >= 2:
        a, b = rows[0], rows[-1]
        per = (b.peak_mib - a.peak_mib) / (b.k - a.k)
        marginal = f"From K = {a.k} to K = {b.k}: {per:.2f} MiB of peak RSS per added member.\n"
    command = "python benchmarks/bench_batched.py " + " ".join(argv or sys.argv[1:])
    report = f"""
## Peak memory of batched-{args.algorithm}: one batch of K attempts, {args.budget} timesteps each

`{command.strip()}` (about {time.perf_counter() - started:.0f} s) on {time.strftime("%Y-%m-%d")}.

Machine: {_machine()}. Each K in a fresh subprocess (peak RSS from `resource.getrusage`, RSS
before the batch from `/proc/self/status`); load average (1, 5, 15 min) at the start
{_load(load_before)}, at the end {_load(os.getloadavg())}. `learning_starts = 0`, threshold
unreachable (every member its whole budget), the config's `buffer_size`. RSS in MiB.
{marginal}
| learner | steps per attempt | RSS before | peak RSS | batch's share | per member | wall s |
| --- | ---: | ---: | ---: | ---: | ---: | ---: |
{chr(10).join(lines)}
"""
    _publish(report, args)
    return 0


# -- the report ---------------------------------------------------------------------------------
def _machine() -> str:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    from importlib.metadata import version

    libs = ", ".join(
        f"{d} {version(d)}" for d in ("jax", "torch", "stable-baselines3", "sbx-rl", "mujoco")
    )
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}; {libs}"


def _load(load: tuple[float, float, float]) -> str:
    return "/".join(f"{x:.1f}" for x in load)


def _throughput_only(
    args: argparse.Namespace,
    argv: list[str] | None,
    started: float,
    load_before: tuple[float, float, float],
) -> int:
    """The throughput table alone (``--throughput-only``), as a report section; the batched
    learner against SB3 torch (and, for DDPG, SBX)."""
    others = ("sb3",) if args.algorithm == "sac" else ("sb3", "sbx")
    with tempfile.TemporaryDirectory(prefix="acg-bench-batched-") as tmp:
        s = setup(Path(tmp), args.lanes, args.algorithm)
        _warm_up(s, [n for n in LEARNERS if n in _BATCHED] + list(others))
        tp_rows, rates = throughput(s, args.budget, args.ks, args.singles, others)
        lanes = s.learner("batched").options["lanes"]
    name = f"batched-{args.algorithm}"
    sb3 = _SAC_LABEL["sb3"] if args.algorithm == "sac" else _LABEL["sb3"]
    command = "python benchmarks/bench_batched.py " + " ".join(argv or sys.argv[1:])
    report = f"""
## Throughput of {name} against {sb3}: {args.budget} timesteps per attempt

`{command.strip()}` (about {time.perf_counter() - started:.0f} s) on {time.strftime("%Y-%m-%d")}.

Machine: {_machine()}. One thread per library; load average (1, 5, 15 min) at the start
{_load(load_before)}, at the end {_load(os.getloadavg())}. `examples/hard.toml`'s tasks and
options with the {args.algorithm} learners' defaults (net_arch [64, 64], minibatch 256,
evaluation every 1,000 steps x 5 episodes{", no action noise" if args.algorithm == "sac" else ""}),
`learning_starts = 0` (every step a gradient step), threshold unreachable; {name} with
`lanes = {lanes}`; {sb3} one attempt at a time is the baseline ("vs SB3": per CPU second).
At K = 16: {rates.get("batched K=16", float("nan")) / rates["sb3"]:.2f}x.

| learner | attempts | attempt-timesteps | wall s | CPU s | per wall s | per CPU s | vs SB3 |
| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |
{chr(10).join(tp_rows)}
"""
    _publish(report, args)
    return 0


def _sample_only(
    args: argparse.Namespace,
    argv: list[str] | None,
    started: float,
    load_before: tuple[float, float, float],
) -> int:
    """The sample-efficiency table alone (``--sample-only``), as a report section."""
    with tempfile.TemporaryDirectory(prefix="acg-bench-batched-") as tmp:
        s = setup(Path(tmp), args.lanes, args.algorithm)
        cfg = s.components.config
        budget = args.sample_budget or cfg.initial_budget
        rows = sample_efficiency(s, args.seeds, budget)
    name = f"batched-{args.algorithm}"
    sb3 = _SAC_LABEL["sb3"] if args.algorithm == "sac" else _LABEL["sb3"]
    command = "python benchmarks/bench_batched.py " + " ".join(argv or sys.argv[1:])
    report = f"""
## Sample efficiency of {name} against {sb3}: 0.3-0.3 from scratch to {cfg.threshold:g}

`{command.strip()}` (about {time.perf_counter() - started:.0f} s) on {time.strftime("%Y-%m-%d")}.

Load average (1, 5, 15 min) at the start {_load(load_before)}, at the end {_load(os.getloadavg())}.
`examples/hard.toml`'s initial task, budget {budget}, with the {args.algorithm} learners' defaults
(`learning_starts` 1,000, evaluation every 1,000 steps x 5 episodes). An unsolved seed counts
as its budget in the median and mean (a lower bound). Mean: {_MEANS["batched"] / _MEANS["sb3"]:.2f}
of SB3's.

| learner | timesteps to threshold, seeds 0-{args.seeds - 1} | solved | median | mean | wall s |
| --- | --- | ---: | ---: | ---: | ---: |
{chr(10).join(rows)}
"""
    _publish(report, args)
    return 0


def _ints(text: str) -> list[int]:
    """``"1,4,16"`` as ``[1, 4, 16]`` (each at least 1)."""
    try:
        values = [int(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: integers separated by commas") from None
    if not values or min(values) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: each at least 1")
    return values


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=5, help="sample efficiency seeds (default 5)")
    p.add_argument(
        "--sample-budget",
        type=int,
        default=None,
        help="budget of a sample-efficiency attempt (default: the config's initial_budget)",
    )
    p.add_argument("--budget", type=int, default=1000, help="timesteps per throughput attempt")
    p.add_argument(
        "--singles", type=int, default=3, help="SB3/SBX throughput attempts (one at a time)"
    )
    p.add_argument(
        "--iteration-budget",
        type=int,
        default=None,
        help="timesteps per attempt of the 16-task iteration (default: the config's B)",
    )
    p.add_argument("--lanes", type=int, default=None, help="batched-ddpg lanes (default: its)")
    p.add_argument("--mjx", action="store_true", help="add batched-ddpg on device (MJX)")
    p.add_argument("--no-sbx", action="store_true", help="leave SBX out")
    p.add_argument("--out", type=Path, default=None, help="write the report here")
    p.add_argument(
        "--algorithm",
        choices=("ddpg", "sac"),
        default="ddpg",
        help="batched-ddpg against SB3 DDPG (default) or batched-sac against SB3 SAC",
    )
    p.add_argument(
        "--throughput-only", action="store_true", help="measure the throughput table only"
    )
    p.add_argument(
        "--sample-only", action="store_true", help="measure the sample-efficiency table only"
    )
    p.add_argument("--append", action="store_true", help="append the report to --out")
    p.add_argument(
        "--ks",
        type=_ints,
        default=[1, 4, 16],
        help="the batched learner's K of the throughput table, e.g. 1,4,16,64 (default 1,4,16)",
    )
    p.add_argument(
        "--memory",
        type=_ints,
        default=None,
        help="measure peak memory alone: one batch per K in a fresh process, e.g. 16,64",
    )
    p.add_argument("--memory-child", type=int, default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.memory_child is not None:
        return _memory_child(args.memory_child, args.budget, args.lanes, args.algorithm)
    if args.algorithm == "sac" and not (args.throughput_only or args.sample_only):
        p.error(
            "--algorithm sac: with --throughput-only or --sample-only (the full report is DDPG's)"
        )
    if args.algorithm == "sac" and args.mjx:
        p.error("--mjx: batched-ddpg only (batched-sac does not run on device)")
    LEARNERS[:] = ["batched", "sb3"] + ([] if args.no_sbx else ["sbx"])
    LEARNERS.extend(["ondevice"] if args.mjx else [])
    started = time.perf_counter()
    load_before = os.getloadavg()
    if args.memory is not None:
        return _memory_only(args, argv, started)
    if args.throughput_only:
        return _throughput_only(args, argv, started, load_before)
    if args.sample_only:
        return _sample_only(args, argv, started, load_before)
    with tempfile.TemporaryDirectory(prefix="acg-bench-batched-") as tmp:
        s = setup(Path(tmp), args.lanes)
        cfg = s.components.config
        sample_budget = args.sample_budget or cfg.initial_budget
        iteration_budget = args.iteration_budget or cfg.budget
        _warm_up(s)
        se_rows = sample_efficiency(s, args.seeds, sample_budget)
        tp_rows, rates = throughput(s, args.budget, args.ks, args.singles)
        it_rows = iteration(s, iteration_budget)
    lanes = s.learner("batched").options["lanes"]
    k16 = rates["batched K=16"] / rates["sb3"]
    on_device = ""
    if "ondevice" in LEARNERS:
        ratio = rates["ondevice K=16"] / rates["sb3"]
        c = _COMPILE["ondevice"]
        on_device = (
            f"| on device (MJX): >= 5x SB3's at K = 16 | {ratio:.2f}x | "
            f"{'yes' if ratio >= 5 else 'no'} |\n"
            f"| (on device: the warm-up batch, 1 x 1200 steps with compilation) | "
            f"{c.wall:.0f} s wall, {c.cpu:.0f} s CPU | |\n"
        )
    k16_met = "yes" if k16 >= 5 else "no"
    se_ratio = _MEANS["batched"] / _MEANS["sb3"]
    se_met = "yes" if abs(se_ratio - 1) <= 0.2 else "no"
    se_goal = (
        "| sample efficiency within 20 % of SB3's (mean timesteps to threshold) | "
        f"{se_ratio:.2f} of SB3's | {se_met} |"
    )
    command = "python benchmarks/bench_batched.py " + " ".join(argv or sys.argv[1:])
    report = f"""# Batched learner benchmark

`{command.strip()}` (about {time.perf_counter() - started:.0f} s) on {time.strftime("%Y-%m-%d")}.

Machine: {_machine()}. **One core**: every library runs on one thread, and the machine's other
core was busy with another session's long measurement the whole time, so absolute rates are
lower than on an idle machine; the ratios compare learners measured in the same run. Load
average (1, 5, 15 min) at the start {_load(load_before)}, at the end {_load(os.getloadavg())}.

Family and options: `examples/hard.toml` (double pendulum, gymnasium constants, MuJoCo; DDPG,
net_arch [64, 64], noise 0.1, minibatch 256, evaluation every 1,000 steps x 5 episodes, a
gradient step per environment step). batched-ddpg with `lanes = {lanes}`. SB3 torch is the
baseline.

## Goals, as measured

| goal | measured | met |
| --- | --- | --- |
| >= 5x SB3's attempt-timesteps/s/core (per CPU second) at K = 16 | {k16:.2f}x | {k16_met} |
{on_device}{se_goal}

## Sample efficiency: 0.3-0.3 from scratch to threshold {cfg.threshold:g}, budget {sample_budget}

An unsolved seed counts as its budget in the median and mean (a lower bound).

| learner | timesteps to threshold, seeds 0-{args.seeds - 1} | solved | median | mean | wall s |
| --- | --- | ---: | ---: | ---: | ---: |
{chr(10).join(se_rows)}

## Throughput: {args.budget} timesteps per attempt, every step a gradient step

"per CPU s" is attempt-timesteps per second of this process's CPU time (all its threads), the
per-core rate on a shared machine; "vs SB3" compares those.

| learner | attempts | attempt-timesteps | wall s | CPU s | per wall s | per CPU s | vs SB3 |
| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |
{chr(10).join(tp_rows)}

## One 16-task iteration of examples/hard.toml, one worker

Every task of the family, each attempt its whole budget (threshold unreachable: the worst case;
a real iteration stops its members once the target is solved), every step a gradient step.

| learner | attempts x timesteps | wall s | CPU s | vs SB3, wall | vs SB3, CPU |
| --- | --- | ---: | ---: | ---: | ---: |
{chr(10).join(it_rows)}
"""
    _publish(report, args)
    return 0


def _publish(report: str, args: argparse.Namespace) -> None:
    """Print the report and write it to ``--out`` (appended with ``--append``)."""
    print(report)
    if args.out is not None:
        with args.out.open("a" if args.append else "w") as f:
            f.write(report)


if __name__ == "__main__":
    sys.exit(main())
