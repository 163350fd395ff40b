"""Probe a task family before a study: how hard is direct transfer, and via which tasks?

This is how ``examples/hard.toml`` was chosen (docs/results.md). For one seed it learns the
config's initial task from scratch (within ``initial_budget``) and then attempts each task given
on the command line by transfer within ``budget`` -- from that prior, or, with ``--via TASK``,
from a policy first transferred to ``TASK``. It uses the config's components exactly as
``acg plan`` does (``acg_core.config.components.build_components``), through the public learner
interface, without a run store: nothing here is resumable, it is a quick look.

    python examples/probe_transfer.py examples/hard.toml --seed 0 1.5-1.5 1.1-1.1
    python examples/probe_transfer.py examples/hard.toml --seed 0 --via 1.1-1.1 1.5-1.5

With ``--continue RUN_DIR --budget N`` it instead re-runs, with budget ``N``, the attempts a
study or ``acg plan``/``acg baseline direct`` run made on the given tasks from π₀ (iteration 1:
the same seed, the same π₀ file): how far past B direct transfer would have needed. Training is
deterministic for a seed, so the continued curve repeats the stored one up to the old budget;
each line says whether it did (``same_curve_to_budget``).

    python examples/probe_transfer.py examples/hard.toml 1.5-1.5 \
        --continue runs/hard-study/seed-2 --budget 30000

Tasks are written as ``acg`` labels, the values of the space's dimensions in order joined by
``-`` (``1.1-1.5`` = length1 1.1, length2 1.5). One JSON line per attempt goes to stdout.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from acg_core.config.components import build_components
from acg_core.config.resolve import load_config
from acg_core.errors import AcgError, OptionError
from acg_core.interfaces import AttemptOutcome, AttemptSpec, NullContext
from acg_core.seeding import derive_seed
from acg_core.storage.directory import RunDirectory
from acg_core.storage.store import RunStore
from acg_core.task import Task


def _task(label: str, names: list[str]) -> Task:
    """The task ``label`` names, or :class:`OptionError`."""
    values = label.split("-")
    accepted = f"{len(names)} numbers ({', '.join(names)}) joined by '-'"
    if len(values) != len(names):
        raise OptionError("not a task label", key="task", value=label, accepted=accepted)
    try:
        return Task.of({name: float(v) for name, v in zip(names, values, strict=True)})
    except ValueError:
        raise OptionError("not a task label", key="task", value=label, accepted=accepted) from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("config")
    parser.add_argument("tasks", nargs="+", help="tasks to attempt by transfer, e.g. 1.5-1.5")
    parser.add_argument("--seed", type=int, default=0, help="probe seed (default 0)")
    parser.add_argument("--via", help="first transfer to this task, then from it to the tasks")
    parser.add_argument("--out", help="folder for the policies (default: a temporary one)")
    parser.add_argument(
        "--continue",
        dest="run_dir",
        metavar="RUN_DIR",
        help="re-run RUN_DIR's attempts from π₀ on the tasks, with --budget",
    )
    parser.add_argument("--budget", type=int, help="the budget of the attempts (default: B)")
    args = parser.parse_args(argv)
    try:
        components = build_components(load_config(args.config))
        names = [d.name for d in components.space.dimensions]
        probes = [_task(label, names) for label in args.tasks]
        via = None if args.via is None else _task(args.via, names)
        for task in [*probes, *([via] if via else [])]:
            components.parametriser.validate(task)
        if args.budget is not None and args.budget <= 0:
            raise OptionError(
                "must be a positive integer",
                key="--budget",
                value=args.budget,
                accepted="an integer > 0 (timesteps)",
            )
        stored = _stored_attempts(args.run_dir, probes, components) if args.run_dir else None
    except AcgError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    config, space = components.config, components.space
    budget = args.budget or config.budget
    folder = Path(args.out or tempfile.mkdtemp(prefix="acg-probe-"))
    folder.mkdir(parents=True, exist_ok=True)

    if stored is not None:
        for old in stored:
            spec = AttemptSpec(
                task=old.task,
                budget=budget,
                seed=old.seed,
                threshold=config.threshold,
                policy_path=str(folder / f"continued-{old.label}"),
                prior_policy=str(RunDirectory(args.run_dir).file(old.prior_policy))
                if old.prior_policy
                else None,
                prior_task=old.prior,
            )
            start = time.perf_counter()
            outcome = components.learner.learn(
                spec, components.env_factory(old.task), NullContext()
            )
            prefix = tuple((t, r) for t, r in outcome.curve if t <= old.budget)
            expected = tuple((t, r) for t, r in old.curve if t <= min(old.budget, budget))
            print(
                json.dumps(
                    {
                        "run": args.run_dir,
                        "task": old.label,
                        "prior": old.prior.label,
                        "seed": old.seed,
                        "stored": {
                            "method": old.method,
                            "budget": old.budget,
                            "solved": old.solved,
                            "timesteps": old.timesteps,
                        },
                        "solved": outcome.solved,
                        "timesteps": outcome.timesteps,
                        "budget": budget,
                        "same_curve_to_budget": all(
                            a[0] == b[0] and abs(a[1] - b[1]) <= 1e-6 * max(1.0, abs(b[1]))
                            for a, b in zip(prefix, expected, strict=False)
                        )
                        and len(prefix) >= len(expected),
                        "wall_s": round(time.perf_counter() - start, 1),
                    }
                ),
                flush=True,
            )
        return 0

    def attempt(
        task: Task, budget: int, prior: tuple[Task, AttemptOutcome] | None, tag: str
    ) -> AttemptOutcome:
        spec = AttemptSpec(
            task=task,
            budget=budget,
            seed=derive_seed(args.seed, "probe", tag, task.label),
            threshold=config.threshold,
            policy_path=str(folder / f"{tag}-{task.label}"),
            prior_policy=None if prior is None else prior[1].policy,
            prior_task=None if prior is None else prior[0],
        )
        start = time.perf_counter()
        outcome = components.learner.learn(spec, components.env_factory(task), NullContext())
        print(
            json.dumps(
                {
                    "seed": args.seed,
                    "task": task.label,
                    "prior": "scratch" if prior is None else prior[0].label,
                    "solved": outcome.solved,
                    "timesteps": outcome.timesteps,
                    "budget": budget,
                    "best_return": max((r for _, r in outcome.curve), default=None),
                    "wall_s": round(time.perf_counter() - start, 1),
                }
            ),
            flush=True,
        )
        return outcome

    initial = space.initial
    prior = (initial, attempt(initial, config.initial_budget, None, "initial"))
    if not prior[1].solved:
        return 1
    if via is not None:
        prior = (via, attempt(via, config.budget, prior, "via"))
        if not prior[1].solved:
            return 1
    for task in probes:
        attempt(task, budget, prior, "probe")
    return 0


def _stored_attempts(run_dir: str, tasks: list[Task], components) -> list:
    """The attempts ``run_dir`` made on ``tasks`` from π₀ (iteration 1), one per task."""
    store = RunStore.read_only(run_dir)
    try:
        if (
            store.fingerprint
            != components.config.with_overrides(
                seed=json.loads(store.meta("config") or "{}")
                .get("run", {})
                .get("seed", components.config.seed)
            ).fingerprint()
        ):
            raise OptionError(
                "was made with another configuration",
                key="--continue",
                value=run_dir,
                accepted=f"a run directory of {components.config.path}",
            )
        from_pi0 = [
            a
            for a in store.attempts()
            if a.iteration == 1
            and not a.cancelled
            and not a.error
            and a.prior == components.space.initial
        ]
        found = []
        for task in tasks:
            rows = [a for a in from_pi0 if a.task == task]
            if not rows:
                raise OptionError(
                    "has no attempt from π₀ on this task",
                    key="--continue",
                    value=f"{run_dir} ({task.label})",
                    accepted="a run directory with a direct baseline or a plan",
                )
            found.append(rows[0])
        return found
    finally:
        store.close()


if __name__ == "__main__":
    sys.exit(main())
