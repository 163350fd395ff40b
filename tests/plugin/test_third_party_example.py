"""examples/third_party_plugin stays a working plugin: its entry point, its contract tests, and
a run that uses it."""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import pytest

from acg_core.testing import check_cost
from acg_core.testing.kit import labels, run_toy, toy_config

EXAMPLE = Path(__file__).parents[2] / "examples" / "third_party_plugin"


@pytest.fixture
def nearest(monkeypatch, toy_manager):
    monkeypatch.syspath_prepend(str(EXAMPLE))
    import acg_nearest

    toy_manager.register(acg_nearest, "nearest")
    yield acg_nearest
    sys.modules.pop("acg_nearest", None)


def test_entry_point_declared():
    meta = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())
    assert meta["project"]["entry-points"]["acg"] == {"nearest": "acg_nearest"}


def test_contract_and_a_run(nearest, toy_manager, tmp_path):
    check_cost(nearest.NearestCost())
    assert toy_manager.get("cost", "nearest").plugin == "nearest"
    cfg = toy_config({"x": 0, "y": 0}, {"x": 2, "y": 1}, cost={"name": "nearest"})
    r = run_toy(cfg, tmp_path, toy_manager)
    # from 0-0 the solved tasks are 0-0.5, 1-0, 0-1, 1-0.5; nearest the target 2-1 is 1-0.5
    assert labels(r) == ["0-0", "1-0.5", "2-1"]


@pytest.mark.slow
def test_its_own_tests_pass(nearest):
    assert pytest.main(["-q", "-p", "no:cacheprovider", str(EXAMPLE / "tests")]) == 0
