"""The strategy kind: the shipped strategies against their contract, ``frontier``'s choice of
tasks, a strategy registered by a third party, and a run with each."""

from __future__ import annotations

import types
from typing import Any

import pytest
from acg_strategies import Algorithm1, Frontier

from acg_core.interfaces import Strategy
from acg_core.plugin import Registry, impl
from acg_core.task import Dimension, TaskSpace
from acg_core.testing import StrategyContract, check_strategy
from acg_core.testing.kit import labels, run_toy, toy_config


class TestAlgorithm1(StrategyContract):
    def make_strategy(self) -> Strategy:
        return Algorithm1()


class TestFrontier(StrategyContract):
    def make_strategy(self) -> Strategy:
        return Frontier()


SPACE = TaskSpace([Dimension.linspace("x", 0.0, 4.0, 5), Dimension.linspace("y", 0.0, 4.0, 5)])


def test_frontier_attempts_the_target_and_one_step_towards_it() -> None:
    remaining = [t for t in SPACE.tasks if t != SPACE.initial]
    got = [t.label for t in Frontier().select(remaining, SPACE.initial, SPACE)]
    assert got == ["4-4", "0-1", "1-0", "1-1"]
    prior = SPACE.by_label("2-4")  # at the target's y already: only x may move
    assert [t.label for t in Frontier().select(remaining, prior, SPACE)] == ["4-4", "3-4"]
    two = [t.label for t in Frontier(steps=2).select(remaining, SPACE.initial, SPACE)]
    assert two[0] == "4-4" and sorted(two[1:]) == sorted(
        f"{x}-{y}" for x in range(3) for y in range(3) if (x, y) != (0, 0)
    )


def test_frontier_refuses_a_bad_step() -> None:
    from acg_core.errors import OptionError

    with pytest.raises(OptionError, match="steps"):
        Frontier(steps=0)


def test_algorithm1_attempts_every_candidate() -> None:
    remaining = [t for t in SPACE.tasks if t != SPACE.initial]
    got = Algorithm1().select(remaining, SPACE.initial, SPACE)
    assert got[0] == SPACE.target and set(got) == set(remaining)


def test_a_strategy_that_forgets_the_target_fails_its_contract() -> None:
    class Forgetful(Algorithm1):
        def select(self, remaining: Any, prior: Any, space: Any) -> list[Any]:
            return [t for t in remaining if t != space.target]

    with pytest.raises(AssertionError, match="target first"):
        check_strategy(Forgetful())


def test_frontier_is_not_algorithm1_and_says_what_it_gives_up(
    tmp_path: Any, toy_manager: Any
) -> None:
    data = toy_config(
        {"x": 0.0, "y": 0.0}, {"x": 4.0, "y": 4.0}, n=5, budget=3000, run={"initial_budget": 20_000}
    )
    paper = run_toy(data, tmp_path / "a1", toy_manager)
    frontier = run_toy({**data, "strategy": {"name": "frontier"}}, tmp_path / "fr", toy_manager)
    assert paper["status"] == frontier["status"] == "solved"
    assert labels(frontier)[0] == "0-0" and labels(frontier)[-1] == "4-4"
    assert all(len(it["attempts"]) <= 4 for it in frontier["iterations"])
    assert frontier["totals"]["search_timesteps"] < paper["totals"]["search_timesteps"]
    assert Frontier.gives_up and not Frontier.exact and Algorithm1.exact


def test_a_third_party_strategy_runs_through_the_engine(tmp_path: Any, toy_manager: Any) -> None:
    calls: list[str] = []

    class Logged(Algorithm1):
        def select(self, remaining: Any, prior: Any, space: Any) -> list[Any]:
            calls.append(prior.label)
            return super().select(remaining, prior, space)

    def register(register: Registry) -> None:
        register.add("logged", Logged)

    toy_manager.register(types.SimpleNamespace(acg_register_strategies=impl(register)), "mine")
    data = toy_config({"x": 0.0}, {"x": 3.0}, n=4)
    result = run_toy({**data, "strategy": {"name": "logged"}}, tmp_path, toy_manager)
    assert result["status"] == "solved" and calls and calls[0] == "0"
