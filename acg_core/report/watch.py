"""Which stored policy shows a method on a task, and the GIFs of the HTML report.

The policy watched is an attempt's policy file, found as the report finds a method's way to the
target (:meth:`RunData.chain`, :meth:`RunData.attempt_on`): by default the final policy on the
target — Algorithm 1's last transfer onto it, the direct baseline's attempt from π₀, the scratch
baseline's own. It is opened only after its path is resolved inside the run directory and its
SHA-256 matches the store's (``docs/security.md``), by the run's own learner and simulator,
built from the configuration the store records.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass
from pathlib import Path

from acg_core.config.components import build_components
from acg_core.config.loader import parse_recorded
from acg_core.errors import AcgError, ConfigError, StoreError
from acg_core.formatting import count
from acg_core.interfaces import Attempt
from acg_core.methods import STUDY_METHODS, Method
from acg_core.plugin.manager import PluginManager
from acg_core.report.data import RunData, StudyData
from acg_core.session.render import Watch, encode, rollout, scaled_size
from acg_core.storage.directory import POLICIES, RunDirectory
from acg_core.task import Task

__all__ = [
    "GIF_COLORS",
    "GIF_FPS",
    "GIF_FRAMES",
    "GIF_WIDTH",
    "NO_POLICIES",
    "Gif",
    "Gifs",
    "choose_method",
    "choose_run",
    "choose_task",
    "report_gifs",
    "watch_of",
]

#: The HTML report's GIFs: at most this many frames (6 s at 10 frames a second) ...
GIF_FRAMES = 60
GIF_FPS = 10
#: ... this many pixels wide, in this many colours (about 3 kB a frame for the pendulum).
GIF_WIDTH = 160
GIF_COLORS = 64
NO_POLICIES = (
    "no policies stored (the run directory has no policies/ folder; the studies committed "
    "under docs/results keep none): nothing to watch"
)


def choose_run(study: StudyData, seed: int | None) -> RunData:
    """The run directory of ``seed`` (default: the first seed)."""
    if seed is None:
        return study.runs[0]
    for run in study.runs:
        if run.seed == seed:
            return run
    raise ConfigError(
        "no such seed in this study",
        file=str(study.directory),
        key="--seed",
        value=seed,
        accepted=", ".join(map(str, study.seeds)),
    )


def choose_method(run: RunData, method: str | None) -> str:
    """``method`` when the run has its result; default Algorithm 1's, else a baseline's, else a
    curriculum method's (its one agent's policy on the target)."""
    built_in = [m.value for m in (Method.PLAN, Method.DIRECT, Method.SCRATCH)]
    finished = [m for m in built_in if run.results.get(m)]
    finished += [m for m, r in run.results.items() if m not in built_in and r is not None]
    if not finished:
        raise StoreError(f"{run.directory}: no method has finished here yet; nothing to watch")
    if method is None:
        return finished[0]
    if method not in finished:
        raise ConfigError(
            "no finished result of this method in the run directory",
            file=str(run.directory),
            key="--method",
            value=method,
            accepted=", ".join(finished),
        )
    return method


def _attempted(run: RunData, method: str) -> list[str]:
    tasks = {a.task for a in run.chain(method)}
    if method == "plan":
        tasks |= {a.task for a in run.attempts.get("plan", [])}
    else:
        tasks |= set(run.baseline(method))
    # a box without a grid has no tasks but the target
    return [t.label for t in (run.space.grid or (run.space.target,)) if t in tasks]


def choose_task(run: RunData, method: str, label: str | None) -> tuple[Task, Attempt]:
    """The task (default: the target) and the method's attempt on it."""
    attempted = _attempted(run, method)
    accepted = ", ".join(attempted) if len(attempted) <= 30 else count(len(attempted), "label")
    task = run.space.target
    if label is not None:
        try:
            task = run.space.by_label(label)
        except KeyError:
            raise ConfigError(
                "not a task of this run's space",
                file=str(run.directory),
                key="--task",
                value=label,
                accepted=f"the labels {method} attempted: {accepted}",
            ) from None
    attempt = run.attempt_on(method, task)
    if attempt is None:
        raise ConfigError(
            f"{method} made no attempt on this task",
            file=str(run.directory),
            key="--task",
            value=task.label,
            accepted=f"the labels {method} attempted: {accepted}",
        )
    return task, attempt


