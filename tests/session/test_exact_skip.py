"""Exact skipping changes what is spent, never what Algorithm 1 finds (docs/algorithm.md,
"Exact skipping")."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acg_core.testing.kit import labels, run_toy, toy_config

GRIDS = [
    ({"x": 0.0}, {"x": 4.0}, 5),
    ({"x": 0.0, "y": 0.0}, {"x": 3.0, "y": 2.0}, 4),
    ({"x": 0.0, "y": 0.0, "z": 0.0}, {"x": 2.0, "y": 2.0, "z": 1.0}, 3),
]


def _removed(iteration: dict[str, Any]) -> set[str]:
    """What an iteration takes out of the candidates: its solved tasks and the pruned ones."""
    solved = {a["label"] for a in iteration["attempts"] if a["solved"]}
    return solved | {"-".join(f"{v:g}" for v in p.values()) for p in iteration["pruned"]}


def _runs(
    tmp_path: Any, toy_manager: Any, data: dict[str, Any], name: str, workers: int = 1
) -> tuple[dict[str, Any], dict[str, Any]]:
    on = run_toy(
        {**data, "search": {"exact_skip": True}},
        tmp_path / f"{name}-on",
        toy_manager,
        workers=workers,
    )
    off = run_toy({**data, "search": {"exact_skip": False}}, tmp_path / f"{name}-off", toy_manager)
    return on, off


def _assert_same_result(on: dict[str, Any], off: dict[str, Any]) -> None:
    assert on["status"] == off["status"]
    assert labels(on) == labels(off)
    assert len(on["iterations"]) == len(off["iterations"])
    for a, b in zip(on["iterations"], off["iterations"], strict=True):
        assert a["chosen"] == b["chosen"]
        assert _removed(a) == _removed(b)
        key = lambda p: tuple(p.values())  # noqa: E731
        assert sorted(map(key, a["difficult"])) == sorted(
            key(d) for d in b["difficult"] if d not in a.get("skipped", [])
        )
    assert on["totals"]["path_timesteps"] == off["totals"]["path_timesteps"]
    assert on["totals"]["search_timesteps"] <= off["totals"]["search_timesteps"]


@pytest.mark.slow
@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    grid=st.sampled_from(GRIDS),
    budget=st.integers(600, 4000),
    alpha=st.floats(-2.0, 2.0),
    beta=st.floats(-0.5, 2.0),
    noise=st.floats(0.0, 0.9),
    transfer=st.floats(50, 3000),
    power=st.floats(0.5, 3.0),
    seed=st.integers(0, 10_000),
    unsolvable=st.lists(st.integers(0, 30), max_size=4),
)
def test_skipping_keeps_every_decision(
    tmp_path_factory: Any,
    toy_manager: Any,
    grid: Any,
    budget: int,
    alpha: float,
    beta: float,
    noise: float,
    transfer: float,
    power: float,
    seed: int,
    unsolvable: list[int],
) -> None:
    initial, target, n = grid
    data = toy_config(
        initial,
        target,
        n=n,
        budget=budget,
        cost={"alpha": alpha, "beta": beta},
        run={"seed": seed, "initial_budget": 100_000},
        learner={"noise": noise, "transfer_per_unit": transfer, "power": power},
    )
    from acg_core.config.loader import parse_config

    space = parse_config(data).space.build()
    bad = [space.tasks[i % len(space)].label for i in unsolvable]
    data["learner"]["unsolvable"] = [b for b in bad if b not in (space.initial.label,)]
    on, off = _runs(tmp_path_factory.mktemp("skip"), toy_manager, data, "p")
    _assert_same_result(on, off)


def test_skipping_saves_on_the_toy_and_says_so(tmp_path: Any, toy_manager: Any) -> None:
    # with alpha = -1 the bound (d/d0 - 1) beats a solved task only when that task used almost
    # its whole budget, and on the toy nothing is skipped; alpha = -0.25 skips 10 candidates
    data = toy_config(
        {"x": 0.0, "y": 0.0},
        {"x": 4.0, "y": 4.0},
        n=5,
        budget=3000,
        run={"initial_budget": 20_000},
        cost={"alpha": -0.25},
    )
    on, off = _runs(tmp_path, toy_manager, data, "toy")
    _assert_same_result(on, off)
    skipped = on["execution"]["skipped_attempts"]
    assert skipped > 0 and on["execution"]["skipped_budget"] > 0
    assert sum(len(it.get("skipped", [])) for it in on["iterations"]) == skipped
    assert on["totals"]["search_timesteps"] < off["totals"]["search_timesteps"]
    assert off["execution"].get("skipped_attempts") is None
    assert all("skipped" not in it for it in off["iterations"])


@pytest.mark.slow
def test_two_workers_skip_the_same_tasks(tmp_path: Any, toy_manager: Any) -> None:
    data = toy_config(
        {"x": 0.0, "y": 0.0},
        {"x": 4.0, "y": 4.0},
        n=5,
        budget=3000,
        run={"initial_budget": 20_000},
        cost={"alpha": 0.0},
    )
    one = run_toy({**data, "search": {"exact_skip": True}}, tmp_path / "one", toy_manager)
    two = run_toy(
        {**data, "search": {"exact_skip": True}}, tmp_path / "two", toy_manager, workers=2
    )
    assert sum(len(it.get("skipped", [])) for it in one["iterations"]) > 0
    assert one["iterations"] == two["iterations"]
    assert one["totals"]["search_timesteps"] == two["totals"]["search_timesteps"]


def test_a_skipped_task_inside_the_box_is_attempted_after_all(
    tmp_path: Any, toy_manager: Any
) -> None:
    """A cost whose bound does not imply "outside the box": the skipped 1-1 and 2-0 lie between
    the chosen 1-0 and the target, so they are attempted after the choice and the result is
    exact."""
    import types

    from acg_core.interfaces import CostFunction
    from acg_core.plugin import impl

    table = {"2-1": 0.0, "1-0": -1.0}

    class Table(CostFunction):
        def cost(self, attempt: Any, task: Any, target: Any, space: Any) -> float:
            return table.get(task.label, 5.0)

        def lower_bound(self, task: Any, target: Any, space: Any, budget: int) -> float:
            return table.get(task.label, 5.0)

    def register(register: Any) -> None:
        register.add("table", Table)

    toy_manager.register(types.SimpleNamespace(acg_register_costs=impl(register)), "table")
    data = toy_config(
        {"x": 0.0, "y": 0.0},
        {"x": 2.0, "y": 2.0},
        n=3,
        budget=6000,
        learner={"unsolvable": ["2-2", "1-2"]},
        run={"initial_budget": 20_000},
    )
    data["cost"] = {"name": "table"}
    on, off = _runs(tmp_path, toy_manager, data, "late")
    _assert_same_result(on, off)
    first = on["iterations"][0]
    assert first["chosen_label"] == "1-0"
    attempted = [a["label"] for a in first["attempts"]]
    assert attempted[-2:] == ["1-1", "2-0"]  # attempted last, after the choice
    # 0-2 and 0-1 stay skipped: outside the box between 1-0 and the target
    assert first["skipped"] == [{"x": 0.0, "y": 2.0}, {"x": 0.0, "y": 1.0}]
