"""The test kit: configurations from presets, acg run in-process or as a subprocess.

Tests (acg's own and a plugin author's) write a project from a preset and run the tool, as tox's
``ToxProject(files).run(...)`` does, instead of keeping a TOML template of their own::

    from acg_core.testing.kit import Project

    def test_plan(tmp_path):
        project = Project(tmp_path, "toy", run={"seed": 3})
        done = project.acg("plan", "--out", "r")           # in-process, typer's CliRunner
        assert done.exit_code == 0, done.output
        done = project.acg_process("report", "r")          # a real subprocess
        assert done.returncode == 0, done.stderr

The presets (:data:`PRESETS`) are the small configurations the suite runs on: ``toy`` (the
analytic learner, 5 × 5 tasks, seconds), ``toy-study`` (noisy toy, 3 × 3, so seeds differ),
``tiny-pendulum`` (DDPG on real MuJoCo with budgets of a few hundred timesteps: plumbing, not
learning), ``tiny-batched`` (``batched-ddpg`` on the same), ``tiny-gymnasium`` (PPO on
``CartPole-v1`` as a gymnasium family). :func:`config` deep-merges overrides into a preset;
a value of ``None`` removes a key.

For tests that drive the engine without the CLI: :func:`toy_config` builds a toy configuration
from its space, :func:`run_toy` runs one method of it through the run service and returns the
result as JSON, :func:`labels` / :func:`attempts` read that result.

This module imports the CLI, so it is not part of the plugin SDK's face (``acg_core.testing``):
import it as ``acg_core.testing.kit``.
"""

from __future__ import annotations

import codecs
import copy
import json
import math
import os
import re
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "PRESETS",
    "Project",
    "acg",
    "acg_process",
    "attempts",
    "config",
    "environment",
    "error_line",
    "isolated_manager",
    "labels",
    "on_a_terminal",
    "run_toy",
    "to_toml",
    "toy_config",
    "write_config",
]

_TOY_LEARNER = {
    "name": "toy",
    "transfer_base": 200,
    "transfer_per_unit": 1000,
    "scratch_base": 1000,
    "scratch_per_unit": 1000,
    "eval_every": 100,
    "seconds_per_eval": 0.0,
}
_TINY_PENDULUM_SPACE = {
    "initial": {"length1": 0.3, "length2": 0.3},
    "target": {"length1": 0.5, "length2": 0.5},
    "n": 2,
}

#: name -> configuration (the TOML file as data)
PRESETS: dict[str, dict[str, Any]] = {
    "toy": {
        "run": {"seed": 0, "budget": 3000, "initial_budget": 6000, "threshold": 100.0},
        "space": {"initial": {"x": 0.0, "y": 0.0}, "target": {"x": 4.0, "y": 4.0}, "n": 5},
        "parametriser": {"name": "toy"},
        "simulator": {"name": "toy"},
        "learner": _TOY_LEARNER,
        "cost": {"name": "linear", "alpha": -1.0, "beta": 1.0},
    },
    "toy-study": {
        "run": {
            "seed": 0,
            "budget": 3000,
            "initial_budget": 6000,
            "scratch_budget": 5000,
            "threshold": 100.0,
        },
        "space": {"initial": {"x": 0.0, "y": 0.0}, "target": {"x": 2.0, "y": 2.0}, "n": 3},
        "parametriser": {"name": "toy"},
        "simulator": {"name": "toy"},
        "learner": {"name": "toy", "noise": 0.2, "seconds_per_eval": 0.0},
        "cost": {"name": "linear"},
    },
    "tiny-pendulum": {
        "run": {
            "seed": 3,
            "budget": 300,
            "initial_budget": 300,
            "scratch_budget": 300,
            "threshold": -1e9,  # every evaluation solves: the plumbing, not the learning
        },
        "space": _TINY_PENDULUM_SPACE,
        "parametriser": {"name": "pendulum", "episode_steps": 200},
        "simulator": {"name": "mujoco"},
        "learner": {
            "name": "ddpg",
            "eval_every": 100,
            "eval_episodes": 1,
            "learning_starts": 50,
            "policy_kwargs": {"net_arch": [16, 16]},
        },
    },
    "tiny-batched": {
        "run": {"seed": 3, "budget": 400, "initial_budget": 400, "threshold": -1e9},
        "space": _TINY_PENDULUM_SPACE,
        "parametriser": {"name": "pendulum", "preset": "gymnasium"},
        "simulator": {"name": "mujoco"},
        "learner": {
            "name": "batched-ddpg",
            "evaluate_prior": False,
            "learning_starts": 50,
            "batch_size": 32,
            "eval_every": 100,
            "eval_episodes": 1,
            "buffer_size": 1000,
            "lanes": 4,
        },
    },
    "tiny-gymnasium": {
        "run": {"seed": 0, "budget": 512, "initial_budget": 512, "threshold": -1e9},
        "space": {"initial": {"length": 0.5}, "target": {"length": 1.0}, "n": 2},
        "parametriser": {"name": "gymnasium", "env_id": "CartPole-v1"},
        "simulator": {"name": "gymnasium"},
        "learner": {
            "name": "ppo",
            "n_steps": 128,
            "batch_size": 64,
            "eval_every": 256,
            "eval_episodes": 1,
        },
    },
}


