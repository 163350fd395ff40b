"""Learner benchmark: framework overhead, backend speed against a FLOP bound, sample efficiency.

One command (``python benchmarks/bench_learner.py``, ``--help`` for sizes) measures, on the
pendulum family's initial task (``acg/DoubleInvertedPendulum-v0``, L1 = L2 = 0.3, MuJoCo,
``--preset gymnasium`` by default):

1. **overhead** -- env steps/s of an ``acg`` attempt (``Learner.learn``, evaluation disabled)
   against plain SB3/SBX ``model.learn()`` on the same model, env and step count; each pair
   is run alternately ``--repeats`` times and the best of each kept;
2. **speed** -- steps/s of torch and JAX for DDPG/TD3/SAC at the default network [64, 64] and at
   SB3's default size, against a FLOP bound: the arithmetic of one gradient step (counted
   from the layer sizes, :func:`flops_per_step`) at this CPU's measured single-thread matmul
   rate;
3. **sample efficiency** -- timesteps to the threshold from scratch, per seed, with each
   algorithm's shipped defaults.

It prints a Markdown report and, with ``--out``, writes it to a file
(``docs/results/bench_learner.md``). Runs are single-threaded (the learners' default).
"""

from __future__ import annotations

import argparse
import itertools
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

__all__ = ["flops_per_step", "main", "matmul_gflops"]

OBS, ACT, BATCH = 8, 1, 256
SB3_DEFAULT_ARCH = {"ddpg": [400, 300], "td3": [400, 300], "sac": [256, 256]}


def _mlp_flops(sizes: list[int]) -> int:
    """Forward FLOPs per sample of an MLP (2 per multiply-add)."""
    return sum(2 * a * b for a, b in itertools.pairwise(sizes))


def flops_per_step(algorithm: str, arch: list[int], batch: int = BATCH) -> float:
    """Arithmetic of one gradient step (one environment step at train_freq = gradient_steps = 1).

    A backward pass costs about twice its forward. With ``fa``/``fq`` the actor's/critic's
    forward FLOPs per sample: DDPG critic update ``fa + 4 fq`` (target actor and critic forward,
    critic forward and backward), actor update ``3 fa + 3 fq``; TD3 has two critics and updates
    the actor every second step; SAC has two critics, its actor outputs mean and log-std and
    its actor loss back-propagates through both critics. This counts torch's work, which also
    computes the critic's (unused) parameter gradients in the actor update; JAX skips them, so
    its arithmetic is about one critic forward pass smaller.
    """
    fa = _mlp_flops([OBS, *arch, ACT * (2 if algorithm == "sac" else 1)])
    fq = _mlp_flops([OBS + ACT, *arch, 1])
    per_sample = {
        "ddpg": (fa + 4 * fq) + (3 * fa + 3 * fq),
        "td3": (fa + 8 * fq) + (3 * fa + 3 * fq) / 2,
        "sac": (fa + 8 * fq) + (3 * fa + 6 * fq),
    }[algorithm]
    return float(per_sample * batch)


def matmul_gflops(seconds: float = 1.0, size: int = 1024) -> dict[str, float]:
    """This CPU's single-thread float32 matmul rate in GFLOP/s, the best of three timings of a
    ``size``-cubed product in torch and (when installed) in JAX: the arithmetic ceiling the
    FLOP bound divides by. Small products (a 256 x 64 batch through a 64-unit layer) run
    well below it, which is why the small network is far from its bound."""
    import torch

    torch.set_num_threads(1)
    rates: dict[str, float] = {}
    a, w = torch.randn(size, size), torch.randn(size, size)
    rates["torch"] = _best_rate(lambda: a @ w, size, seconds)
    from acg_sb3.backends import jax_available

    if jax_available():
        import jax
        import jax.numpy as jnp

        ja, jw = jnp.asarray(a.numpy()), jnp.asarray(w.numpy())
        product = jax.jit(lambda x, y: x @ y)
        rates["jax"] = _best_rate(lambda: product(ja, jw).block_until_ready(), size, seconds)
    return rates


def _best_rate(run: Any, size: int, seconds: float) -> float:
    run()
    best = 0.0
    for _ in range(3):
        n, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds / 3:
            run()
            n += 1
        best = max(best, 2 * size**3 * n / (time.perf_counter() - start) / 1e9)
    return best


PRESET = "gymnasium"  # set by --preset


def _factory(length1: float = 0.3, length2: float = 0.3) -> Any:
    from acg_pendulum import MujocoSimulator, PendulumParametriser

    from acg_core.interfaces import EnvFactory
    from acg_core.task import Task

    task = Task.of({"length1": length1, "length2": length2})
    return EnvFactory(MujocoSimulator(), task, PendulumParametriser(preset=PRESET).physics(task))


