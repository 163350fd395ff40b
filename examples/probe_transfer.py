"""Probe a task family before a study: how hard is direct transfer, and via which tasks?

This is how ``examples/hard.toml`` was chosen (docs/results.md). For one seed it learns the
config's initial task from scratch (within ``initial_budget``) and then attempts each task given
on the command line by transfer within ``budget`` -- from that prior, or, with ``--via TASK``,
from a policy first transferred to ``TASK``. It uses the config's components exactly as
``acg plan`` does (``acg_core.components.build_components``), through the public learner
interface, without a run store: nothing here is resumable, it is a quick look.

    python examples/probe_transfer.py examples/hard.toml --seed 0 1.5-1.5 1.1-1.1
    python examples/probe_transfer.py examples/hard.toml --seed 0 --via 1.1-1.1 1.5-1.5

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

from acg_core.components import build_components
from acg_core.config import load_config
from acg_core.errors import AcgError, OptionError
from acg_core.interfaces import AttemptOutcome, AttemptSpec, NullContext
from acg_core.seeding import derive_seed
from acg_core.task import Task


def _task(label: str, names: list[str]) -> Task:
    """The task ``label`` names, or :class:`OptionError`."""
    values = label.split("-")
    accepted = f"{len(names)} numbers ({', '.join(names)}) joined by '-'"
    if len(values) != len(names):
        raise OptionError("not a task label", key="task", value=label, accepted=accepted)
    try:
        return Task.of({name: float(v) for name, v in zip(names, values)})
    except ValueError:
        raise OptionError("not a task label", key="task", value=label,
                          accepted=accepted) from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("config")
    parser.add_argument("tasks", nargs="+", help="tasks to attempt by transfer, e.g. 1.5-1.5")
    parser.add_argument("--seed", type=int, default=0, help="probe seed (default 0)")
    parser.add_argument("--via", help="first transfer to this task, then from it to the tasks")
    parser.add_argument("--out", help="folder for the policies (default: a temporary one)")
    args = parser.parse_args(argv)
    try:
        components = build_components(load_config(args.config))
        names = [d.name for d in components.space.dimensions]
        probes = [_task(label, names) for label in args.tasks]
        via = None if args.via is None else _task(args.via, names)
        for task in [*probes, *([via] if via else [])]:
            components.parametriser.validate(task)
    except AcgError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    config, space = components.config, components.space
    folder = Path(args.out or tempfile.mkdtemp(prefix="acg-probe-"))
    folder.mkdir(parents=True, exist_ok=True)

    def attempt(task: Task, budget: int, prior: tuple[Task, AttemptOutcome] | None,
                tag: str) -> AttemptOutcome:
        spec = AttemptSpec(
            task=task, budget=budget, seed=derive_seed(args.seed, "probe", tag, task.label),
            threshold=config.threshold, policy_path=str(folder / f"{tag}-{task.label}"),
            prior_policy=None if prior is None else prior[1].policy,
            prior_task=None if prior is None else prior[0])
        start = time.perf_counter()
        outcome = components.learner.learn(spec, components.env_factory(task), NullContext())
        print(json.dumps({
            "seed": args.seed, "task": task.label,
            "prior": "scratch" if prior is None else prior[0].label,
            "solved": outcome.solved, "timesteps": outcome.timesteps, "budget": budget,
            "best_return": max((r for _, r in outcome.curve), default=None),
            "wall_s": round(time.perf_counter() - start, 1)}), flush=True)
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
        attempt(task, config.budget, prior, "probe")
    return 0


if __name__ == "__main__":
    sys.exit(main())
