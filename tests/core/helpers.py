"""Build and run toy configurations in tests."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from acg_core.config.loader import parse_config
from acg_core.events import Event
from acg_core.plugin.manager import PluginManager
from acg_core.results import MethodResult
from acg_core.session.run import run_method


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
    manager: PluginManager,
    *,
    method: str = "plan",
    workers: int = 1,
    resume: bool = False,
    listeners: Iterable[Callable[[Event], None]] = (),
) -> dict[str, Any]:
    """Run ``method`` of a toy configuration through the one run service; returns its result
    as the public JSON schema (what ``curriculum.json`` / ``KIND.json`` hold)."""
    cfg = parse_config(data, path="test.toml")
    result: MethodResult = run_method(
        cfg, directory, method, workers=workers, resume=resume, listeners=listeners, manager=manager
    )
    return result.to_json()


def labels(result: dict[str, Any]) -> list[str]:
    return [step["label"] for step in result["curriculum"]]


def attempts(iteration: dict[str, Any]) -> dict[str, tuple[bool, int]]:
    return {a["label"]: (a["solved"], a["timesteps"]) for a in iteration["attempts"]}