def _learner(algorithm: str, **options: Any) -> Any:
    from acg_sb3 import DDPGLearner, SACLearner, TD3Learner

    return {"ddpg": DDPGLearner, "td3": TD3Learner, "sac": SACLearner}[algorithm](**options)


def _spec(workdir: Path, name: str, budget: int, seed: int = 0, threshold: float = 1e12) -> Any:
    from acg_core.interfaces import AttemptSpec
    from acg_core.task import Task

    return AttemptSpec(
        task=Task.of({"length1": 0.3, "length2": 0.3}),
        budget=budget,
        seed=seed,
        threshold=threshold,
        policy_path=str(workdir / name),
    )


def plain_rate(learner: Any, steps: int, workdir: Path) -> float:
    """Steps/s of plain ``model.learn(steps)`` (model construction, training and saving timed,
    as an attempt does them)."""
    factory = _factory()
    start = time.perf_counter()
    env = factory()
    model = learner.build_model(_spec(workdir, "plain", steps), env)
    model.learn(total_timesteps=steps)
    model.save(str(workdir / "plain.zip"))
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def acg_rate(learner: Any, steps: int, workdir: Path) -> float:
    """Steps/s of an ``acg`` attempt of ``steps`` timesteps (the learner's own loop)."""
    from acg_core.interfaces import NullContext

    start = time.perf_counter()
    out = learner.learn(_spec(workdir, "acg", steps), _factory(), NullContext())
    assert out.timesteps == steps, out
    return steps / (time.perf_counter() - start)


def warm_up(learner: Any, workdir: Path) -> None:
    """One short untimed attempt with the same configuration: imports, JAX compilation and
    allocator warm-up are not what the timed runs measure."""
    from acg_sb3 import SB3Learner

    from acg_core.interfaces import NullContext

    options = {**learner.given, "learning_starts": 100}
    short = type(learner)(**options) if isinstance(learner, SB3Learner) else learner
    short.learn(_spec(workdir, "warm-up", 300), _factory(), NullContext())


