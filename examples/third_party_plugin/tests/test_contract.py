"""The plugin author's own tests: acg's cost contract suite, by subclassing."""

from __future__ import annotations

from acg_nearest import NearestCost

from acg_core.testing import CostContract


class TestNearestCost(CostContract):
    def make_cost(self):
        return NearestCost()