def _merge(base: dict[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    for key, value in overrides.items():
        if value is None:
            base.pop(key, None)
        elif isinstance(value, Mapping) and isinstance(base.get(key), dict):
            _merge(base[key], value)
        else:
            base[key] = copy.deepcopy(value)
    return base


def config(preset: str = "toy", **overrides: Any) -> dict[str, Any]:
    """A copy of a preset with ``overrides`` deep-merged, one keyword per TOML table
    (``config("toy", run={"seed": 2}, learner={"noise": 0.2})``); ``None`` removes a key."""
    if preset not in PRESETS:
        raise KeyError(f"unknown preset {preset!r} (accepted: {', '.join(PRESETS)})")
    return _merge(copy.deepcopy(PRESETS[preset]), overrides)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float) and not isinstance(value, bool):
        if isinstance(value, float) and not math.isfinite(value):
            return ("-inf" if value < 0 else "inf") if not math.isnan(value) else "nan"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")


def _key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else json.dumps(key)


def to_toml(data: Mapping[str, Any]) -> str:
    """A configuration as TOML: one ``[table]`` per top-level key (``[curricula.uniform]``
    for a table of tables), nested values inline."""
    lines: list[str] = []

    def table(name: str, body: Mapping[str, Any]) -> None:
        scalars = {k: v for k, v in body.items() if not _is_table_of_tables(k, v, name)}
        lines.append(f"[{name}]")
        lines.extend(f"{_key(k)} = {_toml_value(v)}" for k, v in scalars.items())
        lines.append("")
        for k, v in body.items():
            if k not in scalars:
                table(f"{name}.{_key(k)}", v)

    for name, body in data.items():
        if isinstance(body, Mapping):
            table(_key(name), body)
        else:
            lines.insert(0, f"{_key(name)} = {_toml_value(body)}")
    return "\n".join(lines)


def _is_table_of_tables(key: str, value: Any, table: str) -> bool:
    # [curricula.<method>] and [study.*] style sections are tables of their own
    return table in {"curricula"} and isinstance(value, Mapping)


def write_config(
    folder: str | Path, preset: str = "toy", *, name: str = "acg.toml", **overrides: Any
) -> Path:
    """Write :func:`config` ``(preset, **overrides)`` to ``folder/name``; returns the path."""
    path = Path(folder) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(to_toml(config(preset, **overrides)))
    return path


def environment(
    extra: Mapping[str, str] | None = None, *, without: Iterable[str] = ()
) -> dict[str, str]:
    """The environment of a subprocess that runs this checkout's acg: the checkout and its
    ``plugins/`` first on ``PYTHONPATH`` (the installed entry points find the plugins there),
    one BLAS thread, plus ``extra``, less the variables named in ``without`` (a test of what
    a run records of its environment: ``without=("OMP_NUM_THREADS", ...)``)."""
    import acg_core

    root = Path(acg_core.__file__).resolve().parents[1]
    env = dict(os.environ)
    paths = [str(root), str(root / "plugins"), env.get("PYTHONPATH", "")]
    env["PYTHONPATH"] = os.pathsep.join(p for p in paths if p)
    env.setdefault("OMP_NUM_THREADS", "1")
    env.update(extra or {})
    for name in without:
        env.pop(name, None)
    return env


def acg_process(
    *args: str | Path,
    cwd: str | Path | None = None,
    timeout: float = 600,
    env: Mapping[str, str] | None = None,
    without: Iterable[str] = (),
) -> subprocess.CompletedProcess[str]:
    """``python -m acg_core.cli ARGS`` as a real subprocess (text output captured), in
    :func:`environment` ``(env, without=without)``."""
    return subprocess.run(
        [sys.executable, "-m", "acg_core.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env=environment(env, without=without),
    )


def acg(*args: str | Path, cwd: str | Path | None = None) -> Any:
    """``acg ARGS`` in this process through typer's ``CliRunner``; returns its ``Result``
    (``exit_code``, ``output``, ``stdout``, ``stderr``). ``cwd``: run from that directory."""
    from typer.testing import CliRunner

    from acg_core.cli import app

    previous = Path.cwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        return CliRunner().invoke(app, [str(a) for a in args])
    finally:
        os.chdir(previous)


def error_line(result: Any) -> str:
    """The one ``acg: error: ...`` line of a command :func:`acg` ran and acg refused: exit code
    2, that line alone on stderr, no traceback and no exception but the exit. Fails the test
    otherwise."""
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.exit_code == 2, (result.exit_code, result.output)
    assert len(lines) == 1 and lines[0].startswith("acg: error: "), result.stderr
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return str(lines[0])


_ESCAPES = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")
_UNFINISHED = re.compile(r"\x1b[^A-Za-z]*$")


def on_a_terminal(
    *args: str | Path,
    cwd: str | Path | None = None,
    until: str | None = None,
    timeout: float = 120.0,
) -> list[tuple[float, str]]:
    """``python -m acg_core.cli ARGS`` in a pseudo-terminal of 120 x 40: what it showed (escape
    codes removed) as ``(seconds since the start, text)`` chunks, until it ends, ``until``
    appears or ``timeout`` passes (then it is killed)."""
    import pty
    import select

    started = time.monotonic()
    fd, child_end = pty.openpty()
    env = environment({"COLUMNS": "120", "LINES": "40", "TERM": "xterm-256color"})
    child = subprocess.Popen(
        [sys.executable, "-m", "acg_core.cli", *map(str, args)],
        stdin=child_end,
        stdout=child_end,
        stderr=child_end,
        cwd=cwd,
        env=env,
        start_new_session=True,
    )
    os.close(child_end)
    seen: list[tuple[float, str]] = []
    decoder, pending = codecs.getincrementaldecoder("utf-8")(errors="replace"), ""
    try:
        while time.monotonic() - started < timeout:
            if not select.select([fd], [], [], 0.1)[0]:
                continue
            try:
                data = os.read(fd, 65536)
            except OSError:  # the child closed its end
                break
            if not data:
                break
            text = pending + decoder.decode(data)
            cut = _UNFINISHED.search(text)  # an escape code split between two reads
            pending, text = (text[cut.start() :], text[: cut.start()]) if cut else ("", text)
            seen.append((time.monotonic() - started, _ESCAPES.sub("", text)))
            if until is not None and until in "".join(text for _, text in seen):
                break
    finally:
        child.kill()
        child.wait()
        os.close(fd)
    return seen


def isolated_manager(*plugins: str) -> Any:
    """A plugin manager with only the named plugin modules registered (default: the toy, the
    costs and the strategies), isolated from whatever else is installed."""
    import importlib

    from acg_core.plugin.manager import PluginManager

    manager = PluginManager(autoload=False)
    for name in plugins or ("acg_toy", "acg_costs", "acg_strategies"):
        manager.register(importlib.import_module(name), name.removeprefix("acg_"))
    return manager


class Project:
    """A folder with one configuration file, and acg run on it from that folder.

    ``Project(tmp_path, "tiny-pendulum", learner={"name": "td3"})`` writes
    ``tmp_path/acg.toml``; :meth:`acg` and :meth:`acg_process` run a command with the
    configuration's path where ``CONFIG`` is given, relative paths resolved in the folder.
    """

    def __init__(self, folder: str | Path, preset: str = "toy", **overrides: Any) -> None:
        self.folder = Path(folder)
        self.data = config(preset, **overrides)
        self.config = self.folder / "acg.toml"
        self.folder.mkdir(parents=True, exist_ok=True)
        self.config.write_text(to_toml(self.data))

    def _args(self, args: tuple[str | Path, ...]) -> list[str]:
        return [str(self.config) if a == "CONFIG" else str(a) for a in args]

    def acg(self, *args: str | Path) -> Any:
        """:func:`acg` in the project's folder (``CONFIG`` stands for the config's path)."""
        return acg(*self._args(args), cwd=self.folder)

    def acg_process(self, *args: str | Path, timeout: float = 600) -> Any:
        """:func:`acg_process` in the project's folder."""
        return acg_process(*self._args(args), cwd=self.folder, timeout=timeout)

    def path(self, *parts: str) -> Path:
        return self.folder.joinpath(*parts)


# -- toy runs in this process, without the CLI ---------------------------------------------------
def toy_config(
    initial: dict[str, float],
    target: dict[str, float],
    *,
    n: Any = 3,
    budget: int = 1500,
    learner: dict[str, Any] | None = None,
    run: dict[str, Any] | None = None,
    cost: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A toy configuration: T_scratch = 1000 + 1000*sum(values), T_transfer = 200 + 1000*d^2,
    evaluations every 100 timesteps."""
    return {
        "run": {"seed": 0, "budget": budget, "threshold": 100.0, **(run or {})},
        "space": {"initial": initial, "target": target, "n": n},
        "parametriser": {"name": "toy"},
        "simulator": {"name": "toy"},
        "learner": {"name": "toy", **(learner or {})},
        "cost": {"name": "linear", **(cost or {})},
    }


def run_toy(
    data: dict[str, Any],
    directory: str | Path,
    manager: Any,
    *,
    method: str = "plan",
    workers: int = 1,
    resume: bool = False,
    listeners: Iterable[Callable[[Any], None]] = (),
) -> dict[str, Any]:
    """Run ``method`` of a toy configuration through the one run service; returns its result
    as the public JSON schema (what ``curriculum.json`` / ``KIND.json`` hold). ``manager``: a
    :class:`~acg_core.plugin.manager.PluginManager` (:func:`isolated_manager`)."""
    from acg_core.config.loader import parse_config
    from acg_core.session.run import run_method

    cfg = parse_config(data, path="test.toml")
    result = run_method(
        cfg, directory, method, workers=workers, resume=resume, listeners=listeners, manager=manager
    )
    return result.to_json()


def labels(result: dict[str, Any]) -> list[str]:
    """The labels of a result's curriculum, in order."""
    return [step["label"] for step in result["curriculum"]]


def attempts(iteration: dict[str, Any]) -> dict[str, tuple[bool, int]]:
    """An iteration's attempts as ``label -> (solved, timesteps)``."""
    return {a["label"]: (a["solved"], a["timesteps"]) for a in iteration["attempts"]}
