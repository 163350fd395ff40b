"""Build and run toy configurations in tests."""

from __future__ import annotations

from typing import Any

from acg_core.components import build_components
from acg_core.config import parse_config
from acg_core.engine import Engine
from acg_core.executor import make_executor
from acg_core.store import RunStore


def toy_config(initial: dict[str, float], target: dict[str, float], *, n: Any = 3,
               budget: int = 1500, learner: dict[str, Any] | None = None,
               run: dict[str, Any] | None = None, cost: dict[str, Any] | None = None) -> dict[str, Any]:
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


def run_toy(data: dict[str, Any], directory, manager, *, method: str = "plan", workers: int = 1,
            resume: bool = False, listeners=()) -> dict[str, Any]:
    cfg = parse_config(data, path="test.toml").with_overrides(workers=workers)
    comps = build_components(cfg, manager)
    store = RunStore(directory, cfg.fingerprint(), cfg.to_dict(), resume=resume, method=method)
    try:
        with make_executor(workers) as ex:
            engine = Engine(comps, store, ex, listeners)
            return engine.plan() if method == "plan" else engine.baseline(method)
    finally:
        store.close()


def labels(result: dict[str, Any]) -> list[str]:
    return [step["label"] for step in result["curriculum"]]


def attempts(iteration: dict[str, Any]) -> dict[str, tuple[bool, int]]:
    return {a["label"]: (a["solved"], a["timesteps"]) for a in iteration["attempts"]}