def _policy_file(run: RunData, method: str, attempt: Attempt) -> str:
    directory = RunDirectory(run.directory)
    if not (directory.path / POLICIES).is_dir():
        raise StoreError(f"{run.directory}: {NO_POLICIES}")
    if attempt.policy is None:
        raise StoreError(
            f"{run.directory}: {method}'s attempt on {attempt.label} stored no policy file"
        )
    if not directory.file(attempt.policy).is_file():
        raise StoreError(
            f"{directory.path / attempt.policy}: {method}'s policy on {attempt.label} is not "
            "stored (the store records it, the file is gone)"
        )
    path = directory.prior_policy(attempt.policy, attempt.files)
    assert path is not None
    return path


def watch_of(
    run: RunData, method: str, task: Task, attempt: Attempt, manager: PluginManager | None = None
) -> Watch:
    """What to roll out for ``method``'s ``attempt`` on ``task``: the verified policy file and
    the run's learner and environment, from the configuration the store records."""
    policy = _policy_file(run, method, attempt)
    config = parse_recorded(run.config, path=str(RunDirectory(run.directory).store))
    components = build_components(config, manager)
    return Watch(
        learner=components.learner,
        make_env=components.env_factory(task),
        policy=policy,
        trained_on=attempt.task,
        seed=config.seed,
        threshold=config.threshold,
    )


@dataclass(frozen=True)
class Gif:
    """A GIF of a method's final policy on the target, for the HTML report."""

    method: str
    seed: int
    task: str
    policy: str  # relative to its run directory
    data: bytes
    frames: int
    size: tuple[int, int]
    returns: tuple[float, ...]

    @property
    def caption(self) -> str:
        width, height = self.size
        ret = ", ".join(f"{r:.1f}" for r in self.returns)
        return (
            f"{Method(self.method).label}: its final policy on the target {self.task} (seed "
            f"{self.seed}, {self.policy}), deterministic actions, {count(self.frames, 'frame')} "
            f"({width}×{height}, at most {GIF_FPS} a second) of one episode from its start; "
            f"return of the steps shown: {ret}"
        )

    def data_uri(self) -> str:
        return "data:image/gif;base64," + base64.b64encode(self.data).decode("ascii")

    def to_json(self) -> dict[str, object]:
        return {
            "method": self.method,
            "seed": self.seed,
            "task": self.task,
            "policy": self.policy,
            "frames": self.frames,
            "width": self.size[0],
            "height": self.size[1],
            "bytes": len(self.data),
        }


def _gif(run: RunData, method: str, manager: PluginManager | None) -> Gif | None:
    target = run.space.target
    attempt = run.attempt_on(method, target)
    if attempt is None:
        return None
    watch = watch_of(run, method, target, attempt, manager)
    frames = rollout(watch, max_frames=GIF_FRAMES, max_fps=GIF_FPS)
    return Gif(
        method,
        run.seed,
        target.label,
        str(attempt.policy),
        encode(frames, "gif", width=GIF_WIDTH, colors=GIF_COLORS),
        len(frames.frames),
        scaled_size(frames.size, GIF_WIDTH),
        frames.returns,
    )


@dataclass(frozen=True)
class Gifs:
    """The report's GIFs, and why a method has none (one line each)."""

    gifs: tuple[Gif, ...]
    missing: tuple[str, ...]

    @property
    def why_none(self) -> str:
        return "; ".join(self.missing) or "no method has a final attempt on the target"


def report_gifs(study: StudyData, manager: PluginManager | None = None) -> Gifs:
    """One GIF per method, of the first seed that stored its final policy on the target."""
    if not any((Path(run.directory) / POLICIES).is_dir() for run in study.runs):
        return Gifs((), (NO_POLICIES,))
    gifs: list[Gif] = []
    missing: list[str] = []
    for method in STUDY_METHODS:
        for run in study.runs:
            try:
                gif = _gif(run, method.value, manager)
            except AcgError as exc:  # the same simulator and learner on every seed: say once
                missing.append(f"no GIF of {method.value} (seed {run.seed}): {exc}")
                break
            if gif is not None:
                gifs.append(gif)
                break
    return Gifs(tuple(gifs), tuple(missing))
