"""Shared test helpers: an isolated plugin manager and a toy-run builder."""

from __future__ import annotations

import os

# one thread per process for BLAS/torch in tests, like the workers
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest  # noqa: E402


@pytest.fixture
def toy_manager():
    """A plugin manager with only the toy, cost and strategy plugins, isolated from whatever
    else is installed (datasette's habit)."""
    import acg_costs
    import acg_strategies
    import acg_toy

    from acg_core.plugin.manager import PluginManager

    pm = PluginManager(autoload=False)
    pm.register(acg_toy, "toy")
    pm.register(acg_costs, "costs")
    pm.register(acg_strategies, "strategies")
    return pm


@pytest.fixture(autouse=True)
def _gym_plugin(monkeypatch):
    """The ``gym`` plugin in the process-wide plugin manager while this checkout's plugins are
    not installed yet (an editable install of another checkout); a no-op once its entry point
    is installed."""
    import importlib.metadata as md

    if any(ep.name == "gym" for ep in md.entry_points(group="acg")):
        return
    import acg_gym

    from acg_core.plugin import manager

    pm = manager.PluginManager()
    pm.register(acg_gym, "gym")
    monkeypatch.setattr(manager, "_default", pm)