def bench_overhead(
    algorithms: list[str], backends: list[str], steps: int, repeats: int, workdir: Path
) -> list[str]:
    rows = [
        "| algorithm | backend | plain SB3 learn() steps/s | acg attempt steps/s | overhead |",
        "| --- | --- | ---: | ---: | ---: |",
    ]
    for backend in backends:
        for algorithm in algorithms:
            # eval_every beyond the run: the overhead measured is the framework's, not evaluation
            learner = _learner(
                algorithm,
                backend=backend,
                eval_every=10 * steps,
                learning_starts=min(500, steps // 4),
            )
            plain, ours = [], []
            warm_up(learner, workdir)
            for _ in range(repeats):
                plain.append(plain_rate(learner, steps, workdir))
                ours.append(acg_rate(learner, steps, workdir))
            p, a = max(plain), max(ours)
            rows.append(
                f"| {algorithm} | {backend} | {p:.0f} | {a:.0f} | {100 * (p - a) / p:+.1f} % |"
            )
            print(rows[-1], flush=True)
    return rows


def callback_microseconds(steps: int = 200_000) -> float:
    """The attempt callback's own cost per training step, evaluation excluded (microseconds):
    the part of the overhead that the end-to-end comparison cannot resolve on a shared CPU."""
    from types import SimpleNamespace

    from acg_sb3.evaluation import make_callback

    from acg_core.interfaces import NullContext

    callback = make_callback(
        eval_env=None,
        budget=10 * steps,
        threshold=0.0,
        eval_every=10 * steps,
        eval_episodes=1,
        context=NullContext(),
    )
    callback.model = SimpleNamespace(num_timesteps=0, gradient_steps=1)
    start = time.perf_counter()
    local_vars = {"rewards": 0.0, "dones": [False], "infos": [{}]}
    for t in range(1, steps + 1):
        callback.model.num_timesteps = t
        callback.update_locals(local_vars)  # what SB3 calls on every step ...
        callback.on_step()  # ... then this

    return (time.perf_counter() - start) / steps * 1e6


def bench_speed(
    algorithms: list[str], backends: list[str], steps: int, gflops: float, workdir: Path
) -> list[str]:
    rows = [
        "| algorithm | backend | net_arch | train_freq | steps/s | FLOP bound steps/s | of bound |",
        "| --- | --- | --- | --- | ---: | ---: | ---: |",
    ]
    for algorithm in algorithms:
        for arch in ([64, 64], SB3_DEFAULT_ARCH[algorithm]):
            bound = gflops * 1e9 / flops_per_step(algorithm, arch)
            for backend in backends:
                freqs = [1] if backend == "torch" else [1, 8]
                for freq in freqs:
                    learner = _learner(
                        algorithm,
                        backend=backend,
                        eval_every=10 * steps,
                        learning_starts=min(500, steps // 4),
                        policy_kwargs={"net_arch": arch},
                        train_freq=freq,
                        gradient_steps=freq,
                    )
                    warm_up(learner, workdir)
                    rate = acg_rate(learner, steps, workdir)
                    rows.append(
                        f"| {algorithm} | {backend} | {arch} | {freq} | {rate:.0f} | "
                        f"{bound:.0f} | {100 * rate / bound:.0f} % |"
                    )
                    print(rows[-1], flush=True)
    return rows


def bench_samples(
    algorithms: list[str],
    backends: list[str],
    seeds: int,
    budget: int,
    threshold: float,
    workdir: Path,
) -> list[str]:
    from acg_core.interfaces import NullContext

    rows = [
        "| algorithm | backend | timesteps to threshold, per seed | solved | median "
        "| wall s (total) |",
        "| --- | --- | --- | ---: | ---: | ---: |",
    ]
    for backend in backends:
        for algorithm in algorithms:
            learner = _learner(algorithm, backend=backend)
            found, start = [], time.perf_counter()
            for seed in range(seeds):
                out = learner.learn(
                    _spec(workdir, f"se-{algorithm}-{seed}", budget, seed, threshold),
                    _factory(),
                    NullContext(),
                )
                found.append(out.timesteps if out.solved else None)
            solved = [t for t in found if t is not None]
            med = f"{statistics.median(solved):.0f}" if len(solved) == len(found) else f"> {budget}"
            cells = ", ".join(str(t) if t is not None else f"not in {budget}" for t in found)
            rows.append(
                f"| {algorithm} | {backend} | {cells} | {len(solved)}/{len(found)} | {med} | "
                f"{time.perf_counter() - start:.0f} |"
            )
            print(rows[-1], flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algorithms", default="ddpg,td3,sac")
    parser.add_argument("--backends", default="torch,jax")
    parser.add_argument("--overhead-steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--speed-steps", type=int, default=2000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--budget", type=int, default=20000)
    parser.add_argument("--threshold", type=float, default=9100.0)
    parser.add_argument("--sample-algorithms", default=None, help="default: --algorithms")
    parser.add_argument("--sample-backends", default="torch")
    parser.add_argument("--skip", default="", help="comma list of overhead,speed,samples")
    parser.add_argument("--preset", default="gymnasium", help="the pendulum's constants preset")
    parser.add_argument("--out", default=None, help="write the Markdown report here")
    args = parser.parse_args(argv)

    from acg_sb3.backends import jax_available, limit_threads

    global PRESET
    PRESET = args.preset

    limit_threads(1, "jax")
    limit_threads(1, "torch")
    algorithms = args.algorithms.split(",")
    backends = [b for b in args.backends.split(",") if b != "jax" or jax_available()]
    skip = set(filter(None, args.skip.split(",")))
    rates = matmul_gflops()
    gflops = max(rates.values())
    lines = [
        "# Learner benchmark\n",
        f"`python benchmarks/bench_learner.py "
        f"{' '.join(argv if argv is not None else sys.argv[1:])}`"
        f" on {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"one thread; task acg/DoubleInvertedPendulum-v0 0.3-0.3 (MuJoCo, preset "
        f"`{args.preset}`). Single-thread float32 1024^3 matmul, best of 3: "
        + ", ".join(f"{k} {v:.0f} GFLOP/s" for k, v in rates.items())
        + f"; the FLOP bound uses {gflops:.0f}.\n",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        if "overhead" not in skip:
            lines += [
                f"## Overhead ({args.overhead_steps} steps, best of {args.repeats})\n",
                *bench_overhead(algorithms, backends, args.overhead_steps, args.repeats, workdir),
                "",
                f"The attempt callback itself (reports, cancel checks, budget; evaluation "
                f"excluded) costs {callback_microseconds():.2f} µs per training step, "
                f"against 1e6/steps-per-second ≈ 2,000-5,000 µs per step above.\n",
            ]
        if "speed" not in skip:
            lines += [
                f"## Speed against the FLOP bound ({args.speed_steps} steps, batch {BATCH})\n",
                *bench_speed(algorithms, backends, args.speed_steps, gflops, workdir),
                "",
            ]
        if "samples" not in skip:
            sample_algos = (args.sample_algorithms or args.algorithms).split(",")
            sample_backends = [
                b for b in args.sample_backends.split(",") if b != "jax" or jax_available()
            ]
            lines += [
                f"## Sample efficiency (from scratch, threshold {args.threshold:g}, budget "
                f"{args.budget}, eval every 1000 steps x 5 episodes)\n",
                *bench_samples(
                    sample_algos, sample_backends, args.seeds, args.budget, args.threshold, workdir
                ),
                "",
            ]
    report = "\n".join(lines)
    print(report)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(report + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
